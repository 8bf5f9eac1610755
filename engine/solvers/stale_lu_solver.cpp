#include "engine/solvers/stale_lu_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "engine/core/errors.h"

namespace subflow {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

}  // namespace

StaleLuSolver::StaleLuSolver(StaleLuOptions options) : options_(options), lu_(options.max_factor_bytes) {}

bool StaleLuSolver::iterate(const Matrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x, int max_iterations,
                            StaleLuReport& report, double* initial) {
  const Gmres::Operator apply = [&a](const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> out) {
    out.noalias() = a * v;
  };
  const Gmres::Operator precondition = [this](const Eigen::Ref<const Eigen::VectorXd>& v,
                                              Eigen::Ref<Eigen::VectorXd> out) {
    interruption_.check();  // once per iteration (a triangular solve)
    if (3 * static_cast<Eigen::Index>(rotation_.size()) != v.size()) {  // none (or not for this system)
      lu_.solve(v.data(), out.data());
      return;
    }
    rotated_.resize(v.size());
    for (std::size_t k = 0; k < rotation_.size(); ++k)
      rotated_.segment<3>(3 * k) = rotation_[k].transpose() * v.segment<3>(3 * k);
    lu_.solve(rotated_.data(), out.data());
    for (std::size_t k = 0; k < rotation_.size(); ++k) {
      const Eigen::Vector3d z = out.segment<3>(3 * k);
      out.segment<3>(3 * k) = rotation_[k] * z;
    }
  };
  const Gmres::Result r = krylov_.solve(apply, precondition, b, x, options_.tolerance, max_iterations);
  report.iterations += r.iterations;
  report.residual = r.residual;
  if (initial) *initial = r.initial_residual;
  return r.converged && x.allFinite();
}

double StaleLuSolver::relative_residual(const Matrix& a, const Eigen::VectorXd& b, const Eigen::VectorXd& x) {
  residual_.noalias() = a * x;
  residual_ -= b;
  return residual_.norm() / b.norm();
}

bool StaleLuSolver::factor_and_solve(const Matrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x, StaleLuReport& report) {
  const auto start = Clock::now();
  lu_.factorize(a);
  rotation_.clear();
  factor_seconds_ = seconds_since(start);
  extra_seconds_ = 0;
  ++factorizations_;
  stale_ = false;
  report.factorized = true;
  lu_.solve(b, x);
  report.residual = relative_residual(a, b, x);
  if (report.residual <= options_.tolerance) return true;
  // Rounding in an ill-conditioned system: polish with the fresh factors, but keep the direct
  // solution if the iterations do not improve on it.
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
    // show, the rest of the budget reaches the tolerance in less time than a factorisation.
    const auto start = Clock::now();
    double initial = 0;  // GMRES computes the starting residual anyway
    converged = iterate(a, b, x, kProbeIterations, report, &initial);
    if (!converged && report.residual < initial && report.iterations > 0) {
      const double rate = std::pow(report.residual / initial, 1.0 / report.iterations);
      const double needed = std::log(options_.tolerance / report.residual) / std::log(rate);
      const double per_iteration = seconds_since(start) / report.iterations;
      if (needed <= options_.max_iterations - kProbeIterations && needed * per_iteration < factor_seconds_)
        converged = iterate(a, b, x, options_.max_iterations - kProbeIterations, report);
    }
    if (converged && report.iterations > 1) {
      extra_seconds_ += seconds_since(start) * (report.iterations - 1) / report.iterations;
      if (extra_seconds_ >= factor_seconds_) stale_ = true;
    }
    if (!converged) converged = factor_and_solve(a, b, x, report);
  }
  if (!converged) {
    char text[96];
    std::snprintf(text, sizeof text, "the linear system could not be solved: relative residual %.3g", report.residual);
    throw NumericalError(text);
  }
  return report;
}

}  // namespace subflow
