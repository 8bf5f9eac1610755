#include "server/server_config.h"

#include <cctype>
#include <charconv>
#include <cstdint>
#include <stdexcept>

namespace subflow {
namespace {

constexpr std::string_view kUsage =
    "usage: subflow serve [flags]   (each flag also SUBFLOW_<FLAG> in the environment, e.g. SUBFLOW_PORT)\n"
    "  --host H              address to bind (127.0.0.1; 0.0.0.0 in the container)\n"
    "  --port N              TCP port (8080); 0 picks a free port and logs it\n"
    "  --workers N           jobs running at once (2)\n"
    "  --job-threads N       threads each job's knot geometry and assembly use (1: with\n"
    "                        --workers 2 on two cores every core is busy already)\n"
    "  --queue-capacity N    jobs waiting beyond the running ones (16); more get 503 + Retry-After\n"
    "  --cache-bytes B       basis cache limit (512M; k/M/G suffixes)\n"
    "  --max-body-bytes B    request body limit (16M); larger requests get 413\n"
    "  --job-time-limit D    per-job time limit (600s; s/m/h/ms suffixes; 0 = none)\n"
    "  --result-ttl D        results are dropped this long after the job finished (1h)\n"
    "  --shutdown-grace D    on SIGINT/SIGTERM running jobs may finish this long, then are cancelled (10s)\n"
    "  --log-level L         trace|debug|info|warn|error|off (info)\n"
    "  --log-format F        text|json (text)\n"
    "  --api-key KEYS        require Authorization: Bearer KEY on /v1 (health endpoints stay open);\n"
    "                        several comma-separated keys: each sees only the jobs it made\n"
    "  --cors-origins LIST   comma-separated allowed origins for browsers, or *\n"
    "  --io-threads N        threads serving sockets (1)\n"
    "  --idle-timeout D      keep-alive / read / write timeout (30s)\n"
    "  --sse-keepalive D     comment line on quiet event streams (15s)\n"
    "  --web-root DIR        the built web front-end served at / (web/dist of the source tree);\n"
    "                        without it / is a small page saying how to build the front-end\n"
    "limits (what one client or job may make the service hold; GET /v1/info lists them):\n"
    "  --max-connections N   open connections (256); more are answered 503 and closed\n"
    "  --rate-limit R        requests per second per client address (50; 0 = off); beyond: 429\n"
    "  --rate-limit-burst N  requests a client may send at once (100)\n"
    "  --render-threads N    threads rendering results off the request threads (1)\n"
    "  --render-queue-capacity N  renders waiting for them (8); more get 503 + Retry-After\n"
    "  --render-cache-bytes B     renderings kept across all jobs, least recently used first out (256M)\n"
    "  --max-render-bytes B  one rendering's estimated size (256M); larger get 422 at ?level\n"
    "  --max-steps N         largest flow.max_steps (100000); larger get 422\n"
    "  --max-json-depth N    nesting of a job document (32)\n"
    "  --max-vertices N      control vertices of a job's mesh (200000)\n"
    "  --max-faces N         control faces of a job's mesh (200000)\n"
    "  --max-job-memory B    a job's estimated peak memory (4G); larger get 422 at submit\n"
    "  --finished-jobs-bytes B  memory of finished jobs kept, oldest forgotten first (512M)\n"
    "  --finished-jobs-spill-bytes B  their metrics files (1G)\n"
    "  --job-metrics-memory B  a job's metrics rows kept in memory; older rows go to a file (4M)\n"
    "  --spill-dir DIR       where those files go (a private folder under $TMPDIR)\n";

template <class T>
std::optional<T> parse_int(std::string_view s) {
  T v{};
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return v;
}

/// "a, b ,c" → {"a", "b", "c"} (blanks around items and empty items dropped).
std::vector<std::string> comma_list(std::string_view rest) {
  std::vector<std::string> out;
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    std::string_view item = rest.substr(0, comma);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    if (!item.empty()) out.emplace_back(item);
    if (comma == std::string_view::npos) break;
    rest = rest.substr(comma + 1);
  }
  return out;
}

/// A non-negative finite number of requests ("50", "2.5").
std::optional<double> parse_rate(std::string_view s) {
  double v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size() || !(v >= 0) || v > 1e9) return std::nullopt;
  return v;
}

}  // namespace

