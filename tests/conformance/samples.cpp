// The documents the service sends, produced by the real code and written as files, so that
// tests/conformance/documents.mjs can validate them with ajv against proto-schemas/: job status
// resources in every state (JobRegistry::status, also the `done` event's data), every metrics
// event of two real runs (one closed surface, so `volume` appears), problem bodies of each
// job-format kind and of the service's other kinds, and normalised jobs (job_to_json).
//
//   subflow_conformance_samples OUTDIR
// File names say which schema applies: status-*, metrics-*, problem-*, job-*.

#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/job.h"
#include "api/job_registry.h"
#include "api/job_runner.h"
#include "api/problem.h"
#include "api/routes.h"
#include "engine/flow/basis_cache.h"

namespace subflow {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A unit quad with flow none, and a closed cube of six quads (outward-oriented) under mean
// curvature flow: small enough to run in milliseconds, real enough to fill every metric.
constexpr const char* kQuadJob =
    R"({"name": "quad", "mesh": {"vertices": [[0,0,0],[1,0,0],[1,1,0],[0,1,0]], "faces": [[0,1,2,3]]}})";
constexpr const char* kCubeJob = R"({
  "name": "cube",
  "mesh": {"vertices": [[0,0,0],[1,0,0],[1,1,0],[0,1,0],[0,0,1],[1,0,1],[1,1,1],[0,1,1]],
           "faces": [[0,3,2,1],[4,5,6,7],[0,1,5,4],[2,3,7,6],[0,4,7,3],[1,2,6,5]]},
  "flow": {"type": "mean_curvature", "time_step": 0.01, "max_steps": 3, "quadrature_level": 1},
  "output": {"format": "obj", "surface": "control", "level": 2}})";
constexpr const char* kObjJob = R"({"mesh": {"obj": "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"}, "corners": [0]})";

class Writer {
 public:
  explicit Writer(fs::path dir) : dir_(std::move(dir)) { fs::create_directories(dir_); }
  void write(const std::string& name, const json& document) {
    std::ofstream out(dir_ / (name + ".json"));
    out << document.dump(2) << '\n';
    if (!out) throw std::runtime_error("cannot write " + (dir_ / name).string());
  }

 private:
  fs::path dir_;
};

/// The status now, then the run to its end, the status after, and every metrics/done event.
void run_and_record(Writer& out, JobRegistry& registry, BasisCache& cache, const std::string& label, const char* text) {
  const std::string id = registry.submit(parse_job_text(text)).value();
  out.write("status-" + label + "-queued", *registry.status(id));
  const RunTicket ticket = registry.take_next().value();
  out.write("status-" + label + "-running", *registry.status(id));
  run_job(registry, ticket, cache, {});
  out.write("status-" + label + "-finished", *registry.status(id));
  for (const JobEvent& event : registry.events_after(id, 0).events) {
    if (event.type == "metrics") out.write("metrics-" + label + "-event-" + std::to_string(event.id), json::parse(event.data));
    if (event.type == "done") out.write("status-" + label + "-done-event", json::parse(event.data));
  }
  const std::vector<StepMetrics> history = registry.history(id).value();  // not a temporary's inside
  for (std::size_t i = 0; i < history.size(); ++i)  // the last row repeats the last step, one level finer
    out.write("metrics-" + label + "-history-" + std::to_string(i), metrics_event_json(history[i]));
}

void record_problem(Writer& out, const std::string& label, const char* text) {
  try {
    (void)parse_job_text(text);
    throw std::runtime_error("sample " + label + " was accepted");
  } catch (const ProblemError& e) {
    out.write("problem-" + label, e.problem().to_json());
  }
}

/// Bodies as the HTTP layer sends them (ApiService::handle, no sockets): the 202 status of a
/// submission, the metrics array, and the problems of a few refusals.
void record_service(Writer& out) {
  JobRegistry registry;
  BasisCache cache(64u << 20);
  const ApiService service(registry, cache, ServiceSettings{});
  auto call = [&](std::string method, std::string path, std::map<std::string, std::string> query = {},
                  std::string content_type = "", std::string body = "") {
    Request request;
    request.method = std::move(method);
    request.path = std::move(path);
    request.query = std::move(query);
    if (!content_type.empty()) request.headers["content-type"] = std::move(content_type);
    request.body = std::move(body);
    const Response response = service.handle(request);
    return json::parse(response.body);
  };
  const json accepted = call("POST", "/v1/jobs", {}, "application/json", kQuadJob);
  out.write("status-http-accepted", accepted);
  const std::string id = accepted.at("id");
  run_job(registry, registry.take_next().value(), cache, {});
  out.write("status-http-get", call("GET", "/v1/jobs/" + id));
  const json metrics = call("GET", "/v1/jobs/" + id + "/metrics");
  for (std::size_t i = 0; i < metrics.size(); ++i) out.write("metrics-http-row-" + std::to_string(i), metrics[i]);
  out.write("problem-http-invalid-job", call("POST", "/v1/jobs", {}, "application/json", R"({"mesh": {"obj": 1}})"));
  out.write("problem-http-unsupported-media-type", call("POST", "/v1/jobs", {}, "text/plain", kQuadJob));
  out.write("problem-http-not-found", call("GET", "/v1/jobs/0123456789abcdef"));
  out.write("problem-http-invalid-query", call("GET", "/v1/jobs/" + id + "/result", {{"format", "stl"}}));
}

void write_samples(const fs::path& dir) {
  Writer out(dir);
  JobRegistry registry;
  BasisCache cache(64u << 20);
  run_and_record(out, registry, cache, "quad", kQuadJob);
  run_and_record(out, registry, cache, "cube", kCubeJob);

  const std::string cancelled = registry.submit(parse_job_text(kQuadJob)).value();
  registry.cancel(cancelled);
  out.write("status-cancelled", *registry.status(cancelled));

  // A failure as run_job reports a diverged flow: state failed with a flow-failed error.
  const std::string failed = registry.submit(parse_job_text(kCubeJob)).value();
  (void)registry.take_next();
  RunOutcome outcome;
  outcome.state = JobState::Failed;
  outcome.stop = StopReason::Diverged;
  outcome.message = "the flow diverged";
  outcome.error = make_problem(422, "flow-failed", "Flow failed", "the flow diverged at step 2; try a smaller time_step");
  registry.finish(failed, std::move(outcome));
  out.write("status-failed", *registry.status(failed));

  record_problem(out, "malformed-json", R"({"mesh": )");
  record_problem(out, "invalid-job", R"({"mesh": {"vertices": [], "faces": []}, "nmae": "typo"})");
  record_problem(out, "unusable-geometry", R"({"mesh": {"vertices": [[0,0,0],[1,0,0]], "faces": [[0,1,2]]}})");
  out.write("problem-unsupported-option", unsupported_option("/flow/type", "this build cannot run willmore").to_json());
  out.write("problem-not-found", make_problem(404, "not-found", "Not found", "no job 0123456789abcdef").to_json());

  record_service(out);

  out.write("job-quad-normalised", job_to_json(parse_job_text(kQuadJob)));
  out.write("job-cube-normalised", job_to_json(parse_job_text(kCubeJob)));
  out.write("job-obj-normalised", job_to_json(parse_job_text(kObjJob)));
}

}  // namespace
}  // namespace subflow

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: subflow_conformance_samples OUTDIR\n";
    return 2;
  }
  try {
    subflow::write_samples(argv[1]);
  } catch (const std::exception& e) {
    std::cerr << "subflow_conformance_samples: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
