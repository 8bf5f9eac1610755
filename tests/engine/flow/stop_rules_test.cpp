// No wrong "succeeded" or "converged" (issue 14): co-normals that are not unit vectors are
// refused, an unstable time step and a step that moves nothing end as failures, a surface at
// rest still converges.
#include "engine/flow/stop_rules.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "engine/core/errors.h"
#include "engine/flow/flow_run.h"
#include "engine/mesh/build_topology.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

/// examples/spherical-cap.json: a flat disk of 145 vertices (24 around, 6 rings) whose boundary
/// co-normals are tilted 30° below the plane, W of the exact cap 2π(1 − cos 30°) = 0.8418.
ControlMesh cap_disk(double scale = 1) {
  ControlMesh m = corpus::polar_disk(24, 6, 1.0);
  FeatureCurve c;
  c.closed = true;
  const double alpha = std::numbers::pi / 6;
  for (int i = 0; i < 24; ++i) {
    const int v = m.num_vertices() - 24 + i;
    c.vertices.push_back(v);
    const Eigen::Vector3d er = Eigen::Vector3d(m.positions(v, 0), m.positions(v, 1), 0).normalized();
    c.conormals.push_back(scale * (std::cos(alpha) * er - std::sin(alpha) * Eigen::Vector3d::UnitZ()));
  }
  m.curves.push_back(c);
  return m;
}

FlowOptions cap_options(double tau, StopRule stop, int steps = 100) {
  FlowOptions o;
  o.type = FlowType::Willmore;
  o.time_step = tau;
  o.max_steps = steps;
  o.tolerance = 1e-6;
  o.stop = stop;
  o.quadrature_level = 1;
  return o;
}

std::string pointer_of_refusal(const ControlMesh& m) {
  try {
    build_topology(m);
  } catch (const InvalidInputError& e) {
    return e.pointer();
  }
  return "";
}

TEST(Conormals, OfOtherThanUnitLengthAreRefusedNamingTheVector) {
  for (double scale : {1e160, 1e-200, 2.0, 0.99, std::numeric_limits<double>::denorm_min() * 1e10})
    EXPECT_EQ(pointer_of_refusal(cap_disk(scale)), "/curves/0/conormals/0") << scale;
  ControlMesh m = cap_disk();
  m.curves[0].conormals[5] *= 1.01;
  EXPECT_EQ(pointer_of_refusal(m), "/curves/0/conormals/5");
  m = cap_disk();
  m.curves[0].conormals_right = m.curves[0].conormals;
  m.curves[0].conormals_right[3] *= 1e160;
  EXPECT_EQ(pointer_of_refusal(m), "/curves/0/conormals_right/3");
  // Zero (no control at that vertex) and lengths within 1e-3 of 1 are accepted.
  m = cap_disk();
  m.curves[0].conormals[2].setZero();
  m.curves[0].conormals[4] *= 1 + 5e-4;
  EXPECT_EQ(pointer_of_refusal(m), "");
}

TEST(Conormals, RunFlowRefusesThemTooWithoutBuildTopology) {
  const ControlMesh unit = cap_disk(), huge = cap_disk(1e160);
  const Topology t = build_topology(unit);
  try {
    run_flow(t, huge.positions, huge.curves, cap_options(2e-3, StopRule::Energy, 1));
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_EQ(e.pointer(), "/curves/0/conormals/0");
  }
}

TEST(Conormals, NearlyUnitOnesAreNormalised) {
  const ControlMesh unit = cap_disk(), near = cap_disk(1 + 9e-4);
  const Topology t = build_topology(unit);
  const FlowResult a = run_flow(t, unit.positions, unit.curves, cap_options(2e-3, StopRule::Energy, 5));
  const FlowResult b = run_flow(t, near.positions, near.curves, cap_options(2e-3, StopRule::Energy, 5));
  EXPECT_LT((a.X - b.X).cwiseAbs().maxCoeff(), 1e-7);  // the solves' tolerance, amplified
  EXPECT_GT(b.final_metrics.willmore_energy, 0.1);  // bending, not the flat disk of dropped co-normals
}

