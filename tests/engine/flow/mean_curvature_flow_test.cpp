// Mean curvature flow (seed eq. (4), ENGINE.md §6.1, §10.5): planes stay planar, area falls
// monotonically, spheres shrink as R² = R0² − 4t, tubes converge to the catenoid.
#include "engine/flow/mean_curvature_flow.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <iostream>
#include <numbers>

#include "engine/fem/knot_geometry.h"
#include "engine/flow/flow_run.h"
#include "engine/mesh/build_topology.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

FlowOptions mcf(double tau, int steps, double tolerance = 1e-9) {
  FlowOptions o;
  o.type = FlowType::MeanCurvature;
  o.time_step = tau;
  o.max_steps = steps;
  o.tolerance = tolerance;
  o.quadrature_level = 1;
  return o;
}

TEST(CatenoidCase, ParameterAndArea) {
  const double c = corpus::catenoid_parameter(1.0, 0.4);
  EXPECT_NEAR(c * std::cosh(0.4 / c), 1.0, 1e-12);
  EXPECT_GT(c, 0.9);  // the stable branch
  EXPECT_NEAR(corpus::catenoid_area(1.0, 0.4), std::numbers::pi * c * (0.8 + c * std::sinh(0.8 / c)), 1e-12);
}

TEST(MeanCurvatureFlow, PlanarSheetStaysPlanar) {
  ControlMesh m = corpus::by_name("hybrid_sheet_6x4_perturbed");
  m.positions.col(2).setZero();
  const Topology t = build_topology(m);
  const FlowResult r = run_flow(t, m.positions, mcf(0.05, 10));
  EXPECT_EQ(r.stop, StopReason::MaxSteps) << r.message;
  EXPECT_EQ(r.X.col(2).cwiseAbs().maxCoeff(), 0.0);
  // The area of a plane region bounded by fixed curves cannot change; what moves is the
  // quadrature error of the reparametrised surface (measured 1.8e-5 at k = 1 on this mesh).
  for (const StepMetrics& row : r.history) EXPECT_NEAR(row.area, r.history.front().area, 1e-4 * r.history.front().area);
}

TEST(MeanCurvatureFlow, AreaDecreasesMonotonicallyForEveryTimeStep) {
  for (const char* name : {"hybrid_grid_6x6_random", "quad_grid_5x3_perturbed", "tri_grid_5x4_perturbed", "hybrid_sheet_6x4_crease"}) {
    ControlMesh m = corpus::by_name(name);
    for (int v = 0; v < m.num_vertices(); ++v) m.positions(v, 2) += 0.3 * std::sin(4 * m.positions(v, 0) + 1) * std::cos(3 * m.positions(v, 1));
    const Topology t = build_topology(m);
    for (double tau : {0.001, 0.01, 0.1, 1.0, 10.0}) {
      const FlowResult r = run_flow(t, m.positions, mcf(tau, 15));
      ASSERT_NE(r.stop, StopReason::Diverged) << name << " tau " << tau << ": " << r.message;
      for (std::size_t i = 1; i + 1 < r.history.size(); ++i)  // the last row is the finer re-evaluation
        EXPECT_LE(r.history[i].area, r.history[i - 1].area * (1 + 1e-12)) << name << " tau " << tau << " step " << i;
    }
  }
}

TEST(MeanCurvatureFlow, SphereShrinksAsRSquaredMinus4t) {
  for (const char* name : {"hybrid_sphere", "icosphere_split_once"}) {
    const ControlMesh m = corpus::by_name(name);
    const Topology t = build_topology(m);
    const double tau = 2e-3;
    const FlowResult r = run_flow(t, m.positions, mcf(tau, 40));
    ASSERT_EQ(r.stop, StopReason::MaxSteps) << r.message;
    // R² from the area, and its slope against time over the run (least squares).
    double st = 0, sr = 0, stt = 0, str = 0;
    const int n = static_cast<int>(r.history.size()) - 1;
    for (int i = 0; i < n; ++i) {
      const double time = r.history[i].time, r2 = r.history[i].area / (4 * std::numbers::pi);
      st += time, sr += r2, stt += time * time, str += time * r2;
    }
    const double slope = (n * str - st * sr) / (n * stt - st * st);
    std::cout << name << ": d(R^2)/dt = " << slope << " (exact -4)\n";
    EXPECT_NEAR(slope, -4.0, 0.08) << name;  // the control mesh is a coarse, perturbed sphere
  }
}

