// The C++ side of the job-schema conformance test (tests/conformance/compare.mjs): runs each
// job request file through parse_job_text, the parser the service and `subflow run` share, and
// prints one JSON line per file:
//   {"case": "invalid-x.json", "verdict": "accept" | "400" | "422", "pointer": "/flow", "detail": "..."}
// 400 is a schema violation (what an independent JSON Schema validator must also refuse), 422
// well-formed but unusable geometry (which JSON Schema cannot see, so the validator accepts it).
//
//   subflow_conformance_verdicts CASE.json...

#include <exception>
#include <filesystem>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>

#include "api/job.h"
#include "api/problem.h"
#include "engine/io/read_file.h"

namespace {

nlohmann::json verdict_of(const std::string& text) {
  try {
    (void)subflow::parse_job_text(text);
    return {{"verdict", "accept"}, {"pointer", nullptr}, {"detail", ""}};
  } catch (const subflow::ProblemError& e) {
    const subflow::Problem& p = e.problem();
    return {{"verdict", std::to_string(p.status)}, {"pointer", p.pointer ? nlohmann::json(*p.pointer) : nlohmann::json(nullptr)}, {"detail", p.detail}};
  } catch (const std::exception& e) {
    // The parser promises ProblemError for every refusal; anything else is a bug to report.
    return {{"verdict", "crash"}, {"pointer", nullptr}, {"detail", e.what()}};
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: subflow_conformance_verdicts CASE.json...\n";
    return 2;
  }
  try {
    for (int i = 1; i < argc; ++i) {
      nlohmann::json line = verdict_of(subflow::read_file(argv[i]));
      line["case"] = std::filesystem::path(argv[i]).filename().string();
      // Replacement instead of an exception for any invalid UTF-8 echoed in a detail.
      std::cout << line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
    }
  } catch (const std::exception& e) {
    std::cerr << "subflow_conformance_verdicts: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
