#pragma once
// `subflow serve [flags]` (API.md "Server settings"): runs the service until SIGINT/SIGTERM.

#include <iosfwd>
#include <span>
#include <string_view>

namespace subflow {

/// Returns the exit code: 0 after a graceful stop, 2 for bad flags, 1 if the server cannot start.
int serve_command(std::span<const std::string_view> args, std::ostream& out, std::ostream& err);

}  // namespace subflow
