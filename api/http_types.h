#pragma once
// The request and response the route handlers see (api/routes.h): plain values, no sockets.
// The server (server/http_session.cpp) fills a Request from the wire and writes the Response
// back; everything between is a pure function, unit-tested in tests/api/.

#include <cstdint>
#include <functional>
#include <memory>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "api/problem.h"

namespace subflow {

struct Request {
  std::string method;                         // "GET", "POST", ... (upper case)
  std::string path;                           // decoded path without the query, e.g. "/v1/jobs/abc"
  std::map<std::string, std::string> query;   // decoded; a repeated key keeps the last value
  std::map<std::string, std::string> headers; // names in lower case
  std::string body;

  /// The header's value, or "" when absent (`name` in lower case).
  std::string header(const std::string& name) const;
  /// The query parameter's value, or nullopt.
  std::optional<std::string> param(const std::string& name) const;
};

/// A Server-Sent Events stream the server must run instead of sending a body: the job's event
/// log from the event after `after_event_id` on (API.md "Live progress").
struct EventStream {
  std::string job_id;
  std::uint64_t after_event_id = 0;
};

struct Response {
  int status = 200;
  std::vector<std::pair<std::string, std::string>> headers;  // Content-Type among them
  std::string body;
  std::optional<EventStream> stream;  // set: status and headers go first, then the stream
  /// Set: the body instead of `body`, shared rather than copied (a rendering of many MB that a
  /// cache keeps and several downloads send at once).
  std::shared_ptr<const std::string> shared_body;
  /// Set: work too slow for the request threads (rendering a result). The server runs it on
  /// its render pool and sends what it returns instead; the headers set here (CORS) are added
  /// to that response where it lacks them.
  std::function<Response()> deferred;

  /// The first value of a header (case-insensitive name), or "".
  std::string header(std::string_view name) const;
  void set_header(std::string name, std::string value);
};

/// `application/problem+json` response of a problem (status from the problem).
Response problem_response(const Problem& problem);
/// `application/json` response of a JSON text.
Response json_response(int status, std::string json_text);

/// Splits a request target "/a/b%20c?x=1&y=%2F" into its decoded path and query parameters
/// ('+' in the query is a space). Malformed percent escapes are kept verbatim.
std::pair<std::string, std::map<std::string, std::string>> split_target(std::string_view target);

/// Percent-decoding (RFC 3986 §2.1); `plus_is_space` for form-style query strings.
std::string percent_decode(std::string_view s, bool plus_is_space);

}  // namespace subflow
