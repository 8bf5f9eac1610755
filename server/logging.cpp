#include "server/logging.h"

#include <atomic>
#include <chrono>

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "api/job_registry.h"
#include "engine/core/text.h"

namespace subflow {
namespace {

std::atomic<bool> json_format{false};

std::shared_ptr<spdlog::logger> logger() {
  auto l = spdlog::get("subflow");
  if (!l) {
    l = spdlog::stdout_logger_mt("subflow");
    l->set_pattern("%Y-%m-%dT%H:%M:%S.%e %l %v");
  }
  return l;
}

}  // namespace

void setup_logging(std::string_view level, std::string_view format) {
  auto l = logger();
  json_format = format == "json";
  l->set_pattern(json_format ? "%v" : "%Y-%m-%dT%H:%M:%S.%e %l %v");
  l->set_level(spdlog::level::from_str(std::string(level)));
  l->flush_on(spdlog::level::info);
}

void log_event(LogLevel level, std::string_view message, const nlohmann::json& fields) {
  auto l = logger();
  const spdlog::level::level_enum lv = level == LogLevel::Debug  ? spdlog::level::debug
                                       : level == LogLevel::Info ? spdlog::level::info
                                       : level == LogLevel::Warn ? spdlog::level::warn
                                                                 : spdlog::level::err;
  if (!l->should_log(lv)) return;
  if (json_format) {
    nlohmann::json line = {{"time", format_timestamp(std::chrono::system_clock::now())},
                           {"level", spdlog::level::to_string_view(lv).data()},
                           {"msg", escape_bytes(message, true)}};
    for (const auto& [k, v] : fields.items()) line[k] = v;
    l->log(lv, "{}", line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  } else {
    std::string text(message);
    // Values may carry a client's bytes (a target, a request id): escaped, a newline or an
    // invalid byte cannot forge or break a log line.
    for (const auto& [k, v] : fields.items())
      text += " " + k + "=" +
              (v.is_string() ? escape_bytes(v.get_ref<const std::string&>(), true)
                             : v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
    l->log(lv, "{}", text);
  }
}

}  // namespace subflow
