// The block storage of the Willmore system and the multigrid-preconditioned solver of the
// systems too large for LU, checked against the scalar matrix and UMFPACK's direct solution.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <utility>

#include "engine/fem/knot_geometry.h"
#include "engine/flow/flow_run.h"
#include "engine/flow/pieces.h"
#include "engine/flow/willmore_flow.h"
#include "engine/mesh/build_topology.h"
#include "engine/solvers/block_matrix.h"
#include "engine/solvers/multigrid_solver.h"
#include "engine/solvers/umfpack_lu.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

/// UMFPACK's solution of a x = b, the reference.
Eigen::VectorXd direct_solution(const Eigen::SparseMatrix<double, Eigen::RowMajor>& a, const Eigen::VectorXd& b) {
  UmfpackLu lu;
  lu.factorize(a);
  Eigen::VectorXd x;
  lu.solve(b, x);
  return x;
}

/// A first step's starting guess: the positions, 𝐇 = 0.
Eigen::VectorXd first_step_start(const WillmorePattern& pattern, const Points& X) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(3 * pattern.num_blocks);
  for (int v = 0; v < X.rows(); ++v)
    if (pattern.x_block[v] >= 0) x.segment<3>(3 * pattern.x_block[v]) = X.row(v).transpose();
  return x;
}

/// ‖x − reference‖ / ‖reference‖ over the position blocks and over the 𝐇 blocks.
std::pair<double, double> relative_errors(const MultigridNodes& nodes, const Eigen::VectorXd& x,
                                          const Eigen::VectorXd& reference) {
  double dx = 0, nx = 0, dy = 0, ny = 0;
  for (std::size_t B = 0; B < nodes.block_is_position.size(); ++B) {
    const bool position = nodes.block_is_position[B];
    (position ? dx : dy) += (x - reference).segment<3>(3 * B).squaredNorm();
    (position ? nx : ny) += reference.segment<3>(3 * B).squaredNorm();
  }
  return {std::sqrt(dx / nx), std::sqrt(dy / ny)};
}

/// A bent hybrid sheet and its Willmore system at step size tau (Navier boundary).
struct SheetSystem {
  SheetSystem(int n, double tau)
      : mesh(corpus::hybrid_sheet(n, n)),
        topology(build_topology(mesh)),
        flow(build_flow_topology(topology, 1)),
        pattern(build_willmore_pattern(topology, flow.basis, surface_pieces(topology), {})),
        stepper(flow.basis, pattern) {
    for (int v = 0; v < mesh.num_vertices(); ++v)
      mesh.positions(v, 2) = 0.2 * std::sin(3 * mesh.positions(v, 0)) * std::cos(2 * mesh.positions(v, 1));
    std::vector<KnotGeometry> geometry;
    evaluate_knot_geometry(flow.basis, mesh.positions, geometry);
    stepper.assemble(geometry, mesh.positions, tau);
  }
  MultigridNodes nodes() const { return stepper.multigrid_nodes(); }
  ControlMesh mesh;
  Topology topology;
  FlowTopology flow;
  WillmorePattern pattern;
  WillmoreStepper stepper;
};

TEST(BlockMatrix, HoldsTheWillmoreSystemAndMultipliesLikeTheScalarMatrix) {
  SheetSystem s(10, 1e-3);
  const Eigen::SparseMatrix<double, Eigen::RowMajor>& a = s.stepper.matrix();
  std::vector<int> source;
  BlockMatrix blocks = BlockMatrix::from_scalar(a, source);
  EXPECT_EQ(blocks.size(), s.pattern.num_blocks);
  // One value per mass or stiffness block, nine per coupling block: fewer values than the
  // scalar matrix stores.
  EXPECT_LT(source.size(), static_cast<std::size_t>(a.nonZeros()));
  const Eigen::MatrixXd dense = Eigen::MatrixXd(a);
  EXPECT_LT((Eigen::MatrixXd(blocks.to_scalar()) - dense).cwiseAbs().maxCoeff(), 1e-15 * dense.cwiseAbs().maxCoeff());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd x(a.cols()), y(a.rows());
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = u(rng);
  blocks.multiply(x.data(), y.data());
  const Eigen::VectorXd expected = a * x;
  EXPECT_LT((y - expected).norm(), 1e-14 * expected.norm());
  // New values of the same pattern: each block scaled by its own factor, which keeps the mass
  // and stiffness blocks multiples of I3.
  Eigen::SparseMatrix<double, Eigen::RowMajor> b = a;
  for (int r = 0; r < b.rows(); ++r)
    for (int k = b.outerIndexPtr()[r]; k < b.outerIndexPtr()[r + 1]; ++k)
      b.valuePtr()[k] *= 1.5 + std::sin(7.0 * (r / 3) + 3.0 * (b.innerIndexPtr()[k] / 3));
  blocks.gather(b.valuePtr(), source);
  blocks.multiply(x.data(), y.data());
  const Eigen::VectorXd expected_b = b * x;
  EXPECT_LT((y - expected_b).norm(), 1e-14 * expected_b.norm());
  // Back into scalar form (the direct solver's): every entry, a multiple of I3 into all three
  // diagonal entries, exactly.
  Eigen::SparseMatrix<double, Eigen::RowMajor> back = a;
  std::fill(back.valuePtr(), back.valuePtr() + back.nonZeros(), 0.0);
  blocks.scatter(source, back);
  EXPECT_EQ(Eigen::MatrixXd(back - b).cwiseAbs().maxCoeff(), 0.0);
  // Blocks found in place: the diagonal ones (multiples of I3) and a coupling block.
  for (int r = 0; r < blocks.size(); ++r) {
    const std::ptrdiff_t k = blocks.value_index(r, r);
    ASSERT_GE(k, 0);
    EXPECT_EQ(blocks.values()[k], b.coeff(3 * r, 3 * r));
  }
  const int x0 = s.pattern.x_block[s.mesh.num_vertices() / 2], y0 = s.pattern.y_block_interior[s.mesh.num_vertices() / 2];
  ASSERT_GE(x0, 0);
  const std::ptrdiff_t full = blocks.value_index(x0, y0);
  ASSERT_GE(full, 0);
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) EXPECT_EQ(blocks.values()[full + 3 * c + r], b.coeff(3 * x0 + r, 3 * y0 + c));
}