TEST(MeanCurvatureFlow, ClosedSurfaceCollapsesWithAClearStatus) {
  const ControlMesh m = corpus::by_name("cube");
  const Topology t = build_topology(m);
  const FlowResult r = run_flow(t, m.positions, mcf(0.01, 5000));
  EXPECT_TRUE(r.stop == StopReason::Collapsed || r.stop == StopReason::Diverged) << r.message;
  EXPECT_FALSE(r.message.empty());
}

TEST(MeanCurvatureFlow, ObserverSeesEveryIterationAndCancellationStopsBetweenThem) {
  const ControlMesh m = corpus::catenoid_tube(16, 4, 1.0, 0.4, true);
  const Topology t = build_topology(m);
  std::atomic<bool> cancel{false};
  std::vector<int> seen;
  FlowContext context;
  context.cancel = &cancel;
  context.observer = [&](const StepMetrics& row) {
    seen.push_back(row.step);
    if (row.step == 3) cancel = true;
  };
  const FlowResult r = run_flow(t, m.positions, mcf(0.1, 100, 0.0), context);
  EXPECT_EQ(r.stop, StopReason::Cancelled);
  // Rows 0..3 and no final re-evaluation at level k + 1: a cancelled run has no result, and
  // building the finer basis table would delay the cancel.
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(r.history.back().quadrature_level, 1);
  EXPECT_EQ(r.final_metrics.quadrature_level, 0);  // never evaluated
  for (std::size_t i = 1; i < r.history.size(); ++i) {
    EXPECT_EQ(r.history[i].solver_iterations > 0, true);
    EXPECT_LT(r.history[i].solver_residual, 1e-8);
  }
}

TEST(MeanCurvatureFlow, DeadlineEndsTheRunAsTimeLimit) {
  const ControlMesh m = corpus::catenoid_tube(16, 4, 1.0, 0.4, false);
  FlowContext context;
  context.deadline = std::chrono::steady_clock::now();
  const FlowResult r = run_flow(build_topology(m), m.positions, mcf(0.1, 100, 0.0), context);
  EXPECT_EQ(r.stop, StopReason::TimeLimit);
  EXPECT_EQ(r.X, m.positions);
}

TEST(MeanCurvatureFlow, DisplacementStopRuleIsTheSeeds) {
  const ControlMesh m = corpus::catenoid_tube(16, 4, 1.0, 0.4, false);
  FlowOptions o = mcf(0.5, 500, 1e-3);
  o.stop = StopRule::Displacement;
  const FlowResult r = run_flow(build_topology(m), m.positions, o);
  ASSERT_EQ(r.stop, StopReason::Converged) << r.message;
  const StepMetrics& last = r.history[r.history.size() - 2];
  EXPECT_LT(last.max_displacement, o.tolerance * o.time_step);
  EXPECT_GE(r.history[r.history.size() - 3].max_displacement, o.tolerance * o.time_step);
}

struct CatenoidRun {
  double error;
  double max_h_inner;
  int vertices, steps;
};

