#pragma once
// RFC 9457 problem details (`application/problem+json`): the body of every error the service
// returns (API.md "Job request", conventions). HTTP-agnostic: the server maps `status` onto the
// response line, the command-line tool prints `detail`.

#include <exception>
#include <string>
#include <optional>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace subflow {

/// Prefix of every problem type URI; a type is this plus a slug ("invalid-job").
inline constexpr std::string_view kProblemTypeBase = "https://subflow.dev/problems/";

/// \brief One problem: what went wrong, and where in the request.
///
/// `pointer` is an RFC 6901 JSON pointer into the request body ("/mesh/faces/17"; "" is the
/// whole body, e.g. a body that is not an object), absent when the problem is not about a place
/// in the body (404, 405, ...). Serialised by to_json() as an RFC 9457 extension member, the
/// convention of RFC 9457 §3's validation example. `errors` lists every violation found when
/// there were several (the first is also the problem's own detail and pointer).
struct Problem {
  int status = 500;
  std::string type;    // absolute URI, kProblemTypeBase + slug
  std::string title;   // short and fixed per type
  std::string detail;  // this occurrence, for a human
  std::optional<std::string> pointer;

  struct Violation {
    std::string pointer;
    std::string detail;
  };
  std::vector<Violation> errors;  // empty, or every violation found (at least two)

  /// {type, title, status, detail}, `pointer` when it is set and `errors` when there are
  /// several (see proto-schemas/problem.schema.json).
  nlohmann::json to_json() const;
};

// The problem types of the job format. Each helper fills type, title and status.

/// 400: the body is not JSON at all. `detail` should name the byte position; `pointer` is
/// where the parser stopped (the value being read, "" at the top).
Problem malformed_json(std::string detail, std::string pointer = "");
/// 400: well-formed JSON that violates proto-schemas/job.schema.json (unknown field, wrong
/// type, value out of range, bad enum, missing or conflicting members).
Problem invalid_job(std::string pointer, std::string detail);
/// 422: a schema-valid job whose geometry cannot be used (index out of range, repeated vertex
/// in a face, non-manifold edge, inconsistent orientation, non-finite coordinate, curve that is
/// not a chain of mesh edges, co-normal count mismatch, ...).
Problem unusable_geometry(std::string pointer, std::string detail);

/// Any other problem type: kProblemTypeBase + slug, with its title and status. The service's
/// kinds (proto-schemas/openapi.yaml lists them): not-found 404, method-not-allowed 405,
/// result-not-ready 409, no-result 409, result-expired 410, payload-too-large 413,
/// unsupported-media-type 415, unsupported-option 422, unauthorized 401, queue-full 503,
/// shutting-down 503, flow-failed (the `error` of a failed job), internal-error 500.
Problem make_problem(int status, std::string_view slug, std::string title, std::string detail,
                     std::optional<std::string> pointer = std::nullopt);

/// 422: a schema-valid job asking for something this build cannot do (e.g. a flow type the
/// engine does not offer), at `pointer`.
Problem unsupported_option(std::string pointer, std::string detail);

/// 422: the job asks for more than this server accepts (a mesh, a step count, a memory
/// estimate above its limit), at `pointer`.
Problem limit_exceeded(std::string pointer, std::string detail);

/// \brief A Problem thrown: what the API layer raises for any request it refuses.
class ProblemError : public std::exception {
 public:
  explicit ProblemError(Problem problem);
  const Problem& problem() const { return problem_; }
  /// "<title> at <pointer>: <detail>" (pointer part only when set).
  const char* what() const noexcept override { return what_.c_str(); }

 private:
  Problem problem_;
  std::string what_;
};

}  // namespace subflow
