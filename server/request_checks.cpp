#include "server/request_checks.h"

#include <cstdio>

#include "engine/core/text.h"

namespace subflow {

namespace http = boost::beast::http;

std::optional<Problem> framing_problem(const http::request_header<>& header) {
  const std::size_t te = header.count(http::field::transfer_encoding);
  if (te > 0) {
    if (header.count(http::field::content_length) > 0)
      return make_problem(400, "bad-request", "Bad request", "Transfer-Encoding and Content-Length together (RFC 9112 section 6.1)");
    const auto raw = header[http::field::transfer_encoding];
    std::string value = ascii_lower(std::string_view(raw.data(), raw.size()));
    const auto b = value.find_first_not_of(" \t"), e = value.find_last_not_of(" \t");
    value = b == std::string::npos ? std::string() : value.substr(b, e - b + 1);
    if (te != 1 || value != "chunked")
      return make_problem(501, "not-implemented", "Not implemented",
                          "the only transfer coding accepted is a single 'chunked', not '" + quote_excerpt(value, 40) + "'");
  }
  const std::size_t hosts = header.count(http::field::host);
  if (hosts > 1) return make_problem(400, "bad-request", "Bad request", "more than one Host header (RFC 9112 section 3.2)");
  if (hosts == 0 && header.version() >= 11)
    return make_problem(400, "bad-request", "Bad request", "an HTTP/1.1 request needs a Host header (RFC 9112 section 3.2)");
  return std::nullopt;
}

std::string request_id_for(std::string_view client_id, std::uint64_t serial) {
  bool ok = !client_id.empty() && client_id.size() <= 64;
  for (const char c : client_id)
    ok = ok && ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' || c == '_' || c == ':' ||
                c == '-');
  if (ok) return std::string(client_id);
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(serial));
  return buf;
}

}  // namespace subflow
