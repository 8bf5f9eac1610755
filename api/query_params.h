#pragma once
// Query parameters a route does not take are refused (400 invalid-query naming the parameter,
// with a "did you mean" for a near miss): a typo such as ?fromat=obj must not silently return
// the default format. Every route that takes parameters calls reject_unknown_params first.

#include <charconv>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

#include "api/http_types.h"

namespace subflow {

/// 400 `invalid-query` problem naming `parameter` (escaped if it is not UTF-8) in its
/// `parameter` member, `detail` saying what is wrong.
Response invalid_query(const std::string& parameter, const std::string& detail);

/// The invalid-query response for the first parameter of `request` not in `allowed` (in the
/// order of the query map, so the answer is deterministic), or nullopt when all are allowed.
std::optional<Response> reject_unknown_params(const Request& request, std::initializer_list<std::string_view> allowed);

/// The allowed name closest to `name` within edit distance 2 (insertions, deletions,
/// substitutions and transpositions of adjacent characters; a name that is a prefix of the
/// other, of 3 characters or more, counts as 1), or nullopt.
std::optional<std::string_view> closest_name(std::string_view name, std::initializer_list<std::string_view> allowed);

/// A query value as a whole number of type T ("12"; not "", "12x", "-1" for unsigned), or nullopt.
template <class T>
std::optional<T> parse_number(const std::string& s) {
  T v{};
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

}  // namespace subflow
