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
  EXPECT_TRUE(c.api_key.empty());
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
  EXPECT_EQ(c.api_key, "k");
  EXPECT_EQ(c.log_format, "json");
  EXPECT_EQ(c.cors_origins, (std::vector<std::string>{"https://a.example", "https://b.example"}));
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
