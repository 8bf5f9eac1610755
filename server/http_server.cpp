// Assembly and shutdown of the service: the pieces live in files of their own
// (server/listener.h accepts, server/http_session.h serves a connection, server/render_pool.h
// renders results, server/job_workers.h runs jobs); this file wires them and stops them in order.

#include "server/http_server.h"

#include <algorithm>
#include <condition_variable>
#include <csignal>
#include <mutex>
#include <thread>
#include <vector>

#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/thread_pool.hpp>

#include "api/job_registry.h"
#include "api/render_cache.h"
#include "api/routes.h"
#include "api/static_site.h"
#include "server/http_session.h"
#include "server/job_workers.h"
#include "server/listener.h"
#include "server/logging.h"
#include "server/rate_limiter.h"
#include "server/render_pool.h"
#include "server/server_context.h"

namespace subflow {

namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;

struct HttpServer::Impl {
  ServerConfig config;
  std::string version;
  JobRegistry registry;
  BasisCache cache;
  std::shared_ptr<RenderCache> renders_kept;
  ApiService api;

  asio::io_context ioc;
  asio::executor_work_guard<asio::io_context::executor_type> work;
  asio::steady_timer sweep_timer;
  std::optional<asio::signal_set> signals;
  asio::thread_pool handlers{2};
  RenderPool render_pool;
  RateLimiter rate_limiter;
  ServerContext context;
  Listener listener;
  JobWorkers workers;
  std::vector<std::thread> io_threads;
  unsigned short bound_port = 0;

  std::mutex sessions_mutex;
  std::vector<std::weak_ptr<HttpSession>> sessions;

  std::once_flag stop_once;
  std::thread stopper;
  std::mutex stopped_mutex;
  std::condition_variable stopped_cv;
  bool stopped = false, started = false;

  Impl(ServerConfig c, std::map<std::string, std::string> documents, std::string v)
      : config(std::move(c)),
        version(std::move(v)),
        registry(registry_limits(config)),
        cache(config.cache_bytes),
        renders_kept(std::make_shared<RenderCache>(config.render_cache_bytes)),
        api(registry, cache, service_settings(config, std::move(documents), version, renders_kept)),
        ioc(static_cast<int>(config.io_threads)),
        work(asio::make_work_guard(ioc)),
        sweep_timer(ioc),
        render_pool(config.render_threads, config.render_queue_capacity),
        rate_limiter(config.rate_limit, config.rate_limit_burst),
        context{config, version, api, registry, handlers, render_pool, rate_limiter},
        listener(ioc, context, [this](asio::ip::tcp::socket socket) { add_session(std::move(socket)); }),
        workers(registry, cache, config) {}

  static RegistryLimits registry_limits(const ServerConfig& c) {
    RegistryLimits l(c.queue_capacity, c.result_ttl);
    l.finished_jobs_bytes = c.finished_jobs_bytes;
    l.finished_jobs_spill_bytes = c.finished_jobs_spill_bytes;
    l.job_metrics_memory_bytes = c.job_metrics_memory_bytes;
    l.spill_directory = c.spill_dir;
    return l;
  }

  static ServiceSettings service_settings(const ServerConfig& c, std::map<std::string, std::string> documents,
                                          const std::string& version, std::shared_ptr<RenderCache> renders) {
    ServiceSettings s;
    s.version = version;
    s.workers = c.workers;
    s.job_threads = c.job_threads;
    s.max_body_bytes = c.max_body_bytes;
    s.job_time_limit = c.job_time_limit;
    s.api_keys = c.api_keys;
    s.max_steps = c.max_steps;
    s.job_limits.max_depth = c.max_json_depth;
    s.job_limits.max_vertices = c.max_vertices;
    s.job_limits.max_faces = c.max_faces;
    s.max_job_bytes = c.max_job_bytes;
    // The server's own bounds, for /v1/info (the routes do not enforce them).
    s.server_limits = {{"max_connections", c.max_connections},
                       {"rate_limit_per_second", c.rate_limit},
                       {"rate_limit_burst", c.rate_limit_burst},
                       {"render_threads", c.render_threads},
                       {"render_queue_capacity", c.render_queue_capacity},
                       {"render_cache_bytes", c.render_cache_bytes},
                       {"idle_timeout_seconds", c.idle_timeout.count()},
                       {"shutdown_grace_seconds", c.shutdown_grace.count()}};
    s.cors_origins = c.cors_origins;
    s.documents = std::move(documents);
    s.web_root = c.web_root;
    s.render_cache = std::move(renders);
    s.max_render_bytes = c.max_render_bytes;
    s.defer_renders = true;
    return s;
  }