TEST(BlockMatrix, RejectsBlocksThatAreNeitherDiagonalNorFull) {
  Eigen::SparseMatrix<double, Eigen::RowMajor> a(6, 6);
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < 6; ++i) t.emplace_back(i, i, 1.0);
  t.emplace_back(0, 4, 2.0), t.emplace_back(1, 4, 2.0), t.emplace_back(2, 4, 2.0);  // one column of block (0, 1)
  a.setFromTriplets(t.begin(), t.end());
  std::vector<int> source;
  EXPECT_THROW(BlockMatrix::from_scalar(a, source), std::invalid_argument);
}

TEST(MultigridSolver, SolvesTheWillmoreSystemLikeTheDirectSolver) {
  // A stiff step (τ/h⁴ = 256 on the 40 x 40 sheet), on three levels.
  SheetSystem s(40, 1e-4);
  const Eigen::SparseMatrix<double, Eigen::RowMajor>& a = s.stepper.matrix();
  const Eigen::VectorXd& b = s.stepper.rhs();
  const Eigen::VectorXd direct = direct_solution(a, b);
  MultigridSolverOptions options;
  options.multigrid.coarsest_blocks = 100;
  MultigridSolver solver(s.nodes(), options);
  Eigen::VectorXd x = first_step_start(s.pattern, s.mesh.positions);
  const MultigridReport r = solver.solve(a, b, x);
  const auto [position_error, curvature_error] = relative_errors(s.nodes(), x, direct);

  EXPECT_GE(solver.multigrid().num_levels(), 3);
  EXPECT_LT(solver.multigrid().level_blocks(1), solver.multigrid().level_blocks(0) / 4);
  EXPECT_TRUE(r.rebuilt);
  EXPECT_LE(r.residual, 1e-10);
  // The positions agree with the direct solution to 1e-8 (measured 4.8e-10); 𝐇 to 1e-4
  // (measured 8.4e-6): its rough tangential part is held only by the mass matrix, the system's
  // weakest direction, where a residual of 1e-10 leaves the most error in either solution.
  EXPECT_LT(position_error, 1e-8);
  EXPECT_LT(curvature_error, 1e-4);
  // Multigrid's convergence, about independent of the mesh size (measured here 39 with three
  // smoothing sweeps each way, 35 with two).
  EXPECT_LE(r.iterations, 50);
  // The next solve (the same system, from the solution) keeps the hierarchy.
  const MultigridReport again = solver.solve(a, b, x);
  EXPECT_FALSE(again.rebuilt);
  EXPECT_LE(again.iterations, 1);
}

