#pragma once
// What a request's header must satisfy before its body is read or it reaches a handler
// (issue 14): message framing and Host per RFC 9112, and a request id safe to log.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <boost/beast/http/message.hpp>

#include "api/problem.h"

namespace subflow {

/// A problem when the header is unsafe to serve, else nullopt:
///  - Transfer-Encoding with Content-Length: 400 (RFC 9112 §6.1: a smuggling vector, since
///    two parsers may disagree which of them frames the body);
///  - Transfer-Encoding other than exactly "chunked" (one field, one coding): 501 (§6.3: the
///    body length cannot be determined);
///  - HTTP/1.1 without Host, or any request with more than one Host: 400 (§3.2).
std::optional<Problem> framing_problem(const boost::beast::http::request_header<>& header);

/// The client's X-Request-Id if it is 1 to 64 of [A-Za-z0-9._:-] (nothing that could forge a
/// field or a line in a text log), else a fresh id made from `serial`.
std::string request_id_for(std::string_view client_id, std::uint64_t serial);

}  // namespace subflow