std::string_view serve_usage() { return kUsage; }

std::string default_web_root() {
#ifdef SUBFLOW_DEFAULT_WEB_ROOT
  return SUBFLOW_DEFAULT_WEB_ROOT;
#else
  return {};
#endif
}

std::optional<std::size_t> parse_bytes(std::string_view s) {
  std::size_t factor = 1;
  if (!s.empty()) {
    const char c = s.back();
    if (c == 'k' || c == 'K') factor = 1u << 10;
    else if (c == 'm' || c == 'M') factor = 1u << 20;
    else if (c == 'g' || c == 'G') factor = std::size_t{1} << 30;
    if (factor != 1) s.remove_suffix(1);
  }
  const auto n = parse_int<std::size_t>(s);
  if (!n || *n > SIZE_MAX / factor) return std::nullopt;
  return *n * factor;
}

std::optional<std::chrono::milliseconds> parse_duration(std::string_view s) {
  long long factor = 1000;
  if (s.size() > 2 && s.substr(s.size() - 2) == "ms") {
    factor = 1;
    s.remove_suffix(2);
  } else if (!s.empty() && (s.back() == 's' || s.back() == 'm' || s.back() == 'h')) {
    factor = s.back() == 's' ? 1000 : s.back() == 'm' ? 60000 : 3600000;
    s.remove_suffix(1);
  }
  const auto n = parse_int<long long>(s);
  if (!n || *n < 0 || *n > (1LL << 40)) return std::nullopt;
  return std::chrono::milliseconds(*n * factor);
}

