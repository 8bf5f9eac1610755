#include "server/serve_command.h"

#include <cstdlib>
#include <iostream>

#include "server/embedded_documents.h"
#include "server/http_server.h"
#include "server/logging.h"

#ifndef SUBFLOW_VERSION
#define SUBFLOW_VERSION "0.0.0"
#endif

namespace subflow {

int serve_command(std::span<const std::string_view> args, std::ostream& out, std::ostream& err) {
  for (std::string_view a : args)
    if (a == "--help" || a == "-h") {
      out << serve_usage();
      return 0;
    }
  ServerConfig config;
  try {
    config = parse_server_config(args, [](const std::string& name) -> std::optional<std::string> {
      const char* v = std::getenv(name.c_str());
      return v ? std::optional<std::string>(v) : std::nullopt;
    });
  } catch (const std::invalid_argument& e) {
    err << "subflow serve: " << e.what() << "\n" << serve_usage();
    return 2;
  }
  setup_logging(config.log_level, config.log_format);
  try {
    HttpServer server(config, embedded_documents(), SUBFLOW_VERSION);
    server.handle_signals();
    server.start();
    server.wait();
  } catch (const std::exception& e) {
    log_event(LogLevel::Error, "cannot serve", {{"error", e.what()}});
    err << "subflow serve: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace subflow
