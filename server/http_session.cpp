#include "server/http_session.h"

#include <array>
#include <cmath>
#include <sstream>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>

#include "engine/core/text.h"
#include "server/logging.h"
#include "server/request_checks.h"

namespace subflow {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

namespace {

/// A response body goes out in pieces of this size, each with a fresh idle timeout: a slow
/// client is cut when it stops reading, not when a large download takes long (issue 14: at
/// 1 MB/s a 54.6 MB glb was cut at 30 s).
constexpr std::size_t kPiece = 64 * 1024;
constexpr std::size_t kBigBody = 1024 * 1024;

std::string_view sv(beast::string_view s) { return {s.data(), s.size()}; }

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && ascii_lower(a) == ascii_lower(b);
}

}  // namespace

HttpSession::HttpSession(tcp::socket&& socket, ServerContext& context)
    : stream_(std::move(socket)), context_(context), keepalive_timer_(stream_.get_executor()) {
  ++context_.connections;
  beast::error_code ec;
  const auto remote = stream_.socket().remote_endpoint(ec);
  client_ = ec ? std::string("?") : remote.address().to_string();
}

HttpSession::~HttpSession() {
  end_request();
  --context_.connections;
}

void HttpSession::begin_request() {
  if (!in_flight_) ++context_.in_flight;
  in_flight_ = true;
}

void HttpSession::end_request() {
  if (in_flight_) --context_.in_flight;
  in_flight_ = false;
}

void HttpSession::run() {
  asio::dispatch(stream_.get_executor(), [self = shared_from_this()] { self->do_read(); });
}

void HttpSession::close() {
  asio::post(stream_.get_executor(), [self = shared_from_this()] { self->do_close(); });
}

void HttpSession::do_read() {
  if (closed_) return;
  parser_.emplace();
  parser_->body_limit(context_.config.max_body_bytes);
  start_ = {};
  request_id_.clear();
  method_.clear();
  target_.clear();
  stream_.expires_after(context_.config.idle_timeout);
  http::async_read_header(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_header, shared_from_this()));
}

void HttpSession::on_header(beast::error_code ec, std::size_t) {
  if (ec) return on_read_error(ec);
  start_ = Clock::now();
  begin_request();
  const auto& req = parser_->get();
  method_ = std::string(req.method_string());
  target_ = std::string(req.target());
  version_ = req.version();
  request_id_ = request_id_for(sv(req["X-Request-Id"]), context_.next_request++);
  if (auto problem = framing_problem(req.base())) return reply_early(problem_response(*problem));
  if (const auto length = parser_->content_length(); length && *length > context_.config.max_body_bytes)
    return reply_early(problem_response(make_problem(413, "payload-too-large", "Payload too large",
                                                     "the body exceeds the limit of " +
                                                         std::to_string(context_.config.max_body_bytes) + " bytes")));
  if (ascii_lower(sv(req[http::field::expect])) == "100-continue") {
    auto cont = std::make_shared<http::response<http::empty_body>>(http::status::continue_, req.version());
    http::async_write(stream_, *cont, [self = shared_from_this(), cont](beast::error_code ec2, std::size_t) {
      if (ec2) return self->do_close();
      self->read_body();
    });
    return;
  }
  read_body();
}

void HttpSession::read_body() {
  http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
}

void HttpSession::on_read_error(beast::error_code ec) {
  if (ec == http::error::body_limit)
    return reply_early(problem_response(make_problem(
        413, "payload-too-large", "Payload too large",
        "the body exceeds the limit of " + std::to_string(context_.config.max_body_bytes) + " bytes")));
  if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == asio::error::operation_aborted ||
      ec == asio::error::connection_reset || ec == asio::error::eof)
    return do_close();
  // A malformed request: answer 400 and close (the stream is out of sync).
  if (request_id_.empty()) request_id_ = request_id_for("", context_.next_request++);
  reply_early(problem_response(make_problem(400, "bad-request", "Bad request", "unreadable HTTP request: " + ec.message())));
}

/// An answer before the request was read to its end: the connection is out of sync, so it
/// closes after a lingering read (the client may still be sending the body).
void HttpSession::reply_early(Response r) {
  keep_alive_ = false;
  drain_on_close_ = true;
  if (start_ == Clock::time_point{}) start_ = Clock::now();
  send(std::move(r));
}

