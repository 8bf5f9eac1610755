// libFuzzer target: bytes as a POST /v1/jobs body (api/job.h), the service's first contact
// with a client's bytes. Every input must end in a Job or a ProblemError; anything else that
// escapes (another exception, a sanitizer report) is a bug. Two promises are checked too:
//  - a refusal serialises into a problem+json body that parses back (api/http_types.h), so a
//    client always gets a readable answer, whatever bytes it sent;
//  - the normalised job re-parses to itself (job.h: parse_job(job_to_json(j)) reproduces j),
//    through its text, as the status resource and glTF extras carry it.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string_view>

#include <nlohmann/json.hpp>

#include "api/http_types.h"
#include "api/job.h"

namespace {

using nlohmann::json;

[[noreturn]] void fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_job: %s\n%s\n", what, detail.c_str());
  std::abort();
}

void check_refusal(const subflow::Problem& problem) {
  const subflow::Response response = subflow::problem_response(problem);
  const json body = json::parse(response.body, nullptr, /*allow_exceptions=*/false);
  if (body.is_discarded() || !body.is_object()) fail("problem body is not a JSON object", response.body);
  if (response.status < 400 || response.status > 599) fail("problem with a non-error status", response.body);
}

void check_round_trip(const subflow::Job& job) {
  const json normalised = subflow::job_to_json(job);
  const std::string text = normalised.dump();
  try {
    const json again = subflow::job_to_json(subflow::parse_job_text(text));
    if (again != normalised) fail("the normalised job does not re-parse to itself", text + "\n->\n" + again.dump());
  } catch (const subflow::ProblemError& e) {
    fail("the normalised job is refused", std::string(e.what()) + "\n" + text);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    check_round_trip(subflow::parse_job_text(text));
  } catch (const subflow::ProblemError& e) {
    check_refusal(e.problem());
  }
  return 0;
}
