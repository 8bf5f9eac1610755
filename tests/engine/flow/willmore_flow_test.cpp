// Willmore flow with co-normal boundary control (seed eqs. (1)–(2), ENGINE.md §6.2, §10.6).
#include "engine/flow/willmore_flow.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <iostream>
#include <numbers>

#include "engine/core/errors.h"
#include "engine/flow/flow_run.h"
#include "engine/fem/knot_geometry.h"
#include "engine/flow/pieces.h"
#include "engine/mesh/build_topology.h"
#include "engine/subdivision/tessellation.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

FlowOptions willmore(double tau, int steps) {
  FlowOptions o;
  o.type = FlowType::Willmore;
  o.time_step = tau;
  o.max_steps = steps;
  o.tolerance = 0;  // run all steps
  o.quadrature_level = 1;
  return o;
}

/// The disk's boundary ring as a closed curve with co-normals tilted alpha below the plane
/// (outward co-normal of a cap bulging towards +z).
ControlMesh disk_with_conormals(int around, int rings, double alpha) {
  ControlMesh m = corpus::polar_disk(around, rings, 1.0);
  FeatureCurve c;
  c.closed = true;
  for (int i = 0; i < around; ++i) {
    const int v = m.num_vertices() - around + i;
    c.vertices.push_back(v);
    const Eigen::Vector3d er = Eigen::Vector3d(m.positions(v, 0), m.positions(v, 1), 0).normalized();
    c.conormals.push_back(std::cos(alpha) * er - std::sin(alpha) * Eigen::Vector3d::UnitZ());
  }
  m.curves.push_back(c);
  return m;
}

TEST(WillmoreFlow, PlaneWithoutOrWithInPlaneConormalsIsStationary) {
  for (double alpha : {-1.0, 0.0}) {  // -1: no co-normals (Navier); 0: in-plane co-normals
    ControlMesh m = alpha < 0 ? corpus::polar_disk(16, 4, 1.0) : disk_with_conormals(16, 4, alpha);
    const Topology t = build_topology(m);
    const FlowResult r = run_flow(t, m.positions, m.curves, willmore(0.01, 5));
    ASSERT_EQ(r.stop, StopReason::MaxSteps) << r.message;
    // The normal projection n nᵀ in B and C removes the in-plane part of 𝐇: nothing moves.
    EXPECT_LT((r.X - m.positions).cwiseAbs().maxCoeff(), 1e-12) << alpha;
    EXPECT_LT(r.final_metrics.willmore_energy, 1e-20);
  }
}

TEST(WillmoreFlow, TiltedConormalsMakeASphericalCap) {
  // A unit disk with co-normals tilted by 30 degrees flows to the cap of the sphere of radius
  // 1/sin 30° = 2: depth (1 - cos 30°)/sin 30° = 0.267949. Prototype: 0.2723 with 89 vertices.
  const double alpha = std::numbers::pi / 6, exact = (1 - std::cos(alpha)) / std::sin(alpha);
  double previous = 1;
  for (auto [around, rings] : {std::pair{16, 4}, std::pair{24, 6}}) {
    const ControlMesh m = disk_with_conormals(around, rings, alpha);
    const Topology t = build_topology(m);
    const FlowResult r = run_flow(t, m.positions, m.curves, willmore(0.002, 100));
    ASSERT_EQ(r.stop, StopReason::MaxSteps) << r.message;
    const Tessellation tess = limit_tessellation(t, r.X, 2);
    const double depth = tess.positions.col(2).maxCoeff();
    const double error = std::abs(depth - exact) / exact;
    std::cout << m.num_vertices() << " vertices: cap depth " << depth << " (exact " << exact << ", error " << error << "), W "
              << r.final_metrics.willmore_energy << " (exact " << 2 * std::numbers::pi * (1 - std::cos(alpha)) << ")\n";
    EXPECT_GT(depth, 0);  // the outward co-normal convention: tilted down, bulging up
    EXPECT_LT(error, 0.04);
    EXPECT_LT(error, previous);
    previous = error;
  }
}