void HttpSession::on_read(beast::error_code ec, std::size_t) {
  if (ec) return on_read_error(ec);
  const auto& req = parser_->get();
  Request r;
  r.method = method_;
  std::tie(r.path, r.query) = split_target(target_);
  for (const auto& field : req) {
    std::string name = ascii_lower(sv(field.name_string()));
    auto [it, inserted] = r.headers.emplace(name, std::string(field.value()));
    if (!inserted) it->second += ", " + std::string(field.value());
  }
  r.body = req.body();
  keep_alive_ = req.keep_alive();
  dispatch(std::move(r));
}

void HttpSession::dispatch(Request r) {
  // Health probes are answered here, on the session's own executor: they are cheap and must
  // not queue behind slow handlers on the shared pool, nor be refused by the rate limit.
  if (r.path == "/healthz" || r.path == "/readyz") return on_response(handle_guarded(r));
  if (const auto wait = context_.rate_limiter.take(client_)) {
    Response limited = problem_response(make_problem(429, "rate-limited", "Too many requests",
                                                     "more than " + std::to_string(context_.config.rate_limit) +
                                                         " requests per second from this address; retry later"));
    limited.set_header("Retry-After", std::to_string(*wait));
    return on_response(std::move(limited));
  }
  stream_.expires_never();  // the handler may take a while (parsing a large job)
  asio::post(context_.handlers, [self = shared_from_this(), r = std::move(r)] {
    Response response = self->handle_guarded(r);
    if (response.deferred) return self->run_deferred(std::move(response));
    asio::post(self->stream_.get_executor(),
               [self, response = std::move(response)]() mutable { self->on_response(std::move(response)); });
  });
}

/// On a handler thread: hands a rendering to the render pool, whose response comes back to
/// this session's strand; a full pool is answered 503 at once.
void HttpSession::run_deferred(Response outer) {
  auto self = shared_from_this();
  auto task = [self, outer]() {
    Response inner;
    try {
      inner = outer.deferred();
    } catch (const std::exception& e) {
      log_event(LogLevel::Error, "render threw", {{"request_id", self->request_id_}, {"error", e.what()}});
      inner = problem_response(make_problem(500, "internal-error", "Internal error", "the result could not be rendered"));
    } catch (...) {
      inner = problem_response(make_problem(500, "internal-error", "Internal error", "the result could not be rendered"));
    }
    for (const auto& [k, v] : outer.headers)
      if (!iequals(k, "content-length") && inner.header(k).empty()) inner.set_header(k, v);
    asio::post(self->stream_.get_executor(), [self, inner = std::move(inner)]() mutable { self->on_response(std::move(inner)); });
  };
  if (context_.renders.try_post(std::move(task))) return;
  Response busy = problem_response(make_problem(503, "render-queue-full", "Render queue full",
                                                "every render place is taken; retry later"));
  busy.set_header("Retry-After", "2");
  for (const auto& [k, v] : outer.headers)
    if (!iequals(k, "content-length") && !iequals(k, "content-type") && !iequals(k, "content-disposition")) busy.set_header(k, v);
  asio::post(stream_.get_executor(), [self, busy = std::move(busy)]() mutable { self->on_response(std::move(busy)); });
}

/// The session boundary: nothing a request provokes may escape into the thread pools (an
/// exception there ends the process, and every job with it). ApiService::handle promises not
/// to throw; this holds even if a bug breaks that promise.
Response HttpSession::handle_guarded(const Request& r) {
  try {
    return context_.api.handle(r);
  } catch (const std::exception& e) {
    log_event(LogLevel::Error, "request handler threw", {{"request_id", request_id_}, {"error", escape_bytes(e.what(), true)}});
  } catch (...) {
    log_event(LogLevel::Error, "request handler threw", {{"request_id", request_id_}});
  }
  return problem_response(make_problem(500, "internal-error", "Internal error", "the request could not be handled"));
}

void HttpSession::on_response(Response r) {
  if (closed_) return;
  if (r.stream) return start_stream(std::move(r));
  send(std::move(r));
}

