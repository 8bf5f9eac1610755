// UMFPACK's LU on row-major matrices (factored as the transpose) and the stale-factor solver
// of the Willmore steps, checked against Eigen's SparseLU as an independent direct solver.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SparseLU>
#include <random>
#include <string>

#include "engine/core/errors.h"
#include "engine/solvers/stale_lu_solver.h"
#include "engine/solvers/umfpack_lu.h"

namespace subflow {
namespace {

using Matrix = UmfpackLu::Matrix;

/// A strongly non-symmetric sparse matrix with a dominant diagonal, like a 1-D convection
/// stencil with random long-range couplings (so a transposition mistake shows).
Matrix random_matrix(int n, unsigned seed, double drift = 0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Triplet<double>> entries;
  for (int i = 0; i < n; ++i) {
    entries.emplace_back(i, i, 8 + drift * i / n);
    if (i + 1 < n) entries.emplace_back(i, i + 1, 3.0 + drift);
    if (i > 0) entries.emplace_back(i, i - 1, -1.0);
    entries.emplace_back(i, (i * 7 + 3) % n, u(rng));
  }
  Matrix a(n, n);
  a.setFromTriplets(entries.begin(), entries.end());
  return a;
}

Eigen::VectorXd reference_solve(const Matrix& a, const Eigen::VectorXd& b) {
  Eigen::SparseMatrix<double> column_major = a;
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(column_major);
  return lu.solve(b);
}

TEST(UmfpackLu, SolvesNonSymmetricRowMajorSystemsLikeSparseLu) {
  const Matrix a = random_matrix(400, 1);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(400, -1, 2);
  UmfpackLu lu;
  lu.factorize(a);
  Eigen::VectorXd x;
  lu.solve(b, x);
  EXPECT_LT((x - reference_solve(a, b)).norm() / x.norm(), 1e-12);
  EXPECT_LT((a * x - b).norm() / b.norm(), 1e-13);
  EXPECT_GE(lu.factor_nonzeros(), static_cast<std::size_t>(a.rows()));
}

TEST(UmfpackLu, SingularMatrixIsANumericalError) {
  Matrix a = random_matrix(50, 2);
  for (int k = a.outerIndexPtr()[10]; k < a.outerIndexPtr()[11]; ++k) a.valuePtr()[k] = 0;  // a zero row
  UmfpackLu lu;
  EXPECT_THROW(lu.factorize(a), NumericalError);
}

TEST(UmfpackLu, FactorsEstimatedAboveTheLimitAreRefusedWithTheirSize) {
  const Matrix a = random_matrix(400, 3);
  UmfpackLu unlimited;
  unlimited.factorize(a);
  // The estimate bounds the actual factors (nonzeros of 8-byte values plus their indices).
  const double actual = 8.0 * static_cast<double>(unlimited.factor_nonzeros());
  UmfpackLu limited(actual / 2);
  try {
    limited.factorize(a);
    FAIL() << "a system above the factor limit was factored";
  } catch (const CapacityError& e) {
    EXPECT_NE(std::string(e.what()).find("too large for the direct solver"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("400 unknowns"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(limited.factorized());
}

TEST(StaleLuSolver, DriftingMatricesReuseFactorsAndMeetTheTolerance) {
  StaleLuSolver solver;
  Eigen::VectorXd x;
  const int steps = 20;
  for (int k = 0; k < steps; ++k) {
    const Matrix a = random_matrix(600, 3, 0.01 * k);  // the values drift, the pattern stays
    const Eigen::VectorXd b = Eigen::VectorXd::Constant(600, 1.0 + 0.001 * k);
    const StaleLuReport report = solver.solve(a, b, x);
    EXPECT_LE(report.residual, 1e-10) << "step " << k;
    EXPECT_LT((a * x - b).norm() / b.norm(), 2e-10) << "step " << k;
    EXPECT_LT((x - reference_solve(a, b)).norm() / x.norm(), 1e-9) << "step " << k;
  }
  EXPECT_LT(solver.factorizations(), steps / 2);  // the point of keeping the factors
}

TEST(StaleLuSolver, AMatrixFarFromTheFactorsIsFactoredAfresh) {
  StaleLuSolver solver;
  Eigen::VectorXd x;
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(300);
  solver.solve(random_matrix(300, 4), b, x);
  const Matrix far = random_matrix(300, 5, 40.0);  // other couplings, diagonal ×6
  const StaleLuReport report = solver.solve(far, b, x);
  EXPECT_TRUE(report.factorized);
  EXPECT_EQ(solver.factorizations(), 2);
  EXPECT_LT((far * x - b).norm() / b.norm(), 1e-10);
}

/// Per 3-block rotations about random axes by up to `angle` radians.
std::vector<Eigen::Matrix3d> random_rotations(int blocks, double angle, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Matrix3d> q(blocks);
  for (auto& r : q)
    r = Eigen::AngleAxisd(angle * std::abs(u(rng)), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
  return q;
}

Matrix block_diagonal(const std::vector<Eigen::Matrix3d>& q) {
  std::vector<Eigen::Triplet<double>> entries;
  for (int k = 0; k < static_cast<int>(q.size()); ++k)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) entries.emplace_back(3 * k + r, 3 * k + c, q[k](r, c));
  Matrix m(3 * static_cast<int>(q.size()), 3 * static_cast<int>(q.size()));
  m.setFromTriplets(entries.begin(), entries.end());
  return m;
}

TEST(StaleLuSolver, RotatedFactorsSolveTheRotatedSystemInOneIteration) {
  // Q A Qᵀ has the inverse Q A⁻¹ Qᵀ: the factors of A, applied through Q, are exact for it.
  const int blocks = 100;
  const Matrix a = random_matrix(3 * blocks, 6);
  const std::vector<Eigen::Matrix3d> q = random_rotations(blocks, 0.8, 7);
  const Matrix Q = block_diagonal(q);
  const Matrix rotated = Matrix(Q * a * Matrix(Q.transpose()));
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(3 * blocks, -1, 1);
  StaleLuSolver with, without;
  Eigen::VectorXd x, y;
  with.solve(a, b, x);
  without.solve(a, b, y);
  with.set_rotation(q);
  const StaleLuReport turned = with.solve(rotated, b, x);
  EXPECT_FALSE(turned.factorized);
  EXPECT_EQ(turned.iterations, 1);
  EXPECT_LT((rotated * x - b).norm() / b.norm(), 1e-10);
  EXPECT_LT((x - reference_solve(rotated, b)).norm() / x.norm(), 1e-9);
  const StaleLuReport plain = without.solve(rotated, b, y);  // the same factors without Q
  EXPECT_TRUE(plain.factorized || plain.iterations > 3) << plain.iterations;
}

}  // namespace
}  // namespace subflow
