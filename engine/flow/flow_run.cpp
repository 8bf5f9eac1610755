#include "engine/flow/flow_run.h"

#include <cmath>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/fem/knot_geometry.h"
#include "engine/fem/quadrature.h"
#include "engine/flow/pieces.h"
#include "engine/flow/regularization.h"
#include "engine/flow/stop_rules.h"
#include "engine/flow/tangential_relaxation.h"
#include "engine/flow/willmore_flow.h"

namespace subflow {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// The energy whose decrease the stop rule watches (ENGINE.md §6).
double flow_energy(const FlowOptions& o, const SurfaceMetrics& m) {
  return o.type == FlowType::Willmore ? m.willmore_energy : m.area;
}

StepMetrics metrics_row(int step, double time, double tau, const SurfaceMetrics& m) {
  StepMetrics r;
  r.step = step;
  r.time = time;
  r.time_step = tau;
  r.area = m.area;
  r.willmore_energy = m.willmore_energy;
  r.max_abs_mean_curvature = m.max_abs_mean_curvature;
  r.volume = m.volume;
  r.quadrature_level = m.quadrature_level;
  return r;
}

/// One step of time step `probe` from X on a copy: "" if it moves no control point by more than
/// `allowed` (the surface is at rest), else how far it moved.
std::string probe_for_motion(McfStepper* mcf, WillmoreStepper* willmore, const std::vector<KnotGeometry>& geometry,
                             const Points& X, double probe, double allowed) {
  Points moved = X;
  if (mcf) {
    mcf->assemble(geometry, X, probe);
    mcf->solve(moved);
  } else {
    willmore->assemble(geometry, X, probe);
    willmore->solve(moved);
  }
  const double distance = (moved - X).rowwise().norm().maxCoeff();
  if (distance <= allowed) return "";
  std::ostringstream out;
  out << "a step of time_step " << probe << " moves it by " << distance;
  return out.str();
}

}  // namespace

std::string_view to_string(StopReason reason) {
  switch (reason) {
    case StopReason::Converged: return "converged";
    case StopReason::MaxSteps: return "max_steps";
    case StopReason::Cancelled: return "cancelled";
    case StopReason::Diverged: return "diverged";
    case StopReason::TimeLimit: return "time_limit";
    case StopReason::Collapsed: return "collapsed";
  }
  return "unknown";
}

FlowTopology build_flow_topology(const Topology& t, int k, const Interruption& interruption) {
  FlowTopology ft;
  ft.level = k;
  ft.basis = build_basis_table(t, k, interruption);
  ft.mcf = build_mcf_pattern(t, ft.basis);
  return ft;
}

int flow_quadrature_level(const Topology& t, const Points& X0, const FlowOptions& options) {
  if (options.quadrature_level) {
    if (*options.quadrature_level > kMaxQuadratureLevel)
      throw InvalidInputError("/flow/quadrature_level", "quadrature_level is at most " + std::to_string(kMaxQuadratureLevel));
    return std::max(1, *options.quadrature_level);  // k = 0 collapses flows (ENGINE.md §4, §11)
  }
  return quadrature_level_for(t, X0, options.quadrature_epsilon, 1);
}

FlowResult run_flow(const Topology& t, const Points& X0, const FlowOptions& options, const FlowContext& context) {
  return run_flow(t, X0, {}, options, context);
}

