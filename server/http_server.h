#pragma once
// The service process (API.md; STYLE.md "Boost.Beast examples"): a Beast async listener with
// one session per connection on its own strand, the I/O threads, a small pool that runs the
// route handlers (api/routes.h) off the I/O threads, and the job workers. The only threads and
// sockets of Subflow live here.
//
// Threads:
//  - io_threads run the io_context: accept, read, write, SSE streaming, timers. They never run
//    engine work, so /healthz answers while both workers are busy;
//  - handler threads (2) run ApiService::handle (parsing and validating a job, rendering a
//    result) and post the response back to the session's strand;
//  - workers run one job at a time each: take_next() from the registry's bounded FIFO queue,
//    run_job() with the shared BasisCache, the job's cancel flag and deadline.
// A worker only appends to the job's event log and notifies; SSE sessions pull from the log at
// their own pace, so a slow client never blocks a worker.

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
  /// Graceful stop: stop accepting, refuse new jobs (503), cancel queued jobs, let running
  /// jobs finish for up to shutdown_grace and then cancel them, let event streams deliver
  /// their `done`, close connections, join every thread. Idempotent; not from an I/O thread.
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
