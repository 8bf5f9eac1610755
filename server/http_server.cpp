#include "server/http_server.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <thread>
#include <vector>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "api/job_registry.h"
#include "api/job_runner.h"
#include "api/routes.h"
#include "api/static_site.h"
#include "server/logging.h"

namespace subflow {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

class Session;

struct HttpServer::Impl {
  ServerConfig config;
  std::string version;
  JobRegistry registry;
  BasisCache cache;
  ApiService api;

  asio::io_context ioc;
  asio::executor_work_guard<asio::io_context::executor_type> work;
  tcp::acceptor acceptor;
  asio::steady_timer sweep_timer;
  std::optional<asio::signal_set> signals;
  asio::thread_pool handlers{2};
  std::vector<std::thread> io_threads, workers;
  unsigned short bound_port = 0;

  std::atomic<bool> stopping{false};
  std::atomic<std::size_t> live_streams{0};
  std::atomic<std::uint64_t> next_request{1};
  std::mutex sessions_mutex;
  std::vector<std::weak_ptr<Session>> sessions;

  std::once_flag stop_once;
  std::thread stopper;
  std::mutex stopped_mutex;
  std::condition_variable stopped_cv;
  bool stopped = false, started = false;

  Impl(ServerConfig c, std::map<std::string, std::string> documents, std::string v)
      : config(std::move(c)),
        version(std::move(v)),
        registry(RegistryLimits{config.queue_capacity, config.result_ttl, 1000}),
        cache(config.cache_bytes),
        api(registry, cache, service_settings(config, std::move(documents), version)),
        ioc(static_cast<int>(config.io_threads)),
        work(asio::make_work_guard(ioc)),
        acceptor(asio::make_strand(ioc)),
        sweep_timer(ioc) {}

  static ServiceSettings service_settings(const ServerConfig& c, std::map<std::string, std::string> documents,
                                          const std::string& version) {
    ServiceSettings s;
    s.version = version;
    s.workers = c.workers;
    s.job_threads = c.job_threads;
    s.max_body_bytes = c.max_body_bytes;
    s.job_time_limit = c.job_time_limit;
    s.api_key = c.api_key;
    s.cors_origins = c.cors_origins;
    s.documents = std::move(documents);
    s.web_root = c.web_root;
    return s;
  }

  void do_accept();
  void schedule_sweep();
  void worker_loop(std::size_t index);
  void stop();
  std::size_t live_sessions();
  void close_sessions();
};

namespace {

std::string lower(beast::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

}  // namespace

/// One connection (Beast http_server_async's session): read a request, hand it to a handler
/// thread, write the response, repeat while keep-alive; or run an SSE stream until `done`.
class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket&& socket, HttpServer::Impl& server)
      : stream_(std::move(socket)), server_(server), keepalive_timer_(stream_.get_executor()) {}

  void run() { asio::dispatch(stream_.get_executor(), [self = shared_from_this()] { self->do_read(); }); }

  /// Closes the connection from any thread (server stop).
  void close() {
    asio::post(stream_.get_executor(), [self = shared_from_this()] { self->do_close(); });
  }

 private:
  void do_read() {
    if (closed_) return;
    parser_.emplace();
    parser_->body_limit(server_.config.max_body_bytes);
    stream_.expires_after(server_.config.idle_timeout);
    http::async_read_header(stream_, buffer_, *parser_, beast::bind_front_handler(&Session::on_header, shared_from_this()));
  }

  void on_header(beast::error_code ec, std::size_t) {
    if (ec) return on_read_error(ec);
    start_ = Clock::now();
    const auto& req = parser_->get();
    method_ = std::string(req.method_string());
    target_ = std::string(req.target());
    version_ = req.version();
    if (const auto length = parser_->content_length(); length && *length > server_.config.max_body_bytes)
      return reply_too_large();
    if (lower(req[http::field::expect]) == "100-continue") {
      auto cont = std::make_shared<http::response<http::empty_body>>(http::status::continue_, req.version());
      http::async_write(stream_, *cont, [self = shared_from_this(), cont](beast::error_code ec2, std::size_t) {
        if (ec2) return self->do_close();
        self->read_body();
      });
      return;
    }
    read_body();
  }