FlowResult run_flow(const Topology& t, const Points& X0, const std::vector<FeatureCurve>& curves, const FlowOptions& options,
                    const FlowContext& context) {
  if (!(options.time_step > 0)) throw InvalidInputError("/flow/time_step", "time_step must be positive");
  FlowResult result;
  result.X = X0;
  const int k = options.type == FlowType::None ? 0 : flow_quadrature_level(t, X0, options);
  result.quadrature_level = k;
  const bool closed = is_closed(t);
  const double tau = options.time_step;

  const Interruption interruption = context.interruption();
  auto report = [&](const StepMetrics& row) {
    if (context.keep_history || result.history.empty()) result.history.push_back(row);
    else result.history.back() = row;
    if (context.observer) context.observer(row);
  };
  auto finish = [&](StopReason why, std::string message) {
    result.stop = why;
    result.message = std::move(message);
  };
  auto finish_interrupted = [&](const InterruptedError& e, const std::string& when) {
    if (e.cause() == InterruptCause::Cancelled) finish(StopReason::Cancelled, "cancelled " + when);
    else finish(StopReason::TimeLimit, "time limit reached " + when);
  };

  std::shared_ptr<const FlowTopology> topo;
  try {
    topo = context.topology_provider ? context.topology_provider(t, k)
                                     : std::make_shared<const FlowTopology>(build_flow_topology(t, k, interruption));
  } catch (const InterruptedError& e) {
    // Nothing was evaluated: no metrics, the input as the surface.
    finish_interrupted(e, "while building the basis table of quadrature level " + std::to_string(k) + ", before the first step");
    return result;
  }
  std::vector<KnotGeometry> geometry;

  Points& X = result.X;
  SurfaceMetrics current;
  try {
    evaluate_knot_geometry(topo->basis, X, geometry, context.threads);
    current = surface_metrics(topo->basis, geometry, closed);
  } catch (const NumericalError& e) {
    finish(StopReason::Diverged, std::string("the initial surface is degenerate: ") + e.what());
    return result;
  }
  report(metrics_row(0, 0, tau, current));
  const double initial_energy = flow_energy(options, current), initial_area = current.area;
  // Absolute floor of the energy in the stop rule: an open Willmore surface becoming minimal
  // has W -> 0 (ENGINE.md §6); below 1e-6 of the initial energy (or of the area scale) the
  // relative rate is measured against the floor.
  const double energy_floor = 1e-6 * std::max(initial_energy, options.type == FlowType::Willmore ? 1e-3 : 0.0);
  // Divergence: the energy grows by orders of magnitude over its scale; ∫H² dA is
  // scale-invariant, and a flat start has W = 0, so Willmore measures against 4π (a sphere).
  const double energy_scale = options.type == FlowType::Willmore ? std::max(initial_energy, 4 * M_PI) : initial_energy;

  if (options.type == FlowType::None) {
    finish(StopReason::Converged, "no flow: the limit surface of the input");
  } else {
    // The flow's stepper: MCF from the cached pattern; Willmore also depends on the co-normal
    // data (which curve sides carry unknowns), so its pattern is built per run.
    std::optional<McfStepper> mcf;
    std::optional<WillmorePattern> willmore_pattern;
    std::optional<WillmoreStepper> willmore;
    if (options.type == FlowType::Willmore) {
      Pieces pieces = surface_pieces(t);
      std::vector<ConormalSide> sides = conormal_sides(t, pieces, curves, X);
      willmore_pattern.emplace(build_willmore_pattern(t, topo->basis, std::move(pieces), std::move(sides)));
      willmore.emplace(topo->basis, *willmore_pattern);
      willmore->set_threads(context.threads);
      willmore->set_interruption(interruption);
    } else {
      mcf.emplace(topo->basis, topo->mcf);
      mcf->set_threads(context.threads);
      mcf->set_interruption(interruption);
    }
    const bool can_move = mcf ? topo->mcf.num_unknowns > 0 : willmore_pattern->num_blocks > 0;
    const double resolution = resolvable_displacement(X);
    InstabilityWatch stability;
    bool at_rest = false;  // a probe showed the surface at rest (stop_rules.h)
    std::optional<Regularizer> regularizer;
    if (options.regularization.enabled) regularizer.emplace(t, fixed_vertices(t));
    // Willmore moves control points only normally in the continuum; their discrete tangential
    // drift is relaxed back towards the input's layout after every step when asked.
    std::optional<TangentialRelaxation> relaxation;
    if (willmore && options.tangential_relaxation > 0) relaxation.emplace(t, moving_vertices(t), X);
    finish(StopReason::MaxSteps, "reached max_steps = " + std::to_string(options.max_steps));
    Points previous;
    for (int step = 1; step <= options.max_steps; ++step) {
      if (context.cancel && context.cancel->load()) {
        finish(StopReason::Cancelled, "cancelled after " + std::to_string(step - 1) + " steps");
        break;
      }
      if (context.deadline && Clock::now() > *context.deadline) {
        finish(StopReason::TimeLimit, "time limit reached after " + std::to_string(step - 1) + " steps");
        break;
      }
      const auto start = Clock::now();
      StepMetrics row;
      previous = X;
      try {
        if (mcf) mcf->assemble(geometry, X, tau);
        else willmore->assemble(geometry, X, tau);
        row.seconds_assemble = seconds_since(start);
        const auto solve_start = Clock::now();
        const SolveReport solve = mcf ? mcf->solve(X) : willmore->solve(X);
        row.seconds_solve = seconds_since(solve_start);
        row.solver_iterations = solve.iterations;
        row.solver_residual = solve.residual;
        if (relaxation) relaxation->apply(X, options.tangential_relaxation);
        if (regularizer && step % options.regularization.every == 0) {
          const auto reg_start = Clock::now();
          regularizer->run(X, options.regularization);
          row.seconds_regularize = seconds_since(reg_start);
        }
        evaluate_knot_geometry(topo->basis, X, geometry, context.threads);
      } catch (const NumericalError& e) {
        X = previous;
        finish(StopReason::Diverged, std::string("step ") + std::to_string(step) + ": " + e.what());
        break;
      } catch (const InterruptedError& e) {
        // Mid-step: the surface of the last whole step stands (its geometry may be half
        // overwritten, but `current` holds its figures and nothing reads `geometry` again).
        X = previous;
        finish_interrupted(e, "during step " + std::to_string(step) + ", after " + std::to_string(step - 1) + " steps");
        break;
      }
      const SurfaceMetrics next = surface_metrics(topo->basis, geometry, closed);
      const StepMetrics m = metrics_row(step, step * tau, tau, next);
      row.step = m.step;
      row.time = m.time;
      row.time_step = tau;
      row.area = m.area;
      row.willmore_energy = m.willmore_energy;
      row.max_abs_mean_curvature = m.max_abs_mean_curvature;
      row.volume = m.volume;
      row.quadrature_level = k;
      row.max_displacement = (X - previous).rowwise().norm().maxCoeff();
      row.seconds_step = seconds_since(start);
      report(row);

      const double E0 = flow_energy(options, current), E1 = flow_energy(options, next);
      current = next;
      if (!std::isfinite(E1) || E1 > 1e3 * energy_scale || next.area > 1e3 * initial_area) {
        finish(StopReason::Diverged, "energy grew from " + std::to_string(initial_energy) + " to " + std::to_string(E1) +
                                         " (area " + std::to_string(next.area) + "): reduce time_step");
        break;
      }
      if (closed && next.area < 1e-6 * initial_area) {
        finish(StopReason::Collapsed, "the surface collapsed: area " + std::to_string(next.area) + " after " +
                                          std::to_string(step) + " steps (closed surfaces shrink to a point under mean curvature flow)");
        break;
      }
      if (stability.unstable_after(E1, row.max_displacement)) {
        finish(StopReason::Diverged, "step " + std::to_string(step) + ": " + stability.describe() +
                                         (willmore ? " (or set flow.tangential_relaxation, e.g. 0.05)" : ""));
        break;
      }
      if (can_move && !at_rest && row.max_displacement <= resolution) {
        // A step below the solvers' resolution says nothing about convergence (stop_rules.h):
        // a step of a time step they resolve tells a surface at rest from one this step could
        // not move. A surface not at rest ends the run, and one at rest stays at rest, so the
        // probe (which disturbs the steppers' guesses and factors a little) runs at most once.
        std::string failure;
        try {
          // At rest means: the probe's velocity passes the displacement rule too (or, for the
          // energy rule, the probe moves nothing beyond rounding).
          const double probe = probe_time_step(options.type, X);
          const double allowed = options.stop == StopRule::Displacement ? std::max(resolution, options.tolerance * probe) : resolution;
          failure = probe_for_motion(mcf ? &*mcf : nullptr, willmore ? &*willmore : nullptr, geometry, X, probe, allowed);
        } catch (const NumericalError& e) {
          failure = std::string("a probe step failed too: ") + e.what();
        } catch (const InterruptedError& e) {
          finish_interrupted(e, "after " + std::to_string(step) + " steps");
          break;
        }
        if (!failure.empty()) {
          std::ostringstream msg;
          msg << "step " << step << " moved no control point by more than " << resolution
              << " (rounding; max displacement " << row.max_displacement << ") though the surface is not at rest: "
              << failure << "; time_step " << tau << " is too small to move it, or the solve is degenerate";
          finish(StopReason::Diverged, msg.str());
          break;
        }
        at_rest = true;  // the stop rule below may trust this step
      }
      const bool stop = options.stop == StopRule::Energy
                            ? std::abs(E0 - E1) / (tau * std::max(E1, energy_floor)) < options.tolerance
                            : row.max_displacement < options.tolerance * tau;
      if (stop) {
        std::ostringstream msg;
        msg << "converged after " << step << " steps ("
            << (options.stop == StopRule::Energy ? "relative energy decrease per unit time" : "max displacement / time step")
            << " below " << options.tolerance << ")";
        finish(StopReason::Converged, msg.str());
        break;
      }
    }
  }

  // Final figures one quadrature level finer (ENGINE.md §8), streamed: the finer table is four
  // times the flow's own. Not for a cancelled run: nobody gets its result. After the deadline
  // (or if it passes meanwhile) the level-k figures of the last surface stand instead.
  if (result.stop == StopReason::Cancelled) return result;
  std::vector<KnotGeometry>().swap(geometry);  // not needed any more: its memory is the finer refinement's
  try {
    result.final_metrics = streamed_surface_metrics(t, X, k + 1, closed, context.threads, interruption);
    StepMetrics last = metrics_row(result.history.back().step, result.history.back().time, tau, result.final_metrics);
    report(last);
  } catch (const InterruptedError& e) {
    if (e.cause() == InterruptCause::Cancelled) {
      finish(StopReason::Cancelled, "cancelled while computing the final figures, after " +
                                        std::to_string(result.history.back().step) + " steps");
      return result;
    }
    result.final_metrics = current;
    report(metrics_row(result.history.back().step, result.history.back().time, tau, current));
    result.message += " (final figures at quadrature level " + std::to_string(k) + ": the time limit left no time for level " +
                      std::to_string(k + 1) + ")";
  } catch (const NumericalError& e) {
    if (result.stop != StopReason::Diverged && result.stop != StopReason::Collapsed)
      finish(StopReason::Diverged, std::string("the final surface is degenerate: ") + e.what());
  }
  return result;
}

}  // namespace subflow
