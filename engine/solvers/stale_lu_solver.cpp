#include "engine/solvers/stale_lu_solver.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/core/errors.h"

namespace subflow {

StaleLuSolver::StaleLuSolver(StaleLuOptions options) : options_(options) {
  krylov_.preconditioner().set(&lu_);
  krylov_.setTolerance(options_.tolerance);
}

bool StaleLuSolver::iterate(const Matrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x, int max_iterations,
                            StaleLuReport& report) {
  krylov_.setMaxIterations(max_iterations);
  krylov_.compute(a);
  x = krylov_.solveWithGuess(b, x);
  report.iterations += static_cast<int>(krylov_.iterations());
  report.residual = krylov_.error();
  return krylov_.info() == Eigen::Success && x.allFinite();
}

double StaleLuSolver::relative_residual(const Matrix& a, const Eigen::VectorXd& b, const Eigen::VectorXd& x) {
  residual_.noalias() = a * x;
  residual_ -= b;
  return residual_.norm() / b.norm();
}

bool StaleLuSolver::factor_and_solve(const Matrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x, StaleLuReport& report) {
  lu_.factorize(a);
  ++factorizations_;
  stale_ = false;
  report.factorized = true;
  lu_.solve(b, x);
  report.residual = relative_residual(a, b, x);
  if (report.residual <= options_.tolerance) return true;
  // Rounding in an ill-conditioned system: polish with the fresh factors, but keep the direct
  // solution if BiCGSTAB does not improve on it (it can break down so close to the answer).
  direct_ = x;
  const double direct_residual = report.residual;
  if (iterate(a, b, x, options_.max_iterations, report)) return true;
  if (!(report.residual < direct_residual) || !x.allFinite()) {
    x = direct_;
    report.residual = direct_residual;
  }
  return report.residual <= kAcceptAfterFactoring;
}

StaleLuReport StaleLuSolver::solve(const Matrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x) {
  StaleLuReport report;
  if (x.size() != b.size()) x = Eigen::VectorXd::Zero(b.size());
  if (b.norm() == 0) {
    x.setZero();
    return report;
  }
  bool converged = false;
  if (stale_ || !lu_.factorized()) {
    converged = factor_and_solve(a, b, x, report);
  } else {
    // Probe the stale factors with a couple of iterations and go on only if, at the rate they
    // show, the rest of the budget reaches the tolerance: otherwise a fresh factorisation is
    // cheaper than iterating on.
    const double start = relative_residual(a, b, x);
    converged = start <= options_.tolerance || iterate(a, b, x, kProbeIterations, report);
    if (!converged && report.residual < start) {
      const double rate = std::pow(report.residual / start, 1.0 / std::max(report.iterations, 1));
      const double needed = std::log(options_.tolerance / report.residual) / std::log(rate);
      if (needed <= options_.max_iterations - kProbeIterations)
        converged = iterate(a, b, x, options_.max_iterations - kProbeIterations, report);
    }
    if (!converged) converged = factor_and_solve(a, b, x, report);
    else if (report.iterations > options_.refactor_after) stale_ = true;
  }
  if (!converged) {
    char text[96];
    std::snprintf(text, sizeof text, "the linear system could not be solved: relative residual %.3g", report.residual);
    throw NumericalError(text);
  }
  return report;
}

}  // namespace subflow