  void read_body() {
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&Session::on_read, shared_from_this()));
  }

  void on_read_error(beast::error_code ec) {
    if (ec == http::error::body_limit) return reply_too_large();
    if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == asio::error::operation_aborted ||
        ec == asio::error::connection_reset || ec == asio::error::eof)
      return do_close();
    // A malformed request: answer 400 and close (the stream is out of sync).
    keep_alive_ = false;
    send(problem_response(make_problem(400, "bad-request", "Bad request", "unreadable HTTP request: " + ec.message())), 11);
  }

  void reply_too_large() {
    keep_alive_ = false;
    drain_on_close_ = true;  // the client may still be sending the body
    if (start_ == Clock::time_point{}) start_ = Clock::now();
    send(problem_response(make_problem(413, "payload-too-large", "Payload too large",
                                       "the body exceeds the limit of " + std::to_string(server_.config.max_body_bytes) + " bytes")),
         11);
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec) return on_read_error(ec);
    const auto& req = parser_->get();
    Request r;
    r.method = std::string(req.method_string());
    target_ = std::string(req.target());
    std::tie(r.path, r.query) = split_target(target_);
    for (const auto& field : req) {
      std::string name = lower(field.name_string());
      auto [it, inserted] = r.headers.emplace(name, std::string(field.value()));
      if (!inserted) it->second += ", " + std::string(field.value());
    }
    r.body = req.body();
    keep_alive_ = req.keep_alive();
    request_id_ = r.header("x-request-id").substr(0, 64);
    if (request_id_.empty()) {
      char buf[24];
      std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(server_.next_request++));
      request_id_ = buf;
    }
    // Health probes are answered here, on the session's own executor: they are cheap and must
    // not queue behind slow handlers (large submissions, deep renders) on the shared pool.
    if (r.path == "/healthz" || r.path == "/readyz") return on_response(handle_guarded(r));
    stream_.expires_never();  // the handler may take a while (parsing, rendering)
    asio::post(server_.handlers, [self = shared_from_this(), r = std::move(r)] {
      Response response = self->handle_guarded(r);
      asio::post(self->stream_.get_executor(),
                 [self, response = std::move(response)]() mutable { self->on_response(std::move(response)); });
    });
  }

  /// The session boundary: nothing a request provokes may escape into the thread pools (an
  /// exception there ends the process, and every job with it). ApiService::handle promises not
  /// to throw; this holds even if a bug breaks that promise.
  Response handle_guarded(const Request& r) {
    try {
      return server_.api.handle(r);
    } catch (const std::exception& e) {
      log_event(LogLevel::Error, "request handler threw", {{"request_id", request_id_}, {"error", e.what()}});
    } catch (...) {
      log_event(LogLevel::Error, "request handler threw", {{"request_id", request_id_}});
    }
    return problem_response(make_problem(500, "internal-error", "Internal error", "the request could not be handled"));
  }

  void on_response(Response r) {
    if (r.stream) return start_stream(std::move(r));
    send(std::move(r), version_);
  }

  void send(Response r, unsigned version) {
    auto res = std::make_shared<http::response<http::string_body>>(static_cast<http::status>(r.status), version);
    res->set(http::field::server, "subflow/" + server_.version);
    for (const auto& [k, v] : r.headers) res->set(k, v);
    res->set("X-Request-Id", request_id_);
    res->body() = std::move(r.body);
    const bool keep = keep_alive_ && !server_.stopping;
    res->keep_alive(keep);
    if (method_ == "HEAD" && res->body().empty() && res->count(http::field::content_length)) {
      // The handler set the Content-Length of the GET body it left out; Beast sends no body.
      res->content_length(std::stoull(std::string(res->at(http::field::content_length))));
    } else {
      res->prepare_payload();
    }
    stream_.expires_after(server_.config.idle_timeout);
    http::async_write(stream_, *res, [self = shared_from_this(), res, keep](beast::error_code ec, std::size_t bytes) {
      self->log_access(res->result_int(), bytes);
      if (ec || !keep) return self->do_close();
      self->do_read();
    });
  }

  void log_access(unsigned status, std::size_t bytes) {
    log_event(status >= 500 ? LogLevel::Warn : LogLevel::Info, "request",
              {{"request_id", request_id_},
               {"method", method_.empty() ? "-" : method_},
               {"target", target_.empty() ? "-" : target_},
               {"status", status},
               {"bytes", bytes},
               {"duration_ms", std::round(ms_since(start_) * 1000) / 1000}});
  }

  // --- Server-Sent Events --------------------------------------------------------------------

  void start_stream(Response r) {
    job_id_ = r.stream->job_id;
    last_event_ = r.stream->after_event_id;
    auto res = std::make_shared<http::response<http::empty_body>>(http::status::ok, version_);
    res->set(http::field::server, "subflow/" + server_.version);
    for (const auto& [k, v] : r.headers) res->set(k, v);
    res->set("X-Request-Id", request_id_);
    res->keep_alive(false);
    res->chunked(true);
    auto serializer = std::make_shared<http::response_serializer<http::empty_body>>(*res);
    stream_.expires_after(server_.config.idle_timeout);
    streaming_ = true;
    ++server_.live_streams;
    http::async_write_header(stream_, *serializer, [self = shared_from_this(), res, serializer](beast::error_code ec, std::size_t) {
      if (ec) return self->do_close();
      self->stream_.expires_never();
      std::weak_ptr<Session> weak = self;
      self->token_ = self->server_.registry.subscribe(self->job_id_, [weak] {
        if (auto s = weak.lock()) asio::post(s->stream_.get_executor(), [s] { s->pump(); });
      });
      self->arm_keepalive();
      self->pump();
    });
  }

  /// Writes whatever the job's log holds beyond last_event_ (one write in flight at a time).
  void pump() {
    if (closed_ || writing_ || ending_) return;
    EventBatch batch = server_.registry.events_after(job_id_, last_event_, 256);
    if (!batch.found) return end_stream();
    if (batch.events.empty()) {
      if (batch.complete) end_stream();
      return;
    }
    out_.clear();
    for (const JobEvent& e : batch.events) out_ += ApiService::sse_frame(e);
    const std::uint64_t last = batch.events.back().id;
    const bool complete = batch.complete;
    write_chunk([self = shared_from_this(), last, complete] {
      self->last_event_ = last;
      if (complete) return self->end_stream();
      self->pump();
    });
  }

  template <class Next>
  void write_chunk(Next next) {
    writing_ = true;
    stream_.expires_after(server_.config.idle_timeout);  // a vanished client times out here
    asio::async_write(stream_, http::make_chunk(asio::buffer(out_)),
                      [self = shared_from_this(), next = std::move(next)](beast::error_code ec, std::size_t bytes) {
                        self->writing_ = false;
                        self->stream_bytes_ += bytes;
                        if (ec) return self->do_close();
                        self->stream_.expires_never();
                        if (self->ending_) return self->write_last_chunk();
                        next();
                      });
  }

  void arm_keepalive() {
    keepalive_timer_.expires_after(server_.config.sse_keepalive);
    keepalive_timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (ec || self->closed_ || self->ending_) return;
      if (!self->writing_) {
        self->out_ = ": keep-alive\n\n";
        self->write_chunk([self] { self->pump(); });
      }
      self->arm_keepalive();
    });
  }

  void end_stream() {
    if (ending_ || closed_) return;
    ending_ = true;
    keepalive_timer_.cancel();
    if (!writing_) write_last_chunk();  // else the write's completion calls it
  }

  void write_last_chunk() {
    stream_.expires_after(server_.config.idle_timeout);
    asio::async_write(stream_, http::make_chunk_last(), [self = shared_from_this()](beast::error_code, std::size_t) {
      self->do_close();
    });
  }

  /// Lingering close after an early reply: stop sending, read and discard what the client
  /// still sends (for up to 2 s), so that our response is not lost to a connection reset.
  void drain_and_close() {
    drain_on_close_ = false;
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    stream_.expires_after(std::chrono::seconds(2));
    auto scratch = std::make_shared<std::array<char, 16384>>();
    drain(scratch);
  }

  void drain(std::shared_ptr<std::array<char, 16384>> scratch) {
    stream_.async_read_some(asio::buffer(*scratch), [self = shared_from_this(), scratch](beast::error_code ec, std::size_t) {
      if (ec) return self->do_close();
      self->drain(scratch);
    });
  }

  void do_close() {
    if (closed_) return;
    if (drain_on_close_) return drain_and_close();
    closed_ = true;
    keepalive_timer_.cancel();
    if (streaming_) {
      if (token_) server_.registry.unsubscribe(job_id_, token_);
      --server_.live_streams;
      log_access(200, stream_bytes_);
    }
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    stream_.close();
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  HttpServer::Impl& server_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::string request_id_, method_, target_;
  unsigned version_ = 11;
  bool keep_alive_ = true, closed_ = false, drain_on_close_ = false;
  Clock::time_point start_{};
  // SSE state (touched on the strand only)
  bool streaming_ = false, writing_ = false, ending_ = false;
  std::string job_id_, out_;
  std::uint64_t last_event_ = 0, token_ = 0;
  std::size_t stream_bytes_ = 0;
  asio::steady_timer keepalive_timer_;
};

