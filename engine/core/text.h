#pragma once
// Text from outside (request bodies, headers, paths, file contents) on its way into messages,
// JSON and logs. Bytes a client sent may be any bytes; a JSON serialiser refuses invalid UTF-8
// and a line-oriented log must not take a client's newline as the end of its record.

#include <string>
#include <string_view>

namespace subflow {

/// ASCII lower case ("Content-Type" -> "content-type"); other bytes unchanged.
std::string ascii_lower(std::string_view s);

/// Whether `s` is well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, <= U+10FFFF).
bool is_valid_utf8(std::string_view s);

/// \brief `s` with every byte that is not part of well-formed UTF-8 written as the four
/// characters `\xHH`; with `escape_controls`, so are the C0 controls and DEL (a newline from a
/// client then cannot start a forged log line). The result is always valid UTF-8; valid input
/// without controls is returned unchanged.
std::string escape_bytes(std::string_view s, bool escape_controls = false);

/// escape_bytes() of at most the first `max_bytes` bytes of `s`, with "..." when cut: for
/// echoing a client's value in an error message without echoing megabytes.
std::string quote_excerpt(std::string_view s, std::size_t max_bytes = 80);

}  // namespace subflow