void HttpSession::send(Response r) {
  static const Body kEmpty = std::make_shared<const std::string>();
  const unsigned status = static_cast<unsigned>(r.status);
  auto res = std::make_shared<http::response<http::empty_body>>(static_cast<http::status>(r.status), version_);
  res->set(http::field::server, "subflow/" + context_.version);
  std::string declared_length;
  for (const auto& [k, v] : r.headers) {
    if (iequals(k, "content-length")) declared_length = v;
    else res->set(k, v);
  }
  res->set("X-Request-Id", request_id_);
  Body body = r.shared_body ? std::move(r.shared_body) : std::make_shared<const std::string>(std::move(r.body));
  std::size_t length = body->size();
  if (method_ == "HEAD" && length == 0 && !declared_length.empty()) {
    // The handler set the Content-Length of the GET body it left out.
    length = 0;
    for (const char c : declared_length)
      if (c >= '0' && c <= '9') length = length * 10 + static_cast<std::size_t>(c - '0');
  }
  const bool bodiless_status = status < 200 || status == 204 || status == 304;
  if (!bodiless_status) res->content_length(length);
  if (bodiless_status || method_ == "HEAD") body = kEmpty;
  const bool keep = keep_alive_ && !context_.stopping;
  res->keep_alive(keep);
  if (body->size() > kBigBody && !send_buffer_capped_) {
    // The kernel wakes a blocked writer only when a third of the send buffer is free; with an
    // autotuned buffer of several MB a client reading at 1 MB/s would show no progress for
    // over a second and be cut by the idle timeout. A bounded buffer makes progress visible
    // (about every 170 KB) at little cost to throughput on the networks this serves.
    beast::error_code ignored;
    stream_.socket().set_option(asio::socket_base::send_buffer_size(512 * 1024), ignored);
    send_buffer_capped_ = true;
  }
  // The header and the first piece go out in one write (one segment for a small response).
  std::ostringstream header_text;
  header_text << res->base();
  auto head = std::make_shared<const std::string>(header_text.str());
  const std::size_t first = std::min(kPiece, body->size());
  const std::array<asio::const_buffer, 2> buffers{asio::buffer(*head), asio::buffer(body->data(), first)};
  stream_.expires_after(context_.config.idle_timeout);
  asio::async_write(stream_, buffers,
                    [self = shared_from_this(), head, body = std::move(body), first, keep, status](beast::error_code ec,
                                                                                                std::size_t n) mutable {
                      if (ec) {
                        self->log_access(status, n);
                        return self->do_close();
                      }
                      self->write_body(std::move(body), first, n, keep, status);
                    });
}

void HttpSession::write_body(Body body, std::size_t offset, std::size_t sent, bool keep, unsigned status) {
  if (offset >= body->size()) {
    log_access(status, sent);
    end_request();
    if (!keep) return do_close();
    return do_read();
  }
  const std::size_t n = std::min(kPiece, body->size() - offset);
  stream_.expires_after(context_.config.idle_timeout);  // progress resets the timeout
  stream_.async_write_some(asio::buffer(body->data() + offset, n),
                           [self = shared_from_this(), body, offset, sent, keep, status](beast::error_code ec, std::size_t written) mutable {
                             if (ec) {
                               log_event(LogLevel::Debug, "download cut", {{"request_id", self->request_id_}, {"error", ec.message()}});
                               self->log_access(status, sent + written);
                               return self->do_close();
                             }
                             self->write_body(std::move(body), offset + written, sent + written, keep, status);
                           });
}

void HttpSession::log_access(unsigned status, std::size_t bytes) {
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start_).count();
  log_event(status >= 500 ? LogLevel::Warn : LogLevel::Info, "request",
            {{"request_id", request_id_},
             {"method", method_.empty() ? "-" : escape_bytes(method_, true)},
             {"target", target_.empty() ? "-" : escape_bytes(target_, true)},
             {"status", status},
             {"bytes", bytes},
             {"duration_ms", std::round(ms * 1000) / 1000}});
}

// --- Server-Sent Events ----------------------------------------------------------------------

