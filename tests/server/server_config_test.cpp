#include "server/server_config.h"

#include <gtest/gtest.h>

#include <map>
#include <stdexcept>

namespace subflow {
namespace {

ServerConfig parse(std::vector<std::string_view> args, std::map<std::string, std::string> env = {}) {
  return parse_server_config(args, [&](const std::string& name) -> std::optional<std::string> {
    const auto it = env.find(name);
    return it == env.end() ? std::nullopt : std::optional<std::string>(it->second);
  });
}

TEST(ServerConfig, DefaultsOfApiMd) {
  const ServerConfig c = parse({});
  EXPECT_EQ(c.host, "127.0.0.1");
  EXPECT_EQ(c.port, 8080);
  EXPECT_EQ(c.workers, 2u);
  EXPECT_EQ(c.job_threads, 1u);  // two workers on two cores: each job one thread
  EXPECT_EQ(c.log_format, "text");
  EXPECT_TRUE(c.api_keys.empty());
}

TEST(ServerConfig, FlagsOverrideEnvironment) {
  const ServerConfig c = parse({"--port", "0", "--workers=3", "--cache-bytes", "64M", "--job-time-limit", "5m", "--cors-origins",
                                "https://a.example, https://b.example"},
                               {{"SUBFLOW_PORT", "9000"}, {"SUBFLOW_JOB_THREADS", "2"}, {"SUBFLOW_HOST", "0.0.0.0"}, {"SUBFLOW_API_KEY", "k"},
                                {"SUBFLOW_RESULT_TTL", "2h"}, {"SUBFLOW_LOG_FORMAT", "json"}});
  EXPECT_EQ(c.port, 0);
  EXPECT_EQ(c.host, "0.0.0.0");
  EXPECT_EQ(c.workers, 3u);
  EXPECT_EQ(c.job_threads, 2u);
  EXPECT_EQ(c.cache_bytes, 64u << 20);
  EXPECT_EQ(c.job_time_limit, std::chrono::seconds(300));
  EXPECT_EQ(c.result_ttl, std::chrono::seconds(7200));
  EXPECT_EQ(c.api_keys, std::vector<std::string>{"k"});
  EXPECT_EQ(c.log_format, "json");
  EXPECT_EQ(c.cors_origins, (std::vector<std::string>{"https://a.example", "https://b.example"}));
}

TEST(ServerConfig, EveryLimitHasAFlagAndAnEnvironmentVariable) {
  const ServerConfig c =
      parse({"--api-key", "a,b", "--max-connections", "10", "--rate-limit", "2.5", "--rate-limit-burst", "5", "--render-threads", "2",
             "--render-queue-capacity", "3", "--render-cache-bytes", "64M", "--max-render-bytes", "32M", "--max-steps", "500",
             "--max-json-depth", "8", "--max-vertices", "1000", "--max-faces", "2000", "--max-job-memory", "1G",
             "--finished-jobs-bytes", "128M", "--finished-jobs-spill-bytes", "2G", "--job-metrics-memory", "1M"},
            {{"SUBFLOW_SPILL_DIR", "/var/tmp/subflow"}, {"SUBFLOW_MAX_FACES", "7"}});
  EXPECT_EQ(c.api_keys, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(c.max_connections, 10u);
  EXPECT_EQ(c.rate_limit, 2.5);
  EXPECT_EQ(c.rate_limit_burst, 5);
  EXPECT_EQ(c.render_threads, 2u);
  EXPECT_EQ(c.render_queue_capacity, 3u);
  EXPECT_EQ(c.render_cache_bytes, 64u << 20);
  EXPECT_EQ(c.max_render_bytes, 32u << 20);
  EXPECT_EQ(c.max_steps, 500);
  EXPECT_EQ(c.max_json_depth, 8u);
  EXPECT_EQ(c.max_vertices, 1000u);
  EXPECT_EQ(c.max_faces, 2000u);  // the flag wins
  EXPECT_EQ(c.max_job_bytes, std::size_t{1} << 30);
  EXPECT_EQ(c.finished_jobs_bytes, 128u << 20);
  EXPECT_EQ(c.finished_jobs_spill_bytes, std::size_t{2} << 30);
  EXPECT_EQ(c.job_metrics_memory_bytes, 1u << 20);
  EXPECT_EQ(c.spill_dir, "/var/tmp/subflow");
  EXPECT_THROW(parse({"--rate-limit", "-1"}), std::invalid_argument);
  EXPECT_THROW(parse({"--max-connections", "0"}), std::invalid_argument);
  EXPECT_THROW(parse({"--max-job-memory", "0"}), std::invalid_argument);
  for (const char* flag : {"--max-connections", "--rate-limit", "--render-cache-bytes", "--max-job-memory", "--spill-dir"})
    EXPECT_NE(serve_usage().find(flag), std::string_view::npos) << flag;
}

TEST(ServerConfig, BadValuesNameTheSetting) {
  EXPECT_THROW(parse({"--port", "70000"}), std::invalid_argument);
  EXPECT_THROW(parse({"--workers", "0"}), std::invalid_argument);
  EXPECT_THROW(parse({"--job-threads", "0"}), std::invalid_argument);
  EXPECT_THROW(parse({"--log-format", "xml"}), std::invalid_argument);
  EXPECT_THROW(parse({"--colour", "red"}), std::invalid_argument);
  EXPECT_THROW(parse({"--port"}), std::invalid_argument);
  try {
    parse({}, {{"SUBFLOW_MAX_BODY_BYTES", "lots"}});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SUBFLOW_MAX_BODY_BYTES"), std::string::npos);
  }
  EXPECT_EQ(parse_bytes("2k"), 2048u);
  EXPECT_EQ(parse_duration("250ms"), std::chrono::milliseconds(250));
  EXPECT_FALSE(parse_duration("-1"));
}

TEST(ServerConfig, WebRootDefaultsToTheBuiltFrontEnd) {
  // The source tree's web/dist, compiled in, so `build/subflow serve` finds `scripts/build`'s output.
  EXPECT_EQ(parse({}).web_root, default_web_root());
  EXPECT_NE(default_web_root().find("web/dist"), std::string::npos);
  EXPECT_EQ(parse({}, {{"SUBFLOW_WEB_ROOT", "/usr/share/subflow/web"}}).web_root, "/usr/share/subflow/web");
  EXPECT_EQ(parse({"--web-root", "/srv/site"}, {{"SUBFLOW_WEB_ROOT", "/usr/share/subflow/web"}}).web_root, "/srv/site");
}

}  // namespace
}  // namespace subflow
