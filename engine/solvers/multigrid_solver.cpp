#include "engine/solvers/multigrid_solver.h"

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

MultigridSolver::MultigridSolver(MultigridNodes nodes, MultigridSolverOptions options)
    : options_(options), multigrid_(std::move(nodes), options.multigrid), krylov_(options.restart) {}

void MultigridSolver::rebuild(MultigridReport& report) {
  const auto start = Clock::now();
  multigrid_.build(*a_);
  build_seconds_ = seconds_since(start);
  fresh_rate_ = 0;
  stale_ = false;
  ++builds_;
  report.rebuilt = true;
}

bool MultigridSolver::iterate(const Eigen::VectorXd& b, Eigen::VectorXd& x, int max_iterations, MultigridReport& report,
                              double* initial_residual) {
  auto product = [this](const auto& a, const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> out) {
    const int n = a.size();
    if (options_.multigrid.threads > 1)
      multigrid_.run_halves([&](int c) { c == 0 ? a.multiply_rows(0, n / 2, v.data(), out.data()) : a.multiply_rows(n / 2, n, v.data(), out.data()); });
    else
      a.multiply(v.data(), out.data());
  };
  const Gmres::Operator apply = [&](const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> out) {
    product(*a_, v, out);
  };
  // The Krylov space is built with the finest level's float copy of the matrix, which reads
  // about half the bytes; each GMRES cycle starts from (and the tolerance tests) the residual
  // of the double matrix.
  const Gmres::Operator approximate = [&](const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> out) {
    product(multigrid_.fine_matrix(), v, out);
  };
  const Gmres::Operator precondition = [this](const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> out) {
    interruption_.check();  // once per V-cycle: tens of milliseconds on the largest meshes
    multigrid_.apply(v.data(), out.data());
  };
  const Gmres::Result r = krylov_.solve(apply, approximate, precondition, b, x, options_.tolerance, max_iterations);
  report.iterations += r.iterations;
  report.residual = r.residual;
  if (initial_residual) *initial_residual = r.initial_residual;
  return r.converged && x.allFinite();
}

MultigridReport MultigridSolver::solve(const Matrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x) {
  if (copy_.size() == 0) copy_ = BlockMatrix::from_scalar(a, source_);
  else {
    multigrid_.run_halves([&](int c) { copy_.gather(a.valuePtr(), source_, c, 2); });
  }
  return solve(copy_, b, x);
}

MultigridReport MultigridSolver::solve(const BlockMatrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x) {
  MultigridReport report;
  if (x.size() != b.size()) x = Eigen::VectorXd::Zero(b.size());
  if (b.norm() == 0) {
    x.setZero();
    return report;
  }
  a_ = &a;
  if (stale_ || !multigrid_.built()) rebuild(report);
  else multigrid_.refresh_fine(a);

  bool converged = false;
  if (!report.rebuilt && fresh_rate_ > 0) {
    const auto start = Clock::now();
    double initial = 0;
    converged = iterate(b, x, kProbeIterations, report, &initial);
    if (!converged) {
      const double per_iteration = seconds_since(start) / std::max(1, report.iterations);
      const double rate = report.iterations > 0 && report.residual < initial
                              ? std::pow(report.residual / initial, 1.0 / report.iterations)
                              : 1.0;
      const double remaining = std::log(options_.tolerance / report.residual);
      const double kept = rate < 1 ? remaining / std::log(rate) * per_iteration : HUGE_VAL;
      const double fresh = build_seconds_ + remaining / std::log(fresh_rate_) * per_iteration;
      if (kept > fresh || !x.allFinite()) {
        if (!x.allFinite()) x.setZero();
        rebuild(report);
      }
    }
  }
  if (!converged) {
    double initial = 0;
    const int before = report.iterations;
    converged = iterate(b, x, options_.max_iterations, report, &initial);
    if (report.rebuilt && converged && fresh_rate_ == 0 && report.iterations > before)
      fresh_rate_ = std::min(0.95, std::pow(report.residual / initial, 1.0 / (report.iterations - before)));
    if (!converged && !report.rebuilt) {  // kept coarse levels that passed the probe and then stalled
      if (!x.allFinite()) x.setZero();
      rebuild(report);  // and go on from where GMRES stopped (its residual is no worse)
      converged = iterate(b, x, options_.max_iterations, report, &initial);
    }
  }
  if (!converged) {
    char text[112];
    std::snprintf(text, sizeof text, "the multigrid-preconditioned solve did not converge: relative residual %.3g",
                  report.residual);
    throw NumericalError(text);
  }
  return report;
}

}  // namespace subflow