void HttpSession::start_stream(Response r) {
  job_id_ = r.stream->job_id;
  last_event_ = r.stream->after_event_id;
  // HTTP/1.0 has no chunked coding (RFC 1945): the events go out as they are and the end of
  // the connection ends the stream.
  chunked_ = version_ >= 11;
  auto res = std::make_shared<http::response<http::empty_body>>(http::status::ok, version_);
  res->set(http::field::server, "subflow/" + context_.version);
  for (const auto& [k, v] : r.headers) res->set(k, v);
  res->set("X-Request-Id", request_id_);
  res->keep_alive(false);
  if (chunked_) res->chunked(true);
  auto serializer = std::make_shared<http::response_serializer<http::empty_body>>(*res);
  stream_.expires_after(context_.config.idle_timeout);
  streaming_ = true;
  ++context_.live_streams;
  end_request();  // counted as a stream from here on
  http::async_write_header(stream_, *serializer, [self = shared_from_this(), res, serializer](beast::error_code ec, std::size_t) {
    if (ec) return self->do_close();
    self->stream_.expires_never();
    std::weak_ptr<HttpSession> weak = self;
    self->token_ = self->context_.registry.subscribe(self->job_id_, [weak] {
      if (auto s = weak.lock()) asio::post(s->stream_.get_executor(), [s] { s->pump(); });
    });
    self->arm_keepalive();
    self->pump();
  });
}

/// Writes whatever the job's log holds beyond last_event_ (one write in flight at a time).
void HttpSession::pump() {
  if (closed_ || writing_ || ending_) return;
  EventBatch batch = context_.registry.events_after(job_id_, last_event_, 256);
  if (!batch.found) return end_stream();
  if (batch.events.empty()) {
    if (batch.complete) end_stream();
    return;
  }
  out_.clear();
  for (const JobEvent& e : batch.events) out_ += ApiService::sse_frame(e);
  const std::uint64_t last = batch.events.back().id;
  const bool complete = batch.complete;
  write_events([self = shared_from_this(), last, complete] {
    self->last_event_ = last;
    if (complete) return self->end_stream();
    self->pump();
  });
}

void HttpSession::write_events(std::function<void()> next) {
  writing_ = true;
  stream_.expires_after(context_.config.idle_timeout);  // a vanished client times out here
  auto done = [self = shared_from_this(), next = std::move(next)](beast::error_code ec, std::size_t bytes) {
    self->writing_ = false;
    self->stream_bytes_ += bytes;
    if (ec) return self->do_close();
    self->stream_.expires_never();
    if (self->ending_) return self->write_end();
    next();
  };
  if (chunked_) asio::async_write(stream_, http::make_chunk(asio::buffer(out_)), std::move(done));
  else asio::async_write(stream_, asio::buffer(out_), std::move(done));
}

void HttpSession::arm_keepalive() {
  keepalive_timer_.expires_after(context_.config.sse_keepalive);
  keepalive_timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
    if (ec || self->closed_ || self->ending_) return;
    if (!self->writing_) {
      self->out_ = ": keep-alive\n\n";
      self->write_events([self] { self->pump(); });
    }
    self->arm_keepalive();
  });
}

void HttpSession::end_stream() {
  if (ending_ || closed_) return;
  ending_ = true;
  keepalive_timer_.cancel();
  if (!writing_) write_end();  // else the write's completion calls it
}

void HttpSession::write_end() {
  if (!chunked_) return do_close();
  stream_.expires_after(context_.config.idle_timeout);
  asio::async_write(stream_, http::make_chunk_last(), [self = shared_from_this()](beast::error_code, std::size_t) { self->do_close(); });
}

/// Lingering close after an early reply: stop sending, read and discard what the client
/// still sends (for up to 2 s), so that our response is not lost to a connection reset.
void HttpSession::drain_and_close() {
  drain_on_close_ = false;
  beast::error_code ec;
  stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
  stream_.expires_after(std::chrono::seconds(2));
  drain(std::make_shared<std::array<char, 16384>>());
}

void HttpSession::drain(std::shared_ptr<std::array<char, 16384>> scratch) {
  stream_.async_read_some(asio::buffer(*scratch), [self = shared_from_this(), scratch](beast::error_code ec, std::size_t) {
    if (ec) return self->do_close();
    self->drain(scratch);
  });
}

void HttpSession::do_close() {
  if (closed_) return;
  if (drain_on_close_) return drain_and_close();
  closed_ = true;
  end_request();
  keepalive_timer_.cancel();
  if (streaming_) {
    if (token_) context_.registry.unsubscribe(job_id_, token_);
    --context_.live_streams;
    log_access(200, stream_bytes_);
  }
  beast::error_code ec;
  stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
  stream_.close();
}

}  // namespace subflow
