#pragma once
// The time loop of a design job (ENGINE.md §0, §6, §8): positions flow through the per-topology
// objects (basis table, system pattern), one semi-implicit step at a time, with regularisation,
// metrics, an observer per iteration, cancellation and the stop rules.

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/interruption.h"
#include "engine/fem/basis_table.h"
#include "engine/fem/surface_metrics.h"
#include "engine/flow/flow_options.h"
#include "engine/flow/mean_curvature_flow.h"
#include "engine/mesh/topology.h"

namespace subflow {

/// One row of the metrics stream (API.md `metrics` event). Step 0 is the initial surface.
struct StepMetrics {
  int step = 0;
  double time = 0, time_step = 0;
  double area = 0, willmore_energy = 0, max_abs_mean_curvature = 0;
  std::optional<double> volume;
  double max_displacement = 0;
  int solver_iterations = 0;
  double solver_residual = 0;
  double seconds_assemble = 0, seconds_solve = 0, seconds_regularize = 0, seconds_step = 0;
  int quadrature_level = 0;
};

enum class StopReason {
  Converged,  // the stop rule was met
  MaxSteps,   // flow.max_steps iterations done
  Cancelled,  // the cancellation token was set
  Diverged,   // NaN, energy growth by orders of magnitude, an unstable time step, solver
              // failure (also a step that could not move a surface not at rest), folded surface
  TimeLimit,  // the deadline passed
  Collapsed,  // the surface shrank to (almost) nothing: MCF of a closed surface ends in a point
};
std::string_view to_string(StopReason reason);

/// Everything that depends on the topology and k alone: shared read-only across steps and jobs.
struct FlowTopology {
  int level = 1;
  BasisTable basis;
  McfPattern mcf;
  std::size_t bytes() const { return basis.bytes() + mcf.bytes(); }
};
/// \throws InterruptedError if `interruption` fires while the basis table is built.
FlowTopology build_flow_topology(const Topology& t, int k, const Interruption& interruption = {});

struct FlowContext {
  std::function<void(const StepMetrics&)> observer;  // called after every iteration (and step 0)
  /// The cancel flag and the deadline are checked between iterations and inside the long
  /// phases (basis-table builds, assembly, solver iterations, the final figures), so a run
  /// stops within a few tens of milliseconds of either (issue 14).
  const std::atomic<bool>* cancel = nullptr;
  std::optional<std::chrono::steady_clock::time_point> deadline;
  Interruption interruption() const { return {cancel, deadline}; }
  /// Supplies the per-topology objects for level k (e.g. from a BasisCache); built locally if
  /// unset. May throw InterruptedError (cached_topology() given this context does).
  std::function<std::shared_ptr<const FlowTopology>(const Topology&, int k)> topology_provider;
  /// Threads the run may use for its per-step loops (knot geometry, assembly). The
  /// results equal those of one thread to rounding; the linear solves stay on one thread.
  int threads = 1;
  /// Whether FlowResult::history keeps every row. A caller whose observer stores the rows
  /// (the service's registry, which bounds their memory) sets false: the history then holds
  /// only the latest row, and a long run costs no memory per step here.
  bool keep_history = true;
};

struct FlowResult {
  Points X;                          // the final control points M(0)
  std::vector<StepMetrics> history;  // step 0, every iteration, and the final row at level k+1
                                     // (only the latest row without FlowContext::keep_history)
  StopReason stop = StopReason::MaxSteps;
  std::string message;               // why it stopped, in words
  int quadrature_level = 0;          // k of the flow
  SurfaceMetrics final_metrics;      // at level k+1 (ENGINE.md §8)
};

/// The quadrature level of a flow: flow.quadrature_level if given, else the seed's rule
/// h_k^4 < epsilon; at least 1 for flows (ENGINE.md §4).
int flow_quadrature_level(const Topology& t, const Points& X0, const FlowOptions& options);

/// Runs the flow of options.type on control points X0. `curves` carry the co-normals of the
/// Willmore flow (sides without are Navier); MCF ignores them. Numerical failures end the run
/// with StopReason::Diverged and a message (no exception); invalid options or incompatible
/// co-normals throw InvalidInputError. A run stops as Converged only on a step that moved the
/// surface (or on one the solver could not resolve, when a probe step shows the surface at
/// rest: stop_rules.h); a step that moved nothing of a surface not at rest, and a flow made
/// unstable by its time step, end as Diverged. A cancel or deadline met while the run is
/// interrupted mid-step keeps the surface of the last whole step; after a deadline the final
/// figures are those of level k if level k+1 no longer fits in the time.
FlowResult run_flow(const Topology& t, const Points& X0, const std::vector<FeatureCurve>& curves, const FlowOptions& options,
                    const FlowContext& context = {});
/// The same without curves (no co-normal control anywhere).
FlowResult run_flow(const Topology& t, const Points& X0, const FlowOptions& options, const FlowContext& context = {});

}  // namespace subflow
