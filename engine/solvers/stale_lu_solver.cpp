#include "engine/solvers/stale_lu_solver.h"

#include <algorithm>
#include <cmath>
#include <string>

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

void StaleLuSolver::factor_and_solve(const Matrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x, StaleLuReport& report) {
  lu_.factorize(a);
  ++factorizations_;
  stale_ = false;
  report.factorized = true;
  lu_.solve(b, x);  // exact up to rounding: the iterations after it only check it
}

StaleLuReport StaleLuSolver::solve(const Matrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x) {
  StaleLuReport report;
  if (x.size() != b.size()) x = Eigen::VectorXd::Zero(b.size());
  const double b_norm = b.norm();
  if (b_norm == 0) {
    x.setZero();
    return report;
  }
  if (stale_ || !lu_.factorized()) factor_and_solve(a, b, x, report);
  bool converged = false;
  if (report.factorized) {
    converged = iterate(a, b, x, options_.max_iterations, report);
  } else {
    // Probe the stale factors with a couple of iterations and go on only if, at the rate they
    // show, the rest of the budget reaches the tolerance: otherwise a fresh factorisation is
    // cheaper than iterating on.
    residual_.noalias() = a * x;
    residual_ -= b;
    const double start = residual_.norm() / b_norm;
    converged = start <= options_.tolerance || iterate(a, b, x, kProbeIterations, report);
    if (!converged && report.residual < start) {
      const double rate = std::pow(report.residual / start, 1.0 / std::max(report.iterations, 1));
      const double needed = std::log(options_.tolerance / report.residual) / std::log(rate);
      if (needed <= options_.max_iterations - kProbeIterations)
        converged = iterate(a, b, x, options_.max_iterations - kProbeIterations, report);
    }
    if (!converged) {
      factor_and_solve(a, b, x, report);
      converged = iterate(a, b, x, options_.max_iterations, report);
    }
  }
  if (!converged)
    throw NumericalError("the linear system could not be solved: relative residual " + std::to_string(report.residual));
  if (!report.factorized && report.iterations > options_.refactor_after) stale_ = true;
  return report;
}

}  // namespace subflow
