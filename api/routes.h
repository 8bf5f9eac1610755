#pragma once
// The HTTP API (API.md; proto-schemas/openapi.yaml) as a pure function Request → Response over
// the job registry and the basis cache. No sockets, no threads: server/http_session.cpp calls
// handle() for every request (off the I/O thread) and runs the event stream a Response asks for.

#include <chrono>
#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "api/http_types.h"
#include "api/job_registry.h"
#include "engine/flow/basis_cache.h"

namespace subflow {

class RenderCache;

struct ServiceSettings {
  std::string version = "0.0.0";
  std::size_t workers = 2;
  std::size_t job_threads = 1;  // threads of each job's per-step loops (reported by /v1/info)
  std::size_t max_body_bytes = 16u << 20;
  std::chrono::seconds job_time_limit{0};  // 0: none (reported by /v1/info)
  /// API keys; with any, every /v1 call needs "Authorization: Bearer KEY" with one of them, and
  /// a job belongs to the key that submitted it: another key's job answers 404 on every
  /// /v1/jobs/{id} route and is not listed. Without keys every caller sees every job.
  std::vector<std::string> api_keys;
  /// Largest flow.max_steps a job may ask for (422 at /flow/max_steps beyond): with the metrics
  /// spill this bounds a job's history (112 bytes a row on disk) whatever its tolerance.
  int max_steps = 100'000;
  /// What one job document may hold (depth, mesh size, parsed size; api/job.h).
  JobLimits job_limits;
  /// A job whose estimated peak memory (engine/flow/memory_estimate.h) is above this is
  /// refused at submit (422 limit-exceeded naming /flow/quadrature_level or /mesh).
  std::size_t max_job_bytes = std::size_t{4} << 30;
  std::vector<std::string> cors_origins;   // allowed Origins; "*" allows any
  int retry_after_seconds = 5;             // Retry-After of 503 queue-full
  /// DELETE of a running job waits this long for it to stop (then answers 202).
  std::chrono::milliseconds cancel_wait{2000};
  /// The files of proto-schemas/ by name ("openapi.yaml", "job.schema.json", ...).
  std::map<std::string, std::string> documents;
  /// The built web front-end (web/dist) served at "/" and every non-API path (api/static_site.h);
  /// empty or without index.html: "/" is a small built-in page saying how to build it.
  std::string web_root;
  /// Renderings of results kept across jobs within a byte budget (api/render_cache.h); null:
  /// none kept beyond the downloads that hold them.
  std::shared_ptr<RenderCache> render_cache;
  /// A rendering whose estimated size exceeds this is refused (422 at the `level` parameter).
  std::size_t max_render_bytes = std::size_t{256} << 20;
  /// true: a rendering the cache does not hold is returned as Response::deferred, for the
  /// server to run off its request threads; false: rendered inside handle().
  bool defer_renders = false;
  /// Bounds the server enforces itself (connections, rate, render threads, timeouts), shown
  /// by /v1/info beside those of the routes; an object, or null.
  nlohmann::json server_limits;
};

class ApiService {
 public:
  ApiService(JobRegistry& registry, BasisCache& cache, ServiceSettings settings);

  /// Answers one request. Never throws: failures are problem+json responses (500 for bugs).
  Response handle(const Request& request) const;

  /// The Prometheus text of GET /metrics.
  std::string prometheus_text() const;

  /// One SSE frame: "id: N\nevent: TYPE\ndata: JSON\n\n".
  static std::string sse_frame(const JobEvent& event);

  const ServiceSettings& settings() const { return settings_; }

 private:
  Response route(const Request& request) const;
  Response submit(const Request& request) const;
  Response list(const Request& request) const;
  Response job_route(const Request& request, const std::string& id, const std::string& tail) const;
  Response result(const Request& request, const std::string& id) const;
  Response info() const;
  void add_cors(const Request& request, Response& response) const;
  /// Who calls: "" without API keys, "key-N" (N: the index of the key presented) with them,
  /// nullopt when keys are configured and none matches. Compares with every key in constant time.
  std::optional<std::string> caller(const Request& request) const;

  JobRegistry& registry_;
  BasisCache& cache_;
  const ServiceSettings settings_;
  const std::vector<std::string> keys_;  // the non-empty api_keys
};

}  // namespace subflow
