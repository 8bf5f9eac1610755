#pragma once
// The service process (API.md; STYLE.md "Boost.Beast examples"): a Beast async listener
// (server/listener.h) with one session per connection on its own strand
// (server/http_session.h), the I/O threads, a small pool that runs the route handlers
// (api/routes.h) off the I/O threads, a render pool for result renderings and the job workers
// (server/job_workers.h). The only threads and sockets of Subflow live here.
//
// Threads:
//  - io_threads run the io_context: accept, read, write, SSE streaming, timers. They never run
//    engine work, so /healthz answers while both workers are busy;
//  - handler threads (2) run ApiService::handle (parsing and validating a job, cheap reads)
//    and post the response back to the session's strand;
//  - render threads (--render-threads, server/render_pool.h) run the renderings a handler
//    deferred (Response::deferred), so that GET /v1/info never waits behind a level-6 mesh;
//    their queue is bounded (full: 503 + Retry-After);
//  - workers run one job at a time each: take_next() from the registry's bounded FIFO queue,
//    run_job() with the shared BasisCache, the job's cancel flag and deadline.
// A worker only appends to the job's event log and notifies; SSE sessions pull from the log at
// their own pace, so a slow client never blocks a worker.
//
// Limits (issue 14): renderings kept within --render-cache-bytes across jobs and refused above
// --max-render-bytes (api/render_cache.h, api/result_route.cpp); --max-connections; a
// per-address --rate-limit; an idle (not total) timeout on downloads; accept back-off when
// descriptors run out.

#include <map>
#include <memory>
#include <string>

#include "server/server_config.h"

namespace subflow {

class JobRegistry;

class HttpServer {
 public:
  /// `documents`: the files of proto-schemas/ by name (served as /openapi.yaml, /v1/schemas/*).
  HttpServer(ServerConfig config, std::map<std::string, std::string> documents, std::string version);
  /// Stops (gracefully, see stop()) if still running.
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds, listens and starts every thread. Returns the bound port (the ephemeral one for
  /// port 0) and logs "listening on http://HOST:PORT". \throws std::runtime_error on bind errors.
  unsigned short start();
  /// Also stop on SIGINT/SIGTERM (for `subflow serve`; tests do not install it).
  void handle_signals();
  /// Graceful stop: refuse new jobs (POST and /readyz 503), cancel queued jobs, let running
  /// jobs finish for up to shutdown_grace and then cancel them, while still accepting and
  /// serving reads (status, results, events, metrics, health); then let event streams deliver
  /// their `done`, stop accepting, let answers in flight finish (up to 5 s), close
  /// connections, join every thread. Idempotent; not from an I/O thread.
  void stop();
  /// Starts stop() on a thread of its own (safe from anywhere, e.g. a signal handler).
  void request_stop();
  /// Blocks until the server has stopped (after stop() or request_stop()).
  void wait();

  unsigned short port() const;
  JobRegistry& registry();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace subflow