void HttpServer::Impl::do_accept() {
  acceptor.async_accept(asio::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
    if (ec) {
      if (ec == asio::error::operation_aborted || !acceptor.is_open()) return;
      log_event(LogLevel::Warn, "accept failed", {{"error", ec.message()}});
    } else if (!stopping) {
      auto session = std::make_shared<Session>(std::move(socket), *this);
      {
        std::lock_guard lock(sessions_mutex);
        std::erase_if(sessions, [](const std::weak_ptr<Session>& w) { return w.expired(); });
        sessions.push_back(session);
      }
      session->run();
    }
    if (acceptor.is_open()) do_accept();
  });
}

void HttpServer::Impl::schedule_sweep() {
  sweep_timer.expires_after(std::chrono::seconds(std::clamp<long long>(config.result_ttl.count() / 4, 1, 30)));
  sweep_timer.async_wait([this](beast::error_code ec) {
    if (ec) return;
    if (const std::size_t n = registry.sweep()) log_event(LogLevel::Info, "results expired", {{"count", n}});
    schedule_sweep();
  });
}

void HttpServer::Impl::worker_loop(std::size_t index) {
  RunSettings settings;
  if (config.job_time_limit.count() > 0) settings.time_limit = config.job_time_limit;
  settings.threads = static_cast<int>(config.job_threads);
  while (auto ticket = registry.take_next()) {
    const auto start = Clock::now();
    log_event(LogLevel::Info, "job started", {{"job", ticket->id}, {"worker", index}});
    run_job(registry, *ticket, cache, settings);
    const auto status = registry.status(ticket->id).value_or(nlohmann::json::object());
    log_event(LogLevel::Info, "job finished",
              {{"job", ticket->id},
               {"worker", index},
               {"state", status.value("state", "?")},
               {"stop_reason", status.value("stop_reason", nlohmann::json(nullptr))},
               {"steps", status.contains("progress") ? status["progress"]["step"] : nlohmann::json(0)},
               {"seconds", ms_since(start) / 1000}});
  }
}

