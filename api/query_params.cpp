#include "api/query_params.h"

#include <algorithm>
#include <vector>

#include "engine/core/text.h"

namespace subflow {

Response invalid_query(const std::string& parameter, const std::string& detail) {
  Problem p = make_problem(400, "invalid-query", "Invalid query parameter", detail);
  Response r = problem_response(p);
  nlohmann::json body = p.to_json();
  body["parameter"] = escape_bytes(parameter);
  r.body = body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return r;
}

std::optional<std::string_view> closest_name(std::string_view name, std::initializer_list<std::string_view> allowed) {
  // Optimal string alignment distance (Damerau-Levenshtein without repeated edits of a substring).
  auto distance = [](std::string_view a, std::string_view b) {
    std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
    for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
    for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i)
      for (std::size_t j = 1; j <= b.size(); ++j) {
        const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
        d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
        if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    return d[a.size()][b.size()];
  };
  constexpr std::size_t kMaxDistance = 2;
  if (name.size() > 64) return std::nullopt;  // no allowed name is that long; bounds the table
  std::optional<std::string_view> best;
  std::size_t best_distance = kMaxDistance + 1;
  for (std::string_view candidate : allowed) {
    std::size_t d = distance(name, candidate);
    // A name cut short or run on ("last_event" for "last_event_id") counts as one edit.
    const bool prefix = name.size() >= 3 && candidate.size() >= 3 &&
                        (candidate.substr(0, name.size()) == name || name.substr(0, candidate.size()) == candidate);
    if (prefix) d = std::min<std::size_t>(d, 1);
    // A name as short as its distance is a guess, not a typo ("x" is 1 from any 1-letter name).
    if (d < best_distance && d < std::max(name.size(), candidate.size())) {
      best = candidate;
      best_distance = d;
    }
  }
  return best;
}

std::optional<Response> reject_unknown_params(const Request& request, std::initializer_list<std::string_view> allowed) {
  for (const auto& [name, value] : request.query) {
    if (std::find(allowed.begin(), allowed.end(), name) != allowed.end()) continue;
    std::string takes;
    for (std::string_view a : allowed) takes += (takes.empty() ? "" : ", ") + std::string(a);
    std::string detail = "unknown query parameter '" + quote_excerpt(name) + "'";
    if (const auto near = closest_name(name, allowed)) detail += " (did you mean '" + std::string(*near) + "'?)";
    detail += takes.empty() ? "; this resource takes no query parameters" : "; this resource takes " + takes;
    return invalid_query(name, detail);
  }
  return std::nullopt;
}

}  // namespace subflow
