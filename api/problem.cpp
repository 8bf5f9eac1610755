#include "api/problem.h"

#include <utility>

#include "engine/core/text.h"

namespace subflow {
namespace {

Problem make(int status, std::string_view slug, std::string title, std::string detail, std::optional<std::string> pointer) {
  Problem p;
  p.status = status;
  p.type = std::string(kProblemTypeBase) + std::string(slug);
  p.title = std::move(title);
  p.detail = std::move(detail);
  p.pointer = std::move(pointer);
  return p;
}

}  // namespace

nlohmann::json Problem::to_json() const {
  // A detail may quote what a client sent (a path, a header, a JSON parser's "last read"
  // bytes): escape_bytes keeps it valid UTF-8, so serialising the problem cannot fail.
  nlohmann::json j = {{"type", escape_bytes(type)}, {"title", escape_bytes(title)}, {"status", status}, {"detail", escape_bytes(detail)}};
  if (pointer) j["pointer"] = escape_bytes(*pointer);
  if (!errors.empty()) {
    nlohmann::json list = nlohmann::json::array();
    for (const Violation& v : errors) list.push_back({{"pointer", escape_bytes(v.pointer)}, {"detail", escape_bytes(v.detail)}});
    j["errors"] = std::move(list);
  }
  return j;
}

Problem malformed_json(std::string detail, std::string pointer) {
  return make(400, "malformed-json", "Malformed JSON", std::move(detail), std::move(pointer));
}

Problem invalid_job(std::string pointer, std::string detail) {
  return make(400, "invalid-job", "Invalid job", std::move(detail), std::move(pointer));
}

Problem unusable_geometry(std::string pointer, std::string detail) {
  return make(422, "unusable-geometry", "Unusable geometry", std::move(detail), std::move(pointer));
}

Problem make_problem(int status, std::string_view slug, std::string title, std::string detail,
                     std::optional<std::string> pointer) {
  return make(status, slug, std::move(title), std::move(detail), std::move(pointer));
}

Problem unsupported_option(std::string pointer, std::string detail) {
  return make(422, "unsupported-option", "Unsupported option", std::move(detail), std::move(pointer));
}

Problem limit_exceeded(std::string pointer, std::string detail) {
  return make(422, "limit-exceeded", "Limit exceeded", std::move(detail), std::move(pointer));
}

ProblemError::ProblemError(Problem problem) : problem_(std::move(problem)) {
  what_ = problem_.title;
  if (problem_.pointer) what_ += problem_.pointer->empty() ? " at the top level" : " at " + *problem_.pointer;
  what_ += ": " + problem_.detail;
}

}  // namespace subflow