CatenoidRun catenoid(int around, int along, bool hybrid) {
  const double R = 1, h = 0.4;
  const ControlMesh m = corpus::catenoid_tube(around, along, R, h, hybrid);
  const Topology t = build_topology(m);
  // The shape settles within a few steps; afterwards the control points keep sliding
  // tangentially and the area creeps down by a fixed factor per step whatever tau (measured:
  // identical at tau = 10 and 100), so the energy rule per unit time fires early at large tau.
  // For a convergence study run a fixed 300 steps at tau = 10.
  const FlowResult r = run_flow(t, m.positions, mcf(10.0, 300, 0.0));
  EXPECT_EQ(r.stop, StopReason::MaxSteps) << r.message;
  // max |H| on faces away from the boundary strip (ENGINE.md §11) and away from quad/triangle
  // junctions, across which the Stam–Loop scheme is only C1 (its curvature jumps there; Schaefer
  // & Warren 2005 built a C2 variant for that reason): re-evaluate at the knots.
  const BasisTable table = build_basis_table(t, 1);
  std::vector<KnotGeometry> g;
  evaluate_knot_geometry(table, r.X, g);
  double max_h = 0;
  for (int e = 0; e < table.num_elements; ++e) {
    bool touches = false;
    for (int i = 0; i < t.face_size(e); ++i) touches |= t.kind(t.face(e)[i]) != VertexKind::Smooth;
    for (int i = 0; i < t.face_size(e) && !touches; ++i)
      for (int hh : t.outgoing(t.face(e)[i])) {
        touches |= t.kind(t.target(hh)) != VertexKind::Smooth;
        touches |= t.face_size(t.face_of(hh)) != t.face_size(e);  // a junction vertex
      }
    if (touches) continue;
    for (int q = table.knot_first[e]; q < table.knot_first[e + 1]; ++q) max_h = std::max(max_h, std::abs(g[q].H));
  }
  const double exact = corpus::catenoid_area(R, h);
  return {std::abs(r.final_metrics.area - exact) / exact, max_h, m.num_vertices(), r.history.back().step};
}

TEST(MeanCurvatureFlow, TubesConvergeToTheCatenoid) {
  for (bool hybrid : {false, true}) {
    std::vector<CatenoidRun> runs;
    for (auto [around, along] : {std::pair{16, 4}, std::pair{32, 8}, std::pair{64, 16}}) runs.push_back(catenoid(around, along, hybrid));
    for (std::size_t i = 0; i < runs.size(); ++i) {
      std::cout << (hybrid ? "hybrid" : "quad") << " tube, " << runs[i].vertices << " vertices: relative area error "
                << runs[i].error << ", max |H| off the boundary strip " << runs[i].max_h_inner << ", " << runs[i].steps
                << " steps";
      if (i > 0) std::cout << ", order " << std::log(runs[i - 1].error / runs[i].error) / std::log(2.0);
      std::cout << "\n";
    }
    // Prototype of ENGINE.md (all quads): 1.4e-4, 2.4e-5, 8.5e-6 at 80, 288, 1088 vertices.
    EXPECT_LT(runs[0].error, 1.4e-4);
    EXPECT_LT(runs[1].error, 2.4e-5);
    EXPECT_LT(runs[2].error, 8.5e-6);
    EXPECT_LT(runs[1].error, runs[0].error);
    EXPECT_LT(runs[2].error, runs[1].error);
    // Away from the boundary strip and the junctions the surface becomes minimal: |H| -> 0.
    EXPECT_GT(runs[1].max_h_inner, 0.0);
    EXPECT_LT(runs[2].max_h_inner, runs[1].max_h_inner);
  }
}


/// Assembly on several threads (element bands) sums the same element matrices in another order:
/// the same system to rounding, and the same flow to the solver's tolerance.
TEST(MeanCurvatureFlow, ThreadedAssemblyGivesTheSameSystemAndFlow) {
  const ControlMesh m = corpus::catenoid_tube(24, 8, 1.0, 0.4, true);
  const Topology t = build_topology(m);
  const FlowTopology ft = build_flow_topology(t, 1);
  std::vector<KnotGeometry> geometry;
  evaluate_knot_geometry(ft.basis, m.positions, geometry);
  McfStepper one(ft.basis, ft.mcf), three(ft.basis, ft.mcf);
  three.set_threads(3);
  one.assemble(geometry, m.positions, 0.05);
  three.assemble(geometry, m.positions, 0.05);
  Points a = m.positions, b = m.positions;
  one.solve(a);
  three.solve(b);
  EXPECT_GT((a - m.positions).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-12);
  FlowContext parallel;
  parallel.threads = 2;
  const FlowResult r1 = run_flow(t, m.positions, mcf(0.05, 5));
  const FlowResult r2 = run_flow(t, m.positions, mcf(0.05, 5), parallel);
  EXPECT_LT((r1.X - r2.X).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NEAR(r1.final_metrics.area, r2.final_metrics.area, 1e-10);
}

}  // namespace
}  // namespace subflow