ServerConfig parse_server_config(std::span<const std::string_view> args,
                                 const std::function<std::optional<std::string>(const std::string&)>& getenv) {
  ServerConfig c;
  auto bad = [](const std::string& what, std::string_view value, const char* expected) {
    throw std::invalid_argument(what + ": " + expected + ", not '" + std::string(value) + "'");
  };
  auto seconds = [&](const std::string& what, std::string_view v) {
    const auto d = parse_duration(v);
    if (!d) bad(what, v, "a duration like 90, 90s, 5m, 2h or 250ms");
    return std::chrono::duration_cast<std::chrono::seconds>(*d + std::chrono::milliseconds(999));
  };
  auto count = [&](const std::string& what, std::string_view v, std::size_t min) {
    const auto n = parse_int<std::size_t>(v);
    if (!n || *n < min) bad(what, v, min ? "a whole number >= 1" : "a whole number");
    return *n;
  };
  auto apply = [&](std::string_view name, std::string_view v, const std::string& what) {
    if (name == "host") c.host = v;
    else if (name == "port") {
      const auto n = parse_int<unsigned short>(v);
      if (!n) bad(what, v, "a port number 0..65535");
      c.port = *n;
    } else if (name == "workers") c.workers = count(what, v, 1);
    else if (name == "job-threads") c.job_threads = count(what, v, 1);
    else if (name == "queue-capacity") c.queue_capacity = count(what, v, 1);
    else if (name == "io-threads") c.io_threads = count(what, v, 1);
    else if (name == "cache-bytes" || name == "max-body-bytes") {
      const auto b = parse_bytes(v);
      if (!b || *b == 0) bad(what, v, "a byte count like 1048576, 512k, 64M or 2G");
      (name == "cache-bytes" ? c.cache_bytes : c.max_body_bytes) = *b;
    } else if (name == "job-time-limit") c.job_time_limit = seconds(what, v);
    else if (name == "result-ttl") c.result_ttl = seconds(what, v);
    else if (name == "shutdown-grace") c.shutdown_grace = seconds(what, v);
    else if (name == "idle-timeout") c.idle_timeout = seconds(what, v);
    else if (name == "sse-keepalive") {
      const auto d = parse_duration(v);
      if (!d || d->count() == 0) bad(what, v, "a positive duration");
      c.sse_keepalive = *d;
    } else if (name == "log-level") {
      if (v != "trace" && v != "debug" && v != "info" && v != "warn" && v != "error" && v != "off")
        bad(what, v, "trace, debug, info, warn, error or off");
      c.log_level = v;
    } else if (name == "log-format") {
      if (v != "text" && v != "json") bad(what, v, "text or json");
      c.log_format = v;
    } else if (name == "api-key") c.api_keys = comma_list(v);
    else if (name == "web-root") c.web_root = v;
    else if (name == "cors-origins") c.cors_origins = comma_list(v);
    else if (name == "spill-dir") c.spill_dir = v;
    else if (name == "render-threads") c.render_threads = count(what, v, 1);
    else if (name == "render-queue-capacity") c.render_queue_capacity = count(what, v, 1);
    else if (name == "max-connections") c.max_connections = count(what, v, 1);
    else if (name == "max-json-depth") c.max_json_depth = count(what, v, 1);
    else if (name == "max-vertices") c.max_vertices = count(what, v, 1);
    else if (name == "max-faces") c.max_faces = count(what, v, 1);
    else if (name == "max-steps") {
      const auto n = parse_int<int>(v);
      if (!n || *n < 0) bad(what, v, "a whole number");
      c.max_steps = *n;
    } else if (name == "rate-limit" || name == "rate-limit-burst") {
      const auto r = parse_rate(v);
      if (!r) bad(what, v, "a number of requests, like 50 or 2.5");
      (name == "rate-limit" ? c.rate_limit : c.rate_limit_burst) = *r;
    } else if (std::size_t* b = name == "render-cache-bytes"          ? &c.render_cache_bytes
                                : name == "max-render-bytes"          ? &c.max_render_bytes
                                : name == "max-job-memory"            ? &c.max_job_bytes
                                : name == "finished-jobs-bytes"       ? &c.finished_jobs_bytes
                                : name == "finished-jobs-spill-bytes" ? &c.finished_jobs_spill_bytes
                                : name == "job-metrics-memory"        ? &c.job_metrics_memory_bytes
                                                                      : nullptr) {
      const auto n = parse_bytes(v);
      if (!n || *n == 0) bad(what, v, "a byte count like 1048576, 512k, 64M or 2G");
      *b = *n;
    } else {
      return false;
    }
    return true;
  };
  static constexpr std::string_view kNames[] = {"host", "port", "workers", "job-threads", "queue-capacity", "cache-bytes", "max-body-bytes",
                                                "job-time-limit", "result-ttl", "shutdown-grace", "log-level", "log-format",
                                                "api-key", "cors-origins", "io-threads", "idle-timeout", "sse-keepalive",
                                                "web-root", "max-connections", "rate-limit", "rate-limit-burst",
                                                "render-threads", "render-queue-capacity", "render-cache-bytes",
                                                "max-render-bytes", "max-steps", "max-json-depth", "max-vertices",
                                                "max-faces", "max-job-memory", "finished-jobs-bytes",
                                                "finished-jobs-spill-bytes", "job-metrics-memory", "spill-dir"};
  for (std::string_view name : kNames) {
    std::string env = "SUBFLOW_";
    for (char ch : name) env += ch == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    if (const auto v = getenv(env); v && !v->empty()) apply(name, *v, env);
  }
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string_view arg = args[i];
    if (arg.substr(0, 2) != "--") throw std::invalid_argument("unexpected argument '" + std::string(arg) + "'");
    arg.remove_prefix(2);
    std::string_view value;
    if (const auto eq = arg.find('='); eq != std::string_view::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
    } else {
      if (i + 1 >= args.size()) throw std::invalid_argument("--" + std::string(arg) + " needs a value");
      value = args[++i];
    }
    if (!apply(arg, value, "--" + std::string(arg))) throw std::invalid_argument("unknown flag --" + std::string(arg));
  }
  return c;
}

}  // namespace subflow
