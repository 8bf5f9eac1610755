#pragma once
// What a run's steps must show before it may stop as "converged", and the signs that end it as
// a failure instead (ENGINE.md §6; issue 14). The stop rules of FlowOptions compare one step's
// energy change or displacement against the tolerance; these guards keep them from being
// fooled:
//  * A step too small to resolve. Both solvers stop at a residual of 1e-10 relative to their
//    right-hand side, which is the size of the positions, so a step that moves the surface by
//    less than that may be lost: with time_step 1e-12 on the spherical-cap example the stale
//    LU factors accept the last solution as the next, the step moves exactly 0, and both stop
//    rules said "converged" on the flat disk; with 1e-300 a fresh factorisation moves it by
//    rounding (3e-14). A step at rounding level (1e-13 of the positions' size) proves nothing
//    either way; a probe step of a time step the solver resolves tells a surface at rest (a
//    plane: it moves exactly nothing) from one the step could not move. (Steps between
//    rounding and the solver tolerance are left alone: a long run at a steady state
//    legitimately gets there, 4e-10 on the spherical cap after 1300 steps.)
//  * An unstable time step. The semi-implicit schemes are only conditionally stable for
//    Willmore: beyond the stable range a mode of the control net grows geometrically. The
//    energy (area or W) then rises step after step while the steps grow again after having
//    shrunk (spherical cap at time_step 1e3: W reaches 0.794 at step 3, then climbs to 2.6 by
//    step 100 with steps growing 8x, and a max_steps run "succeeded" at W = 2.84).
//    A converging flow shows neither: with co-normals W may rise, but its steps shrink.

#include <string>

#include "engine/mesh/control_mesh.h"
#include "engine/flow/flow_options.h"

namespace subflow {

/// Steps whose largest control-point displacement is at most this moved the surface by
/// rounding alone: 1e-13 of the size of the positions (their extent plus their distance from
/// the origin, which sets the size of the right-hand side). X is #V by 3.
double resolvable_displacement(const Points& X);

/// A time step with which a step of a flow that is not at rest moves the surface by more than
/// resolvable_displacement(): 1e-2 L² for mean curvature flow (velocity H ~ 1/L), 1e-3 L⁴
/// for Willmore (velocity ΔH ~ 1/L³), L the extent of X.
double probe_time_step(FlowType type, const Points& X);

/// Watches the energy and the step size of a run for the signature of instability above.
class InstabilityWatch {
 public:
  /// Both rose on this many consecutive steps...
  static constexpr int kRisingSteps = 5;
  /// ...and the step has grown to this multiple of the smallest one before it.
  static constexpr double kGrowth = 2;

  /// Feeds a step's energy and max displacement (steps in order, from step 1). True once the
  /// run shows the signature; describe() then says what was seen.
  bool unstable_after(double energy, double displacement);
  std::string describe() const;

 private:
  int steps_ = 0, rising_ = 0;
  double last_energy_ = 0, last_displacement_ = 0, smallest_ = 0;  // smallest step so far
};

}  // namespace subflow
