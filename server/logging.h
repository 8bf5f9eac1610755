#pragma once
// Service logs through spdlog: one line per event, as text ("msg key=value ...") or as one
// JSON object per line (--log-format json), with the fields as members.

#include <string_view>

#include <nlohmann/json.hpp>

namespace subflow {

/// Installs the "subflow" logger on stdout. `level` as spdlog names it, `format` text|json.
void setup_logging(std::string_view level, std::string_view format);

enum class LogLevel { Debug, Info, Warn, Error };
/// Logs `message` with structured `fields` (a JSON object).
void log_event(LogLevel level, std::string_view message, const nlohmann::json& fields = nlohmann::json::object());

}  // namespace subflow
