#pragma once
// Sparse LU of a row-major (CSR) matrix by UMFPACK (SuiteSparse), the multifrontal solver of
// Davis: several times faster than Eigen's SparseLU on the Willmore block systems, and it
// separates the symbolic analysis (done once per sparsity pattern) from the numeric
// factorisation (done when the values have drifted too far, see StaleLuSolver).
//
// CSR of A is CSC of Aᵀ, so UMFPACK factors Aᵀ and solves with its transpose: no copy of the
// matrix is made. The factors are independent of the matrix once made: it may be reassembled
// (same pattern) between factorize() and solve().

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace subflow {

class UmfpackLu {
 public:
  using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor>;

  /// `max_factor_bytes`: patterns whose LU factors UMFPACK's analysis estimates above this are
  /// refused with a CapacityError (the estimate is an upper bound, 2–10× the actual size on the
  /// Willmore systems). A job must fail with a reason rather than drive the process that runs
  /// it out of memory.
  explicit UmfpackLu(double max_factor_bytes = kMaxFactorBytes);
  ~UmfpackLu();
  UmfpackLu(const UmfpackLu&) = delete;
  UmfpackLu& operator=(const UmfpackLu&) = delete;

  /// Symbolic analysis (ordering and elimination tree) of the pattern of `a`.
  void analyze(const Matrix& a);
  /// Numeric factorisation of `a` (same pattern as analysed; analyses on first use).
  /// \throws NumericalError if the matrix is singular or numerically so (rcond < kSingularRcond).
  void factorize(const Matrix& a);
  bool factorized() const { return numeric_ != nullptr; }

  /// x = A⁻¹ b with the last factorisation (no iterative refinement: StaleLuSolver refines).
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const;
  /// The same on raw arrays of the system's size (x and b must not overlap).
  void solve(const double* b, double* x) const;

  /// Default factor limit: 8 GB of estimate, so that the two workers of a 24 GB machine fit
  /// even at the limit. (The Willmore system of a 43k-vertex sheet, 255k unknowns, is estimated at 28 GB.)
  static constexpr double kMaxFactorBytes = 8e9;
  /// Systems with more unknowns than this are ordered by the best of UMFPACK's orderings.
  static constexpr long kCompareOrderingsAbove = 50000;
  /// Factorisations whose reciprocal condition estimate falls below this are refused.
  static constexpr double kSingularRcond = 1e-13;
  /// The reciprocal condition estimate of the last factorisation.
  double rcond() const { return rcond_; }

  /// Nonzeros of L + U of the last factorisation.
  std::size_t factor_nonzeros() const { return factor_nonzeros_; }

 private:
  void free_numeric();
  void free_symbolic();

  // Which matrix's pattern was analysed (identity only: the matrix is never read later).
  const Matrix* matrix_ = nullptr;
  Eigen::Index rows_ = 0, nonzeros_ = 0;
  std::vector<std::int64_t> outer_, inner_;  // the analysed pattern, 64-bit
  void* symbolic_ = nullptr;
  void* numeric_ = nullptr;
  double max_factor_bytes_;
  double control_[20];
  std::size_t factor_nonzeros_ = 0;
  double rcond_ = 0;
};

}  // namespace subflow
