#include "api/job_runner.h"

#include <array>
#include <mutex>

#include "engine/core/errors.h"
#include "engine/flow/memory_estimate.h"
#include "engine/mesh/build_topology.h"

namespace subflow {
namespace {

/// Memory of a result's surface (JobResult keeps the topology and the control points): the
/// topology's per-face, per-half-edge, per-edge and per-vertex arrays (engine/mesh/topology.h)
/// and 3 doubles per point. An estimate from the sizes, cheap to make; renderings are counted
/// by the registry as they are made.
std::size_t surface_bytes(const Topology& t, const Points& X) {
  const auto F = static_cast<std::size_t>(t.num_faces()), H = static_cast<std::size_t>(t.num_halfedges()),
             E = static_cast<std::size_t>(t.num_edges()), V = static_cast<std::size_t>(t.num_vertices());
  return sizeof(Topology) + F * (sizeof(Face) + 2 * sizeof(int)) + H * 5 * sizeof(int) + E * (2 * sizeof(int) + 2 + sizeof(int)) +
         V * (sizeof(VertexKind) + 2 + 2 * sizeof(int)) + static_cast<std::size_t>(X.size()) * sizeof(double);
}

}  // namespace

void run_job(JobRegistry& registry, const RunTicket& ticket, BasisCache& cache, const RunSettings& settings) {
  const Job& job = *ticket.job;
  RunOutcome outcome;
  try {
    const Topology topology = build_topology(job.mesh);
    CacheUse use;
    FlowContext context;
    const auto provider = cached_topology(cache, use, &context);
    context.topology_provider = [&](const Topology& t, int k) {
      auto topo = provider(t, k);
      registry.on_cache(ticket.id, use);
      return topo;
    };
    context.observer = [&](const StepMetrics& m) { registry.on_metrics(ticket.id, m); };
    context.cancel = ticket.cancel.get();
    context.threads = settings.threads;
    context.keep_history = false;  // the registry keeps the rows, within its memory budget
    if (settings.time_limit) context.deadline = std::chrono::steady_clock::now() + *settings.time_limit;
    FlowResult result = run_flow(topology, job.mesh.positions, job.mesh.curves, job.flow, context);
    outcome.stop = result.stop;
    outcome.message = result.message;
    switch (result.stop) {
      case StopReason::Cancelled: outcome.state = JobState::Cancelled; break;
      case StopReason::Diverged:
      case StopReason::Collapsed:
        outcome.state = JobState::Failed;
        outcome.error = make_problem(422, "flow-failed", "Flow failed",
                                     std::string("the flow ") + std::string(to_string(result.stop)) + ": " + result.message);
        break;
      case StopReason::TimeLimit:
        // The limit passed before the first step ended (a build or step too slow for it):
        // there is no evolved surface to call a result.
        if (result.history.empty() || result.history.back().step == 0) {
          outcome.state = JobState::Failed;
          outcome.error = make_problem(422, "flow-failed", "Flow failed",
                                       "the job's time limit passed before its first step ended: " + result.message);
          break;
        }
        [[fallthrough]];
      default: {
        outcome.state = JobState::Succeeded;
        nlohmann::json extras = result_extras(job, result);
        outcome.result_bytes = surface_bytes(topology, result.X) + extras.dump().size();
        outcome.result = std::make_shared<JobResult>(topology, result.X, job.name, std::move(extras));
      }
    }
    // result.history is dropped here: the registry already has every row (context.observer).
  } catch (const InvalidInputError& e) {
    outcome.state = JobState::Failed;
    outcome.error = unsupported_option(e.pointer(), e.what());
  } catch (const std::exception& e) {
    outcome.state = JobState::Failed;
    outcome.error = make_problem(500, "internal-error", "Internal error", e.what());
  }
  registry.finish(ticket.id, std::move(outcome));
}

std::optional<Problem> check_job_memory(const Job& job, std::size_t max_bytes) {
  if (job.flow.type == FlowType::None) return std::nullopt;
  std::size_t bytes = 0;
  int level = 0;
  try {
    const Topology topology = build_topology(job.mesh);
    level = flow_quadrature_level(topology, job.mesh.positions, job.flow);
    bytes = estimate_flow_bytes(topology, job.flow, level);
    if (bytes <= max_bytes) return std::nullopt;
    constexpr auto mib = [](std::size_t b) { return std::to_string((b + (1u << 20) - 1) >> 20); };
    const bool fits_at_one = estimate_flow_bytes(topology, job.flow, 1) <= max_bytes;
    const std::string pointer =
        !fits_at_one ? "/mesh" : job.flow.quadrature_level ? "/flow/quadrature_level" : "/flow/quadrature_epsilon";
    return limit_exceeded(pointer, "the job needs an estimated " + mib(bytes) + " MiB at quadrature level " + std::to_string(level) +
                                       "; this server allows " + mib(max_bytes) + " MiB per job" +
                                       (fits_at_one ? " (a lower quadrature level fits)" : " (a smaller mesh is needed)"));
  } catch (const InvalidInputError&) {
    return std::nullopt;  // an option the engine refuses: the run reports it with its pointer
  }
}

void check_flow_available(const Job& job) {
  static std::mutex mutex;
  static std::array<std::optional<std::string>, 3> verdicts;  // "" = available, else the reason
  const auto index = static_cast<std::size_t>(job.flow.type);
  std::string reason;
  {
    std::lock_guard lock(mutex);
    std::optional<std::string>& verdict = verdicts.at(index);
    if (!verdict) {
      verdict = "";
      ControlMesh quad;
      quad.positions.resize(4, 3);
      quad.positions << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
      quad.faces = {Face::quad(0, 1, 2, 3)};
      FlowOptions probe;
      probe.type = job.flow.type;
      probe.max_steps = 0;
      try {
        run_flow(build_topology(quad), quad.positions, probe);
      } catch (const InvalidInputError& e) {
        if (e.pointer() == "/flow/type") verdict = std::string(e.what());
      } catch (const std::exception&) {
        // Any other failure of the probe says nothing about the job: let the worker decide.
      }
    }
    reason = *verdict;
  }
  if (!reason.empty()) throw ProblemError(unsupported_option("/flow/type", reason));
}

}  // namespace subflow
