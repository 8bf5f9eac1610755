#pragma once
// Running one queued job (what a server worker does with a RunTicket), and the submit-time
// check of flow availability. HTTP-agnostic and thread-free: the caller's thread runs the
// engine; the registry receives the cache use, every metrics row and the outcome.

#include <chrono>
#include <optional>

#include "api/job_registry.h"
#include "engine/flow/basis_cache.h"

namespace subflow {

struct RunSettings {
  /// Per-job time limit (the flow stops with stop_reason time_limit); none when unset.
  std::optional<std::chrono::milliseconds> time_limit;
  /// Threads of the flow's per-step loops (FlowContext::threads).
  int threads = 1;
};

/// \brief Runs the ticket's job with the shared basis cache, its cancel flag and deadline.
///
/// Outcomes (proto-schemas/openapi.yaml documents them): stop converged, max_steps or
/// time_limit → succeeded with a result; cancelled → cancelled; diverged or collapsed →
/// failed with a `flow-failed` problem (422: the job's parameters did not lead to a surface); an InvalidInputError from the engine
/// → failed with an `unsupported-option` problem at its pointer; anything else → failed with
/// `internal-error`. Never throws.
void run_job(JobRegistry& registry, const RunTicket& ticket, BasisCache& cache, const RunSettings& settings);

/// \brief The submit-time memory check: a 422 limit-exceeded problem if the job's estimated
/// peak memory (estimate_flow_bytes, an upper estimate 1.3-1.9x the measured peak) is above
/// `max_bytes`, else nullopt. It names /flow/quadrature_level (or /flow/quadrature_epsilon,
/// whose rule chose the level) when the job would fit at level 1, else /mesh.
std::optional<Problem> check_job_memory(const Job& job, std::size_t max_bytes);

/// \brief Throws ProblemError (422 unsupported-option at /flow/type) if this build's engine
/// cannot run the job's flow type. Decided once per flow type by asking the engine itself
/// (run_flow on a one-quad mesh with max_steps 0), so it follows the engine as flows land.
void check_flow_available(const Job& job);

}  // namespace subflow