/// A disk with co-normals on its boundary and on both sides of an inner ring (a sharp feature
/// curve): the ring's vertices are fixed and carry two 𝐇 blocks each, one per side.
ControlMesh disk_with_inner_ring(int around, int rings, double alpha) {
  ControlMesh m = corpus::polar_disk(around, rings, 1.0);
  auto ring = [&](int j) {
    FeatureCurve c;
    c.closed = true;
    for (int i = 0; i < around; ++i) c.vertices.push_back(1 + (j - 1) * around + i);
    return c;
  };
  auto radial = [&](int v) { return Eigen::Vector3d(m.positions(v, 0), m.positions(v, 1), 0).normalized(); };
  FeatureCurve outer = ring(rings), inner = ring(rings / 2);
  for (int v : outer.vertices) outer.conormals.push_back(std::cos(alpha) * radial(v) - std::sin(alpha) * Eigen::Vector3d::UnitZ());
  for (int v : inner.vertices) {
    inner.conormals.push_back(std::cos(alpha) * radial(v) + std::sin(alpha) * Eigen::Vector3d::UnitZ());
    inner.conormals_right.push_back(-std::cos(alpha) * radial(v) + std::sin(alpha) * Eigen::Vector3d::UnitZ());
  }
  m.curves = {outer, inner};
  for (int v = 0; v < m.num_vertices(); ++v) m.positions(v, 2) = 0.1 * m.positions(v, 0) * m.positions(v, 1);
  return m;
}

TEST(MultigridSolver, HandlesCurveSidesOnSeveralLevels) {
  const ControlMesh m = disk_with_inner_ring(32, 12, 0.3);
  const Topology t = build_topology(m);
  const FlowTopology ft = build_flow_topology(t, 1);
  const Pieces pieces = surface_pieces(t);
  const WillmorePattern pattern = build_willmore_pattern(t, ft.basis, pieces, conormal_sides(t, pieces, m.curves, m.positions));
  WillmoreStepper stepper(ft.basis, pattern);
  std::vector<KnotGeometry> geometry;
  evaluate_knot_geometry(ft.basis, m.positions, geometry);
  stepper.assemble(geometry, m.positions, 1e-3);
  const MultigridNodes nodes = stepper.multigrid_nodes();
  std::vector<int> blocks_of(nodes.num_nodes, 0);
  for (int node : nodes.block_node) ++blocks_of[node];
  EXPECT_EQ(*std::max_element(blocks_of.begin(), blocks_of.end()), 2);  // a position and its 𝐇, or two sides
  int two_sides = 0;
  for (std::size_t i = 0; i < pattern.sides.size(); ++i) two_sides += blocks_of[pattern.sides[i].vertex] == 2;
  EXPECT_EQ(two_sides, 2 * 32);  // the inner ring: both sides of each of its 32 vertices

  const Eigen::SparseMatrix<double, Eigen::RowMajor>& a = stepper.matrix();
  const Eigen::VectorXd& b = stepper.rhs();
  const Eigen::VectorXd direct = direct_solution(a, b);
  MultigridSolverOptions options;
  options.multigrid.coarsest_blocks = 60;
  MultigridSolver solver(nodes, options);
  Eigen::VectorXd x = first_step_start(pattern, m.positions);
  const MultigridReport r = solver.solve(a, b, x);
  EXPECT_GE(solver.multigrid().num_levels(), 3);
  EXPECT_LE(r.residual, 1e-10);
  // Slower than on the sheets (measured 104): the disk's cells are stretched, most near its
  // valence-32 centre.
  EXPECT_LE(r.iterations, 200);
  EXPECT_LT(relative_errors(nodes, x, direct).first, 1e-8);
}

TEST(MultigridSolver, TwoThreadsSolveLikeOne) {
  SheetSystem s(40, 1e-4);
  const Eigen::SparseMatrix<double, Eigen::RowMajor>& a = s.stepper.matrix();
  const Eigen::VectorXd& b = s.stepper.rhs();
  MultigridSolverOptions one, two;
  one.multigrid.coarsest_blocks = two.multigrid.coarsest_blocks = 100;
  two.multigrid.threads = 2;
  MultigridSolver serial(s.nodes(), one), parallel(s.nodes(), two);
  Eigen::VectorXd x, y;
  const MultigridReport r1 = serial.solve(a, b, x);
  const MultigridReport r2 = parallel.solve(a, b, y);
  EXPECT_LE(r2.residual, 1e-10);
  // The halves of each sweep are independent, so two threads run a Gauss–Seidel in another
  // order: about as many iterations, and the same solution to the tolerance.
  EXPECT_LE(std::abs(r1.iterations - r2.iterations), 5);
  const auto [position_error, curvature_error] = relative_errors(s.nodes(), y, x);
  EXPECT_LT(position_error, 1e-8);
  EXPECT_LT(curvature_error, 1e-4);
  // No race: the same V-cycle twice gives the same bits.
  BlockMultigrid::Options options = two.multigrid;
  BlockMultigrid multigrid(s.nodes(), options);
  std::vector<int> source;
  const BlockMatrix blocks = BlockMatrix::from_scalar(a, source);
  multigrid.build(blocks);
  Eigen::VectorXd z1(b.size()), z2(b.size());
  multigrid.apply(b.data(), z1.data());
  multigrid.apply(b.data(), z2.data());
  EXPECT_EQ((z1 - z2).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(z1.norm(), 0);
}

}  // namespace
}  // namespace subflow
