// Restarted, right-preconditioned GMRES (engine/solvers/gmres.h) against Eigen's SparseLU on
// non-symmetric systems: the tolerance it reports is the true residual of A x = b.

#include <gtest/gtest.h>

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <cmath>
#include <random>

#include "engine/solvers/gmres.h"

namespace subflow {
namespace {

/// A non-normal sparse matrix: a convection stencil with a diagonal varying along the rows and
/// random long-range couplings.
Eigen::SparseMatrix<double> convection_matrix(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Triplet<double>> entries;
  for (int i = 0; i < n; ++i) {
    entries.emplace_back(i, i, 3 + std::cos(6.0 * i / n));
    if (i + 1 < n) entries.emplace_back(i, i + 1, 2.5);
    if (i > 0) entries.emplace_back(i, i - 1, -1.0);
    entries.emplace_back(i, (i * 13 + 5) % n, 0.3 * u(rng));
  }
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(entries.begin(), entries.end());
  return a;
}

Gmres::Operator product(const Eigen::SparseMatrix<double>& a) {
  return [&a](const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> out) { out.noalias() = a * v; };
}

TEST(Gmres, ConvergesAcrossRestartsToTheTrueResidualItReports) {
  const int n = 300;
  const Eigen::SparseMatrix<double> a = convection_matrix(n, 1);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1, 2);
  const Eigen::VectorXd exact = Eigen::SparseLU<Eigen::SparseMatrix<double>>(a).solve(b);
  // Jacobi preconditioner, restart far shorter than the iterations needed.
  const Eigen::VectorXd inverse_diagonal = a.diagonal().cwiseInverse();
  const Gmres::Operator jacobi = [&](const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> out) {
    out = inverse_diagonal.cwiseProduct(v);
  };
  Gmres gmres(10);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  const Gmres::Result r = gmres.solve(product(a), jacobi, b, x, 1e-10, 5000);
  ASSERT_TRUE(r.converged) << r.iterations << " iterations, residual " << r.residual;
  EXPECT_GT(r.iterations, 10);  // it did restart
  EXPECT_NEAR(r.residual, (b - a * x).norm() / b.norm(), 1e-14);
  EXPECT_LE(r.residual, 1e-10);
  EXPECT_LT((x - exact).norm() / exact.norm(), 1e-7);
}

TEST(Gmres, AnExactPreconditionerNeedsOneIterationAndAGoodGuessNone) {
  const int n = 200;
  const Eigen::SparseMatrix<double> a = convection_matrix(n, 2);
  const Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(a);
  const Gmres::Operator exact = [&](const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> out) {
    out = lu.solve(Eigen::VectorXd(v));
  };
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(n);
  Gmres gmres;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  Gmres::Result r = gmres.solve(product(a), exact, b, x, 1e-12, 50);
  ASSERT_TRUE(r.converged);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_DOUBLE_EQ(r.initial_residual, 1.0);  // from x = 0
  r = gmres.solve(product(a), exact, b, x, 1e-12, 50);  // started from the answer
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.initial_residual, r.residual);
}

TEST(Gmres, StopsAtTheIterationBudgetWithoutClaimingConvergence) {
  const int n = 300;
  const Eigen::SparseMatrix<double> a = convection_matrix(n, 3);
  const Gmres::Operator identity = [](const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> out) {
    out = v;
  };
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(n);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  Gmres gmres(5);
  const Gmres::Result r = gmres.solve(product(a), identity, b, x, 1e-12, 7);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 7);
  EXPECT_NEAR(r.residual, (b - a * x).norm() / b.norm(), 1e-14);
  EXPECT_LT(r.residual, 1.0);  // the minimal residual never grows
}

TEST(Gmres, AKrylovSpaceOfAnApproximateMatrixStillMeetsTheToleranceForTheTrueOne) {
  // The space built with A's entries perturbed by up to 1e-4 relative (far more than rounding
  // to float): a cycle that solves the approximation to 1e-12 leaves a true residual near 1e-4,
  // so the solver must go on with further cycles from A's own residual.
  const int n = 300;
  const Eigen::SparseMatrix<double> a = convection_matrix(n, 4);
  Eigen::SparseMatrix<double> approximation = a;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1e-4, 1e-4);
  for (int k = 0; k < approximation.nonZeros(); ++k) approximation.valuePtr()[k] *= 1 + u(rng);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, 1, -2);
  const Eigen::VectorXd exact = Eigen::SparseLU<Eigen::SparseMatrix<double>>(a).solve(b);
  const Eigen::VectorXd inverse_diagonal = a.diagonal().cwiseInverse();
  const Gmres::Operator jacobi = [&](const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> out) {
    out = inverse_diagonal.cwiseProduct(v);
  };
  Gmres gmres(200);  // no restart needed for the approximation alone
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  Gmres::Result r = gmres.solve(product(approximation), jacobi, b, x, 1e-12, 2000);
  ASSERT_TRUE(r.converged);
  const int alone = r.iterations;
  EXPECT_GT((b - a * x).norm() / b.norm(), 1e-9);  // the approximation's solution is not A's

  x.setZero();
  r = gmres.solve(product(a), product(approximation), jacobi, b, x, 1e-12, 2000);
  ASSERT_TRUE(r.converged) << r.iterations << " iterations, residual " << r.residual;
  EXPECT_GT(r.iterations, alone);  // further cycles after the first
  EXPECT_NEAR(r.residual, (b - a * x).norm() / b.norm(), 1e-14);
  EXPECT_LE(r.residual, 1e-12);
  EXPECT_LT((x - exact).norm() / exact.norm(), 1e-9);
}

}  // namespace
}  // namespace subflow
