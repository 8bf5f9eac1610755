#pragma once
// `subflow serve` settings (API.md "Server settings"): every flag also an environment variable
// SUBFLOW_<NAME> (upper case, '-' as '_'); flags win over the environment.

#include <chrono>
#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace subflow {

/// The folder of the built web front-end when --web-root is not given: this source tree's
/// web/dist (compiled in, so `build/subflow serve` finds what `scripts/build` made); the
/// container sets SUBFLOW_WEB_ROOT=/usr/share/subflow/web instead.
std::string default_web_root();

struct ServerConfig {
  std::string host = "127.0.0.1";           // --host; the container uses 0.0.0.0
  unsigned short port = 8080;               // --port; 0 = an ephemeral port (logged)
  std::size_t workers = 2;                  // --workers: jobs running at once
  std::size_t job_threads = 1;              // --job-threads: threads of one job's geometry and assembly
  std::size_t queue_capacity = 16;          // --queue-capacity: queued jobs beyond the running ones
  std::size_t cache_bytes = 512u << 20;     // --cache-bytes: basis cache byte limit (k/M/G suffixes)
  std::size_t max_body_bytes = 16u << 20;   // --max-body-bytes: larger requests get 413
  std::chrono::seconds job_time_limit{600}; // --job-time-limit: per job (s/m/h suffixes; 0 = none)
  std::chrono::seconds result_ttl{3600};    // --result-ttl: results are dropped this long after finishing
  std::chrono::seconds shutdown_grace{10};  // --shutdown-grace: running jobs may finish this long on SIGTERM
  std::string log_level = "info";           // --log-level: trace|debug|info|warn|error|off
  std::string log_format = "text";          // --log-format: text|json
  std::vector<std::string> api_keys;        // --api-key: comma-separated keys; then /v1 needs
                                            // Authorization: Bearer KEY, and a job is seen by its key only
  std::vector<std::string> cors_origins;    // --cors-origins: comma-separated allowed origins, or *
  std::size_t io_threads = 1;               // --io-threads: threads running the sockets
  std::chrono::seconds idle_timeout{30};    // --idle-timeout: keep-alive and read/write timeout
  std::chrono::milliseconds sse_keepalive{15000};  // --sse-keepalive: comment lines on quiet streams
  std::string web_root = default_web_root();       // --web-root: the built web front-end served at /
  // What one client or job may make the service hold (issue 14; README "Limits").
  std::size_t render_threads = 1;                  // --render-threads: threads rendering results
  std::size_t render_queue_capacity = 8;           // --render-queue-capacity: renders waiting; more get 503
  std::size_t render_cache_bytes = std::size_t{256} << 20;  // --render-cache-bytes: kept renderings, all jobs
  std::size_t max_render_bytes = std::size_t{256} << 20;    // --max-render-bytes: larger renders get 422
  std::size_t max_connections = 256;               // --max-connections: more get 503 and are closed
  double rate_limit = 50;                          // --rate-limit: requests/s per client address (0 = off)
  double rate_limit_burst = 100;                   // --rate-limit-burst: requests a client may send at once
  int max_steps = 100'000;                         // --max-steps: largest flow.max_steps a job may ask for
  std::size_t max_json_depth = 32;                 // --max-json-depth: nesting of a job document
  std::size_t max_vertices = 200'000;              // --max-vertices: control vertices of a job's mesh
  std::size_t max_faces = 200'000;                 // --max-faces: control faces of a job's mesh
  std::size_t max_job_bytes = std::size_t{4} << 30;         // --max-job-memory: estimated peak per job
  std::size_t finished_jobs_bytes = std::size_t{512} << 20; // --finished-jobs-bytes: kept finished jobs
  std::size_t finished_jobs_spill_bytes = std::size_t{1} << 30;  // --finished-jobs-spill-bytes: their files
  std::size_t job_metrics_memory_bytes = std::size_t{4} << 20;   // --job-metrics-memory: rows kept in memory per job
  std::string spill_dir;                           // --spill-dir: metrics beyond that (default: a private temp dir)
};

/// The usage text of `subflow serve`.
std::string_view serve_usage();

/// Parses flags after "serve" over the environment (`getenv` looks a SUBFLOW_* name up).
/// \throws std::invalid_argument naming the flag or variable and the bad value.
ServerConfig parse_server_config(std::span<const std::string_view> args,
                                 const std::function<std::optional<std::string>(const std::string&)>& getenv);

/// "512M" → 536870912 (k, M, G binary suffixes; plain bytes otherwise).
std::optional<std::size_t> parse_bytes(std::string_view s);
/// "90" or "90s" → 90 s, "5m", "2h", "250ms" (rounded up to whole seconds is not done: ms kept).
std::optional<std::chrono::milliseconds> parse_duration(std::string_view s);

}  // namespace subflow