TEST(WillmoreFlow, NavierTubeGivesTheCatenoidOfMeanCurvatureFlow) {
  const ControlMesh m = corpus::catenoid_tube(16, 4, 1.0, 0.4, true);
  const Topology t = build_topology(m);
  const FlowResult w = run_flow(t, m.positions, willmore(0.01, 200));
  ASSERT_EQ(w.stop, StopReason::MaxSteps) << w.message;
  FlowOptions o = willmore(10, 300);
  o.type = FlowType::MeanCurvature;
  const FlowResult mcf = run_flow(t, m.positions, o);
  const double exact = corpus::catenoid_area(1.0, 0.4);
  std::cout << "Navier tube: area " << w.final_metrics.area << ", MCF " << mcf.final_metrics.area << ", catenoid " << exact << "\n";
  // Measured 3e-5 apart; the discretisation error of either is 2e-5..5e-5.
  EXPECT_NEAR(w.final_metrics.area, mcf.final_metrics.area, 1e-4 * exact);
  EXPECT_NEAR(w.final_metrics.area, exact, 1e-4 * exact);
  for (std::size_t i = 1; i + 1 < w.history.size(); ++i)
    EXPECT_LE(w.history[i].willmore_energy, w.history[i - 1].willmore_energy * (1 + 1e-9)) << "step " << i;
}

TEST(WillmoreFlow, EnergyDecreasesOnOpenSurfacesWithSmallSteps) {
  for (const char* name : {"hybrid_sheet_6x4_perturbed", "quad_grid_5x3_perturbed", "tri_grid_5x4_perturbed"}) {
    ControlMesh m = corpus::by_name(name);
    for (int v = 0; v < m.num_vertices(); ++v) m.positions(v, 2) += 0.2 * std::sin(3 * m.positions(v, 0)) * std::cos(2 * m.positions(v, 1));
    const FlowResult r = run_flow(build_topology(m), m.positions, willmore(1e-4, 20));
    ASSERT_EQ(r.stop, StopReason::MaxSteps) << name << ": " << r.message;
    for (std::size_t i = 1; i + 1 < r.history.size(); ++i)
      EXPECT_LE(r.history[i].willmore_energy, r.history[i - 1].willmore_energy * (1 + 1e-9)) << name << " step " << i;
  }
}

TEST(WillmoreFlow, IncompatibleConormalsAtACornerAreRejected) {
  ControlMesh m = corpus::quad_grid(4, 4, 1.0);
  // Two boundary curves meeting at corner 0: the bottom edge and the left edge.
  FeatureCurve bottom, left;
  for (int i = 0; i <= 4; ++i) bottom.vertices.push_back(i), left.vertices.push_back(5 * i);
  for (int i = 0; i <= 4; ++i) {
    bottom.conormals.push_back(Eigen::Vector3d(0, -1, 0));
    left.conormals.push_back(Eigen::Vector3d(-1, 0, 0));
  }
  left.conormals[0] = Eigen::Vector3d(-1, 0, -1).normalized();  // 45 degrees out of the sheet's plane
  m.curves = {bottom, left};
  const Topology t = build_topology(m);
  try {
    run_flow(t, m.positions, m.curves, willmore(0.01, 1));
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_EQ(e.pointer(), "/curves/1/conormals");
    EXPECT_NE(std::string(e.what()).find("out of the plane"), std::string::npos);
  }
}