/// Problem 2: at time_step 1e3 the cap is reached by step 3 (W 0.794), then the scheme's
/// unstable mode takes over: W climbs to 2.6 by step 100 with steps growing 8x, and the
/// max_steps run "succeeded" at W = 2.84. Now it fails as unstable, long before.
TEST(StopRules, AnUnstableTimeStepEndsAsDiverged) {
  const ControlMesh m = cap_disk();
  const Topology t = build_topology(m);
  const FlowResult r = run_flow(t, m.positions, m.curves, cap_options(1e3, StopRule::Displacement));
  EXPECT_EQ(r.stop, StopReason::Diverged) << r.message;
  EXPECT_NE(r.message.find("unstable"), std::string::npos) << r.message;
  EXPECT_LT(r.history.size(), 60u);
  // With the energy rule the same run stops at the cap.
  const FlowResult e = run_flow(t, m.positions, m.curves, cap_options(1e3, StopRule::Energy));
  EXPECT_EQ(e.stop, StopReason::Converged) << e.message;
  EXPECT_NEAR(e.final_metrics.willmore_energy, 0.80, 0.03);
}

/// Problem 3: a step that moves nothing must not count as converged while the surface is not
/// at rest (time_step 1e-12: the stale LU factors accept the last solution, the step moves
/// exactly 0; 1e-300: a fresh factorisation moves it by rounding). Both rules said
/// "converged" on the flat disk.
TEST(StopRules, StepsThatMoveNothingOfASurfaceNotAtRestFail) {
  const ControlMesh m = cap_disk();
  const Topology t = build_topology(m);
  for (double tau : {1e-300, 1e-20, 1e-12})
    for (StopRule stop : {StopRule::Energy, StopRule::Displacement}) {
      const FlowResult r = run_flow(t, m.positions, m.curves, cap_options(tau, stop, 20));
      EXPECT_EQ(r.stop, StopReason::Diverged) << tau << ": " << r.message;
      EXPECT_NE(r.message.find("moved no control point"), std::string::npos) << r.message;
    }
  // Mean curvature flow of a bent sheet, the same.
  ControlMesh sheet = corpus::quad_grid(6, 6, 1.0);
  for (int v = 0; v < sheet.num_vertices(); ++v) sheet.positions(v, 2) = 0.3 * sheet.positions(v, 0) * sheet.positions(v, 1);
  FlowOptions mcf;
  mcf.type = FlowType::MeanCurvature;
  mcf.time_step = 1e-300;
  mcf.quadrature_level = 1;
  const FlowResult r = run_flow(build_topology(sheet), sheet.positions, mcf);
  EXPECT_EQ(r.stop, StopReason::Diverged) << r.message;
}

/// A plane at rest does not move (Willmore: any planar disk, n nᵀ removes in-plane motion;
/// mean curvature flow: a uniform grid, whose in-plane Laplacian vanishes): that is rest,
/// and the stop rule may say so after the first step.
TEST(StopRules, ASurfaceAtRestStillConverges) {
  const ControlMesh disk = corpus::polar_disk(16, 4, 1.0), grid = corpus::quad_grid(6, 6, 1.0);
  for (FlowType type : {FlowType::Willmore, FlowType::MeanCurvature})
    for (StopRule stop : {StopRule::Energy, StopRule::Displacement}) {
      const ControlMesh& m = type == FlowType::Willmore ? disk : grid;
      FlowOptions o = cap_options(type == FlowType::Willmore ? 1e-3 : 1e-2, stop, 10);
      o.type = type;
      const FlowResult r = run_flow(build_topology(m), m.positions, o);
      EXPECT_EQ(r.stop, StopReason::Converged) << r.message;
      EXPECT_EQ(r.history.size(), 3u) << r.message;  // step 0, step 1, final
    }
}

TEST(InstabilityWatch, FiresOnRisingEnergyWithGrowingStepsOnly) {
  InstabilityWatch converging;  // co-normals bending a disk: W rises, steps shrink
  for (int s = 1; s < 200; ++s) EXPECT_FALSE(converging.unstable_after(1 - std::exp(-0.1 * s), std::exp(-0.1 * s)));
  InstabilityWatch unstable;  // steps shrink to 1e-3, then both grow 5 % a step
  int fired = -1;
  double d = 1, w = 0.5;
  for (int s = 1; s < 100 && fired < 0; ++s) {
    if (s < 20) d *= 0.7, w += 0.01 * d;
    else d *= 1.05, w += 0.01;
    if (unstable.unstable_after(w, d)) fired = s;
  }
  EXPECT_GT(fired, 20);
  EXPECT_LT(fired, 20 + 20);  // 1.05^15 > 2
}

}  // namespace
}  // namespace subflow
