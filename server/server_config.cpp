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
    "  --api-key KEY         require Authorization: Bearer KEY on /v1 (health endpoints stay open)\n"
    "  --cors-origins LIST   comma-separated allowed origins for browsers, or *\n"
    "  --io-threads N        threads serving sockets (1)\n"
    "  --idle-timeout D      keep-alive / read / write timeout (30s)\n"
    "  --sse-keepalive D     comment line on quiet event streams (15s)\n"
    "  --web-root DIR        the built web front-end served at / (web/dist of the source tree);\n"
    "                        without it / is a small page saying how to build the front-end\n";

template <class T>
std::optional<T> parse_int(std::string_view s) {
  T v{};
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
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
    } else if (name == "api-key") c.api_key = v;
    else if (name == "web-root") c.web_root = v;
    else if (name == "cors-origins") {
      c.cors_origins.clear();
      std::string_view rest = v;
      while (!rest.empty()) {
        const auto comma = rest.find(',');
        std::string_view item = rest.substr(0, comma);
        while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
        while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
        if (!item.empty()) c.cors_origins.emplace_back(item);
        if (comma == std::string_view::npos) break;
        rest = rest.substr(comma + 1);
      }
    } else {
      return false;
    }
    return true;
  };
  static constexpr std::string_view kNames[] = {"host", "port", "workers", "job-threads", "queue-capacity", "cache-bytes", "max-body-bytes",
                                                "job-time-limit", "result-ttl", "shutdown-grace", "log-level", "log-format",
                                                "api-key", "cors-origins", "io-threads", "idle-timeout", "sse-keepalive",
                                                "web-root"};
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