/// A long run stays at its steady state with flow.tangential_relaxation: without it the control
/// rings of the polar disk pair up and the spherical cap blows up after about a thousand steps.
TEST(WillmoreFlow, SphericalCapStaysSteadyOverALongRun) {
  const ControlMesh m = disk_with_conormals(16, 4, std::numbers::pi / 6);
  FlowOptions o = willmore(2e-3, 1500);
  o.tangential_relaxation = 0.05;
  const FlowResult r = run_flow(build_topology(m), m.positions, m.curves, o);
  ASSERT_EQ(r.stop, StopReason::MaxSteps) << r.message;
  const double w_mid = r.history[500].willmore_energy, w_end = r.history[1500].willmore_energy;
  EXPECT_NEAR(w_end, w_mid, 0.01 * w_mid);
  EXPECT_NEAR(w_end, 2 * std::numbers::pi * (1 - std::cos(std::numbers::pi / 6)), 0.1);
}

/// A closed hybrid genus-0 control mesh that is far from round: the cuboctahedron (8 triangles,
/// 6 quads) stretched 1.6× along x, refined `levels` times by the hybrid scheme itself.
LevelMesh stretched_cuboctahedron(int levels) {
  ControlMesh m = corpus::by_name("cuboctahedron");
  m.positions.col(0) *= 1.6;
  return refine_to_level(build_topology(m), m.positions, levels);
}

/// ENGINE.md §11: a closed hybrid surface should flow to a round sphere, ∫H² dA → 4π (the
/// minimum over closed surfaces, Willmore's theorem). Measured here, for the closing note:
/// the energy after the flow settles falls towards 4π under refinement and stays there.
TEST(WillmoreFlow, ClosedHybridSurfaceFlowsTowardsTheRoundSphere) {
  std::vector<double> excess;
  for (int levels : {1, 2}) {
    const LevelMesh m = stretched_cuboctahedron(levels);
    const int steps = 400;
    FlowOptions o = willmore(2e-3, steps);
    o.tangential_relaxation = 0.05;  // without: 13.22 and creeping up at 42 vertices, 12.607 at 162
    const FlowResult r = run_flow(m.topology, m.X, o);
    ASSERT_EQ(r.stop, StopReason::MaxSteps) << r.message;
    const double w0 = r.history.front().willmore_energy, w = r.final_metrics.willmore_energy;
    // Long-run behaviour: the last quarter of the run changes the energy by little.
    const double w_late = r.history[3 * steps / 4].willmore_energy, w_end = r.history[steps].willmore_energy;
    std::cout << "stretched cuboctahedron, " << m.topology.num_vertices() << " vertices: W " << w0 << " -> " << w
              << " (4pi = " << 4 * std::numbers::pi << "), last quarter " << w_late << " -> " << w_end << "\n";
    EXPECT_LT(w, w0);
    EXPECT_LT(std::abs(w_end - w_late), 0.01 * (w0 - 4 * std::numbers::pi));
    excess.push_back(w - 4 * std::numbers::pi);
  }
  EXPECT_GT(excess[0], 0);  // 4π is the minimum: a discretisation below it would be suspect
  EXPECT_LT(std::abs(excess[1]), 0.5 * std::abs(excess[0]));
  EXPECT_LT(std::abs(excess[1]), 0.01 * 4 * std::numbers::pi);
}

/// The eight valence-3 vertices of a cube carry linearly dependent limit basis functions (the
/// alternating pattern subdivides to zero), so the Galerkin system is singular though
/// consistent: the flow must still run, and by symmetry it keeps the energy.
TEST(WillmoreFlow, CubeWithADependentBasisStillFlows) {
  const ControlMesh m = corpus::by_name("cube");
  const FlowResult r = run_flow(build_topology(m), m.positions, willmore(1e-3, 30));
  ASSERT_EQ(r.stop, StopReason::MaxSteps) << r.message;
  EXPECT_NEAR(r.history[30].willmore_energy, r.history.front().willmore_energy, 1e-6);  // [31]: level k+1
  EXPECT_LT(r.X.cwiseAbs().maxCoeff(), 10.0);  // no drift along the dependent combination
}