  void add_session(asio::ip::tcp::socket socket) {
    auto session = std::make_shared<HttpSession>(std::move(socket), context);
    {
      std::lock_guard lock(sessions_mutex);
      std::erase_if(sessions, [](const std::weak_ptr<HttpSession>& w) { return w.expired(); });
      sessions.push_back(session);
    }
    session->run();
  }

  void schedule_sweep();
  void stop();
  void close_sessions();
};

void HttpServer::Impl::schedule_sweep() {
  sweep_timer.expires_after(std::chrono::seconds(std::clamp<long long>(config.result_ttl.count() / 4, 1, 30)));
  sweep_timer.async_wait([this](boost::system::error_code ec) {
    if (ec) return;
    if (const std::size_t n = registry.sweep()) log_event(LogLevel::Info, "results expired", {{"count", n}});
    schedule_sweep();
  });
}

void HttpServer::Impl::close_sessions() {
  std::vector<std::shared_ptr<HttpSession>> live;
  {
    std::lock_guard lock(sessions_mutex);
    for (const auto& w : sessions)
      if (auto s = w.lock()) live.push_back(std::move(s));
  }
  for (const auto& s : live) s->close();
}

void HttpServer::Impl::stop() {
  if (!started) return;
  context.stopping = true;
  log_event(LogLevel::Info, "stopping", {{"running_jobs", registry.running()}, {"grace_seconds", config.shutdown_grace.count()}});
  // The grace period: new jobs are refused (POST 503, /readyz 503) and queued ones cancelled,
  // but the listener stays open, so that status, events and the results of jobs that finish
  // meanwhile can still be fetched (issue 14).
  registry.close();
  const auto deadline = Clock::now() + config.shutdown_grace;
  while (registry.running() > 0 && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  if (registry.running() > 0) {
    log_event(LogLevel::Warn, "grace period over: cancelling running jobs", {{"running_jobs", registry.running()}});
    registry.cancel_running();
  }
  workers.join();
  // Event streams end by themselves once their job's `done` is written; give them a moment.
  const auto flush_deadline = Clock::now() + std::chrono::seconds(2);
  while (Clock::now() < flush_deadline && context.live_streams > 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  // Answers being written (a result download that started in the grace) may finish; nothing
  // new is accepted meanwhile, and a connection closes after its current response.
  listener.close();
  const auto drain_deadline = Clock::now() + std::chrono::seconds(5);
  while (Clock::now() < drain_deadline && context.in_flight > 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  close_sessions();
  render_pool.stop();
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
  s.bound_port = s.listener.open(s.config.host, s.config.port);
  s.started = true;
  s.listener.start();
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
  s.workers.start(s.config.workers);
  const bool v6 = s.config.host.find(':') != std::string::npos;
  const std::string url = "http://" + (v6 ? "[" + s.config.host + "]" : s.config.host) + ":" + std::to_string(s.bound_port);
  log_event(LogLevel::Info, "listening on " + url,
            {{"port", s.bound_port}, {"workers", s.config.workers}, {"queue_capacity", s.config.queue_capacity},
             {"render_threads", s.config.render_threads}, {"max_connections", s.config.max_connections},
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
  s.signals->async_wait([this](boost::system::error_code ec, int signal) {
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