std::size_t HttpServer::Impl::live_sessions() {
  std::lock_guard lock(sessions_mutex);
  std::erase_if(sessions, [](const std::weak_ptr<Session>& w) { return w.expired(); });
  return sessions.size();
}

void HttpServer::Impl::close_sessions() {
  std::vector<std::shared_ptr<Session>> live;
  {
    std::lock_guard lock(sessions_mutex);
    for (const auto& w : sessions)
      if (auto s = w.lock()) live.push_back(std::move(s));
  }
  for (const auto& s : live) s->close();
}

void HttpServer::Impl::stop() {
  if (!started) return;
  stopping = true;
  log_event(LogLevel::Info, "stopping", {{"running_jobs", registry.running()}, {"grace_seconds", config.shutdown_grace.count()}});
  asio::post(acceptor.get_executor(), [this] {
    beast::error_code ec;
    acceptor.close(ec);
  });
  registry.close();  // queued jobs are cancelled, POST answers 503, /readyz 503
  const auto deadline = Clock::now() + config.shutdown_grace;
  while (registry.running() > 0 && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (registry.running() > 0) {
    log_event(LogLevel::Warn, "grace period over: cancelling running jobs", {{"running_jobs", registry.running()}});
    registry.cancel_running();
  }
  for (auto& t : workers) t.join();
  workers.clear();
  // Event streams end by themselves once their job's `done` is written; give them a moment.
  const auto flush_deadline = Clock::now() + std::chrono::seconds(2);
  while (Clock::now() < flush_deadline && live_streams > 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  close_sessions();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  sweep_timer.cancel();
  if (signals) signals->cancel();
  work.reset();
  ioc.stop();
  for (auto& t : io_threads) t.join();
  io_threads.clear();
  handlers.join();
  log_event(LogLevel::Info, "stopped");
  std::lock_guard lock(stopped_mutex);
  stopped = true;
  stopped_cv.notify_all();
}

HttpServer::HttpServer(ServerConfig config, std::map<std::string, std::string> documents, std::string version)
    : impl_(std::make_unique<Impl>(std::move(config), std::move(documents), std::move(version))) {}

HttpServer::~HttpServer() {
  stop();
  if (impl_->stopper.joinable()) impl_->stopper.join();
}

unsigned short HttpServer::start() {
  Impl& s = *impl_;
  beast::error_code ec;
  const auto address = asio::ip::make_address(s.config.host, ec);
  if (ec) throw std::runtime_error("bad --host '" + s.config.host + "': " + ec.message());
  const tcp::endpoint endpoint(address, s.config.port);
  s.acceptor.open(endpoint.protocol(), ec);
  if (!ec) s.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) s.acceptor.bind(endpoint, ec);
  if (!ec) s.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec)
    throw std::runtime_error("cannot listen on " + s.config.host + ":" + std::to_string(s.config.port) + ": " + ec.message());
  s.bound_port = s.acceptor.local_endpoint().port();
  s.started = true;
  s.do_accept();
  s.schedule_sweep();
  for (std::size_t i = 0; i < s.config.io_threads; ++i)
    s.io_threads.emplace_back([&s] {
      // An exception out of a completion handler leaves run(); log it and go on serving
      // rather than let it end the process with every queued job and result.
      for (;;) {
        try {
          s.ioc.run();
          return;
        } catch (const std::exception& e) {
          log_event(LogLevel::Error, "I/O handler threw", {{"error", e.what()}});
        } catch (...) {
          log_event(LogLevel::Error, "I/O handler threw");
        }
      }
    });
  for (std::size_t i = 0; i < s.config.workers; ++i) s.workers.emplace_back([&s, i] { s.worker_loop(i); });
  const std::string url = "http://" + (address.is_v6() ? "[" + s.config.host + "]" : s.config.host) + ":" + std::to_string(s.bound_port);
  log_event(LogLevel::Info, "listening on " + url,
            {{"port", s.bound_port}, {"workers", s.config.workers}, {"queue_capacity", s.config.queue_capacity},
             {"version", s.version}});
  if (site_available(s.config.web_root))
    log_event(LogLevel::Info, "web front-end at " + url + "/", {{"web_root", s.config.web_root}});
  else
    log_event(LogLevel::Warn, "web front-end not built: / is a placeholder page",
              {{"web_root", s.config.web_root}, {"build_it", "scripts/build (npm ci && npm run build in web/)"}});
  return s.bound_port;
}

void HttpServer::handle_signals() {
  Impl& s = *impl_;
  s.signals.emplace(s.ioc, SIGINT, SIGTERM);
  s.signals->async_wait([this](beast::error_code ec, int signal) {
    if (ec) return;
    log_event(LogLevel::Info, "signal received", {{"signal", signal == SIGINT ? "SIGINT" : "SIGTERM"}});
    request_stop();
  });
}

void HttpServer::stop() {
  std::call_once(impl_->stop_once, [this] { impl_->stop(); });
}

void HttpServer::request_stop() {
  std::lock_guard lock(impl_->stopped_mutex);
  if (!impl_->stopper.joinable()) impl_->stopper = std::thread([this] { stop(); });
}

void HttpServer::wait() {
  std::unique_lock lock(impl_->stopped_mutex);
  impl_->stopped_cv.wait(lock, [&] { return impl_->stopped || !impl_->started; });
}

unsigned short HttpServer::port() const { return impl_->bound_port; }
JobRegistry& HttpServer::registry() { return impl_->registry; }

}  // namespace subflow