/// A bent quad sheet (its limit a cylinder patch over z = 0.3 sin 2x, all normals in the
/// xz-plane) turned by 40° about the y-axis: every normal turns by that rotation, the minimal
/// one between old and new normal, so the stepper's rotated stale factors are exact for the
/// turned system (M and L are invariant, n nᵀ and ∇n turn with it). The step needs no new
/// factorisation and one GMRES iteration. (Triangles would make the limit vary along y, the
/// normals gain small y-components and the minimal rotations differ from the rigid one by
/// ~1e-4: enough, at this stiffness, to cost a few iterations.)
TEST(WillmoreFlow, KeptFactorsFollowTheSurfaceTurning) {
  ControlMesh m;
  const int nx = 12, ny = 8;
  m.positions.resize((nx + 1) * (ny + 1), 3);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = 1.5 * i / nx, y = static_cast<double>(j) / ny;
      m.positions.row(j * (nx + 1) + i) << x, y, 0.3 * std::sin(2 * x);
    }
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 2, d = a + nx + 1;
      m.faces.push_back(Face::quad(a, b, c, d));
    }
  const Topology t = build_topology(m);
  const FlowTopology ft = build_flow_topology(t, 1);
  const WillmorePattern pattern = build_willmore_pattern(t, ft.basis, surface_pieces(t), {});
  const Eigen::Matrix3d R = Eigen::AngleAxisd(40 * std::numbers::pi / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Points turned = m.positions * R.transpose();
  const double tau = 1e-3;
  std::vector<KnotGeometry> geometry;
  auto step = [&](WillmoreStepper& stepper, const Points& start) {
    Points X = start;
    evaluate_knot_geometry(ft.basis, X, geometry);
    stepper.assemble(geometry, X, tau);
    return std::pair{stepper.solve(X), X};
  };
  WillmoreStepper stepper(ft.basis, pattern), fresh(ft.basis, pattern);
  const auto [first, moved] = step(stepper, m.positions);
  const auto [report, moved_turned] = step(stepper, turned);
  EXPECT_EQ(stepper.factorizations(), 1);
  EXPECT_LE(report.iterations, 1) << report.residual;
  // The same step as from scratch, turned (the flow is rotation invariant).
  const auto [direct, reference] = step(fresh, turned);
  EXPECT_LT((moved_turned - reference).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((moved_turned - moved * R.transpose()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT((moved - m.positions).cwiseAbs().maxCoeff(), 1e-4);  // the step does move the sheet
}

/// Assembly on several threads sums the same element matrices in another order: the system
/// equals the one-thread system to rounding, and so do the flow's steps.
TEST(WillmoreFlow, ThreadedAssemblyGivesTheSameSystemAndFlow) {
  const ControlMesh m = disk_with_conormals(24, 6, 0.4);  // hybrid, with co-normal unknowns
  const Topology t = build_topology(m);
  const FlowTopology ft = build_flow_topology(t, 1);
  const WillmorePattern pattern =
      build_willmore_pattern(t, ft.basis, surface_pieces(t), conormal_sides(t, surface_pieces(t), m.curves, m.positions));
  ASSERT_FALSE(pattern.sides.empty());
  std::vector<KnotGeometry> geometry;
  evaluate_knot_geometry(ft.basis, m.positions, geometry);
  WillmoreStepper one(ft.basis, pattern), three(ft.basis, pattern);
  three.set_threads(3);
  for (int repeat = 0; repeat < 2; ++repeat) {  // the second assembly reuses the thread buffers
    one.assemble(geometry, m.positions, 1e-3);
    three.assemble(geometry, m.positions, 1e-3);
    const Eigen::Map<const Eigen::VectorXd> a(one.matrix().valuePtr(), one.matrix().nonZeros());
    const Eigen::Map<const Eigen::VectorXd> b(three.matrix().valuePtr(), three.matrix().nonZeros());
    EXPECT_GT(a.cwiseAbs().maxCoeff(), 0);
    EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-14 * a.cwiseAbs().maxCoeff());
    EXPECT_LT((one.rhs() - three.rhs()).cwiseAbs().maxCoeff(), 1e-14 * one.rhs().cwiseAbs().maxCoeff());
  }
  // Two components (a disk and a shifted copy): the bands follow each in turn.
  ControlMesh two = corpus::with_shifted_copy(corpus::polar_disk(16, 4, 1.0), 3.0);
  const int V = two.num_vertices() / 2;
  two.positions.bottomRows(V).col(2).array() += 0.2 * two.positions.topRows(V).col(0).array().square();  // bent
  const Topology t2 = build_topology(two);
  const FlowTopology ft2 = build_flow_topology(t2, 1);
  const WillmorePattern pattern2 = build_willmore_pattern(t2, ft2.basis, surface_pieces(t2), {});
  evaluate_knot_geometry(ft2.basis, two.positions, geometry);
  WillmoreStepper single(ft2.basis, pattern2), pair(ft2.basis, pattern2);
  pair.set_threads(2);
  single.assemble(geometry, two.positions, 1e-3);
  pair.assemble(geometry, two.positions, 1e-3);
  const Eigen::Map<const Eigen::VectorXd> c(single.matrix().valuePtr(), single.matrix().nonZeros());
  const Eigen::Map<const Eigen::VectorXd> d(pair.matrix().valuePtr(), pair.matrix().nonZeros());
  EXPECT_LT((c - d).cwiseAbs().maxCoeff(), 1e-14 * c.cwiseAbs().maxCoeff());
  EXPECT_LT((single.rhs() - pair.rhs()).cwiseAbs().maxCoeff(), 1e-14 * single.rhs().cwiseAbs().maxCoeff());

  FlowContext serial, parallel;
  parallel.threads = 2;
  const FlowResult r1 = run_flow(t, m.positions, m.curves, willmore(0.002, 5), serial);
  const FlowResult r2 = run_flow(t, m.positions, m.curves, willmore(0.002, 5), parallel);
  ASSERT_EQ(r1.stop, StopReason::MaxSteps) << r1.message;
  ASSERT_EQ(r2.stop, StopReason::MaxSteps) << r2.message;
  // The steps agree to the linear solver's accuracy (relative residual 1e-10, amplified by the
  // system's condition), far below the steps themselves. Measured 5.9e-9 in positions and
  // 5.7e-12 in the energy, but the kept-factor solver refactors by measured time, so on a
  // loaded machine the two runs can refactor at different steps and differ by more (this
  // failed once in a parallel ctest at the former bounds of 1e-7 and 1e-9).
  EXPECT_GT((r1.X - m.positions).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((r1.X - r2.X).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_NEAR(r1.final_metrics.willmore_energy, r2.final_metrics.willmore_energy, 1e-8 * r1.final_metrics.willmore_energy);
}

/// A system whose LU factors would exceed the direct solver's memory limit is solved by
/// multigrid-preconditioned GMRES instead, and the flow is the same: here on a hybrid disk with
/// co-normal unknowns (curve vertices with an 𝐇 block and no position block).
TEST(WillmoreFlow, AMeshTooLargeForTheDirectSolverIsSolvedByMultigrid) {
  const ControlMesh m = disk_with_conormals(24, 6, 0.4);
  const Topology t = build_topology(m);
  const FlowTopology ft = build_flow_topology(t, 1);
  const WillmorePattern pattern =
      build_willmore_pattern(t, ft.basis, surface_pieces(t), conormal_sides(t, surface_pieces(t), m.curves, m.positions));
  ASSERT_FALSE(pattern.sides.empty());
  StaleLuOptions tiny;
  tiny.max_factor_bytes = 1000;  // far below these factors
  WillmoreStepper direct(ft.basis, pattern), multigrid(ft.basis, pattern, tiny);
  MultigridSolverOptions levels;
  levels.multigrid.coarsest_blocks = 40;  // several levels on this small mesh
  multigrid.set_multigrid_options(levels);
  std::vector<KnotGeometry> geometry;
  Points X = m.positions, Y = m.positions;
  for (int step = 0; step < 6; ++step) {
    evaluate_knot_geometry(ft.basis, X, geometry);
    direct.assemble(geometry, X, 2e-3);
    direct.solve(X);
    evaluate_knot_geometry(ft.basis, Y, geometry);
    multigrid.assemble(geometry, Y, 2e-3);
    const SolveReport r = multigrid.solve(Y);
    EXPECT_LE(r.residual, 1e-10);
    EXPECT_GT(r.iterations, 0);
  }
  EXPECT_FALSE(direct.uses_multigrid());
  EXPECT_TRUE(multigrid.uses_multigrid());
  // The steps agree to the solvers' accuracy (measured 1.2e-8 after 6 steps), far below the
  // motion (7.7e-2).
  EXPECT_GT((X - m.positions).cwiseAbs().maxCoeff(), 1e-2);
  EXPECT_LT((X - Y).cwiseAbs().maxCoeff(), 1e-7);
}

/// Where multigrid does not converge (here a step far stiffer than any flow takes: τ/h⁴ ≈ 8e5
/// on a 30 x 30 sheet, where the aggregation's piecewise smooth coarse spaces no longer capture
/// the fourth-order operator) the automatic choice goes on with LU, which fits, and the step is
/// the direct solver's.
TEST(WillmoreFlow, TheAutomaticSolverFallsBackToLuWhereMultigridFails) {
  ControlMesh m = corpus::quad_grid(30, 30, 1.0);
  for (int v = 0; v < m.num_vertices(); ++v) m.positions(v, 2) = 0.2 * std::sin(3 * m.positions(v, 0)) * std::cos(2 * m.positions(v, 1));
  const Topology t = build_topology(m);
  const FlowTopology ft = build_flow_topology(t, 1);
  const WillmorePattern pattern = build_willmore_pattern(t, ft.basis, surface_pieces(t), {});
  ASSERT_GE(3 * pattern.num_blocks, WillmoreStepper::kMultigridFromUnknowns);
  WillmoreStepper automatic(ft.basis, pattern), direct(ft.basis, pattern);
  direct.set_solver(WillmoreSolver::DirectLu);
  std::vector<KnotGeometry> geometry;
  evaluate_knot_geometry(ft.basis, m.positions, geometry);
  Points X = m.positions, Y = m.positions;
  automatic.assemble(geometry, X, 1.0);
  direct.assemble(geometry, Y, 1.0);
  const SolveReport r = automatic.solve(X);
  direct.solve(Y);
  EXPECT_LE(r.residual, 1e-10);
  EXPECT_FALSE(automatic.uses_multigrid());
  EXPECT_GE(automatic.factorizations(), 1);
  EXPECT_LT((X - Y).cwiseAbs().maxCoeff(), 1e-9);
}

/// With LU asked for, a system too large for it is a job error at /mesh naming the cause.
TEST(WillmoreFlow, TheDirectSolverAskedForRefusesASystemTooLargeForIt) {
  const ControlMesh m = corpus::polar_disk(12, 3, 1.0);
  const Topology t = build_topology(m);
  const FlowTopology ft = build_flow_topology(t, 1);
  const WillmorePattern pattern = build_willmore_pattern(t, ft.basis, surface_pieces(t), {});
  StaleLuOptions tiny;
  tiny.max_factor_bytes = 1000;
  WillmoreStepper stepper(ft.basis, pattern, tiny);
  stepper.set_solver(WillmoreSolver::DirectLu);
  std::vector<KnotGeometry> geometry;
  Points X = m.positions;
  X.col(2) = 0.1 * X.col(0).cwiseProduct(X.col(1));
  evaluate_knot_geometry(ft.basis, X, geometry);
  stepper.assemble(geometry, X, 1e-3);
  try {
    stepper.solve(X);
    FAIL() << "the step was solved";
  } catch (const InvalidInputError& e) {
    EXPECT_EQ(e.pointer(), "/mesh");
    EXPECT_NE(std::string(e.what()).find("too large"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(stepper.uses_multigrid());
}

/// A regular quad torus (every vertex valence 4, so no extraordinary points) whose Catmull–Clark
/// limit points lie on the torus of radii R, r: control points fitted through the regular limit
/// stencil (4/9 centre, 1/9 edge, 1/36 diagonal neighbours) by Richardson iteration.
ControlMesh fitted_torus(int around, int across, double R, double r) {
  ControlMesh m;
  const int V = around * across;
  Points target(V, 3);
  auto id = [&](int i, int j) { return ((i + around) % around) * across + (j + across) % across; };
  for (int i = 0; i < around; ++i)
    for (int j = 0; j < across; ++j) {
      const double u = 2 * std::numbers::pi * i / around, v = 2 * std::numbers::pi * j / across;
      target.row(id(i, j)) << (R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v);
      m.faces.push_back(Face::quad(id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)));
    }
  Points X = target;
  for (int iteration = 0; iteration < 400; ++iteration) {
    Points limit(V, 3);
    for (int i = 0; i < around; ++i)
      for (int j = 0; j < across; ++j) {
        Eigen::RowVector3d p = 16.0 * X.row(id(i, j));
        for (int d : {-1, 1}) p += 4.0 * (X.row(id(i + d, j)) + X.row(id(i, j + d)));
        for (int di : {-1, 1})
          for (int dj : {-1, 1}) p += X.row(id(i + di, j + dj));
        limit.row(id(i, j)) = p / 36.0;
      }
    X += target - limit;
  }
  m.positions = X;
  return m;
}

/// Largest control-point speed of one small Willmore step from the fitted torus.
double initial_speed(int around, int across, double R, double r) {
  const ControlMesh m = fitted_torus(around, across, R, r);
  const double tau = 1e-7;
  const FlowResult result = run_flow(build_topology(m), m.positions, willmore(tau, 1));
  EXPECT_EQ(result.stop, StopReason::MaxSteps) << result.message;
  return (result.X - m.positions).rowwise().norm().maxCoeff() / tau;
}

/// The Clifford torus (R/r = √2) is a Willmore surface: ΔH + 2H(H² − K) = 0, the two terms
/// cancelling (neither vanishes), and H varies around the tube. Its discrete velocity must fall
/// to 0 under refinement (the normal part by consistency, the tangential part because the
/// stepper cancels the seed form's ⟨∇n, ∇H⟩ term; without that the control points slid at an
/// O(1) speed: 1.8 and 1.3 on these meshes), while a torus with R/r = 3 keeps its finite
/// velocity (max |ΔH + 2H(H² − K)| = 0.656). A round sphere cannot be meshed without
/// extraordinary vertices, where the limit surface's curvature is not continuous and the
/// pointwise velocity does not vanish; ENGINE.md §6.2 checks on a torus for this reason.
TEST(WillmoreFlow, CliffordTorusIsStationaryUnderRefinement) {
  std::vector<double> clifford, fat;
  for (const auto& [around, across] : std::vector<std::pair<int, int>>{{16, 12}, {32, 24}}) {
    clifford.push_back(initial_speed(around, across, std::sqrt(2.0), 1.0));
    fat.push_back(initial_speed(around, across, 3.0, 1.0));
    std::cout << "torus " << around << "x" << across << ": Clifford speed " << clifford.back() << ", R/r = 3 speed " << fat.back()
              << "\n";
  }
  EXPECT_LT(clifford[1], clifford[0] / 8);  // at least third order in h (measured: 24x)
  EXPECT_LT(clifford[1], 0.05 * fat[1]);
  EXPECT_NEAR(fat[1], 0.656, 0.05);  // the analytic normal speed, max over the torus
}

}  // namespace
}  // namespace subflow
