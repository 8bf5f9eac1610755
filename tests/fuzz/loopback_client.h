#pragma once
// A raw TCP client for fuzz_http: sends bytes as they are (no HTTP framing of its own, so a
// fuzz input reaches the server's parser untouched) and collects whatever comes back, bounded
// in time, because a fuzz input rarely says `Connection: close` and may open an event stream.

#include <chrono>
#include <optional>
#include <string>
#include <string_view>

namespace subflow::fuzz {

struct ExchangeLimits {
  std::chrono::milliseconds quiet{100};  // stop reading after this long without a byte
  std::chrono::milliseconds total{300};  // and in any case after this long
};

/// Connects to 127.0.0.1:`port` (from a loopback address that changes with every call), writes `request` (as much of it as the server accepts in
/// time), shuts the write side down (the end of the request stream for the server) and reads
/// until the server closes, resets, or a limit passes, then closes with a reset (no TIME_WAIT
/// left behind). Returns the bytes received, or nullopt if the connection could not be made
/// (errno says why).
std::optional<std::string> exchange(unsigned short port, std::string_view request, ExchangeLimits limits = {});

}  // namespace subflow::fuzz
