#include "engine/solvers/gmres.h"

#include <algorithm>
#include <cmath>

namespace subflow {

Gmres::Result Gmres::solve(const Operator& apply, const Operator& approximate, const Operator& precondition,
                           const Eigen::VectorXd& b, Eigen::VectorXd& x, double tolerance, int max_iterations) {
  Result result;
  const Eigen::Index n = b.size();
  const int m = std::max(1, restart_);
  if (basis_.rows() != n || basis_.cols() != m + 1) {
    basis_.resize(n, m + 1);
    directions_.resize(n, m);
    hessenberg_.resize(m + 1, m);
    cosines_.resize(m);
    sines_.resize(m);
    projected_.resize(m + 1);
    residual_.resize(n);
  }
  const double b_norm = b.norm();
  if (b_norm == 0) {
    x.setZero();
    result.converged = true;
    return result;
  }
  const double target = tolerance * b_norm;
  while (true) {
    apply(x, residual_);
    residual_ = b - residual_;
    const double beta = residual_.norm();
    result.residual = beta / b_norm;
    if (result.iterations == 0) result.initial_residual = result.residual;
    if (!std::isfinite(beta)) return result;
    if (beta <= target) {
      result.converged = true;
      return result;
    }
    if (result.iterations >= max_iterations) return result;
    basis_.col(0) = residual_ / beta;
    projected_.setZero();
    projected_(0) = beta;
    int k = 0;  // columns of this cycle
    while (k < m && result.iterations < max_iterations) {
      precondition(basis_.col(k), directions_.col(k));
      ++result.iterations;
      approximate(directions_.col(k), basis_.col(k + 1));
      for (int i = 0; i <= k; ++i) {  // modified Gram–Schmidt
        hessenberg_(i, k) = basis_.col(i).dot(basis_.col(k + 1));
        basis_.col(k + 1) -= hessenberg_(i, k) * basis_.col(i);
      }
      const double h = basis_.col(k + 1).norm();
      hessenberg_(k + 1, k) = h;
      for (int i = 0; i < k; ++i) {  // the rotations so far, on the new column
        const double u = hessenberg_(i, k), v = hessenberg_(i + 1, k);
        hessenberg_(i, k) = cosines_(i) * u + sines_(i) * v;
        hessenberg_(i + 1, k) = -sines_(i) * u + cosines_(i) * v;
      }
      const double r = std::hypot(hessenberg_(k, k), h);  // the rotation that zeroes h
      cosines_(k) = r == 0 ? 1 : hessenberg_(k, k) / r;
      sines_(k) = r == 0 ? 0 : h / r;
      hessenberg_(k, k) = r;
      hessenberg_(k + 1, k) = 0;
      projected_(k + 1) = -sines_(k) * projected_(k);
      projected_(k) *= cosines_(k);
      ++k;
      // |projected_(k)| is the residual norm of the best x in the space so far.
      if (!(std::abs(projected_(k)) > target) || h == 0) break;
      basis_.col(k) /= h;
    }
    // x += Z y with H y = projected (upper triangular k × k).
    coefficients_ = hessenberg_.topLeftCorner(k, k).triangularView<Eigen::Upper>().solve(projected_.head(k));
    x.noalias() += directions_.leftCols(k) * coefficients_;
  }
}

}  // namespace subflow
