#pragma once
// Solves a sequence of sparse systems A_k x = b_k whose matrices drift slowly (one per time
// step of a flow) with one LU factorisation kept across many of them: a Krylov method preconditioned
// by the stale factors (GMRES, one triangular solve per iteration), started from the caller's guess. While A_k is close to the factored
// matrix, the preconditioned operator is close to the identity and a step costs one or two
// iterations (a few matrix-vector products and triangular solves) instead of a factorisation.
//
// When to factor afresh is a cost decision (ski rental): the solver times its factorisations
// and its iterations. A solve whose first iterations predict more iteration time than a
// factorisation costs, or that does not converge, factors its matrix at once; and once the
// iterations beyond the first of all solves since the last factorisation have cost as much as
// it did, the next solve factors. So a run never pays more than about twice the better of
// "always factor" and "never factor", on meshes where a factorisation costs 30 triangular
// solves as on those where it costs 300. The result is the solution of the current system to
// `tolerance` either way: only the cost depends on how stale the factors are.

#include <Eigen/Core>
#include <vector>

#include "engine/core/interruption.h"
#include "engine/solvers/gmres.h"
#include "engine/solvers/umfpack_lu.h"

namespace subflow {

struct StaleLuOptions {
  double tolerance = 1e-10;  // ‖b − A x‖ ≤ tolerance ‖b‖
  int max_iterations = 40;   // GMRES iterations with stale factors before factoring afresh
  double max_factor_bytes = UmfpackLu::kMaxFactorBytes;  // see UmfpackLu
};

struct StaleLuReport {
  int iterations = 0;       // preconditioned GMRES iterations (one triangular solve each)
  bool factorized = false;  // a fresh factorisation was made in this solve
  double residual = 0;      // ‖b − A x‖ / ‖b‖ on return
};

class StaleLuSolver {
 public:
  using Matrix = UmfpackLu::Matrix;
  explicit StaleLuSolver(StaleLuOptions options = {});

  /// Solves a x = b, starting from x (zeros if its size is wrong).
  /// \throws NumericalError if the matrix is singular or even fresh factors do not reach
  ///         the tolerance.
  StaleLuReport solve(const Matrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x);

  int factorizations() const { return factorizations_; }
  /// From now on every iteration checks `interruption` (InterruptedError when it fires); a
  /// factorisation itself runs to its end.
  void set_interruption(const Interruption& interruption) { interruption_ = interruption; }

  /// Per 3-block rotations Q (one 3x3 per block of three unknowns, or empty): the stale factors
  /// precondition as Q LU⁻¹ Qᵀ, for systems whose blocks have turned by Q since they were
  /// factored. Cleared by every factorisation (report.factorized tells the caller).
  void set_rotation(const std::vector<Eigen::Matrix3d>& rotation) { rotation_.assign(rotation.begin(), rotation.end()); }
  std::size_t factor_nonzeros() const { return lu_.factor_nonzeros(); }

 private:
  static constexpr int kProbeIterations = 2;
  static constexpr double kAcceptAfterFactoring = 1e-6;
  /// One preconditioned GMRES run from x; true if it reached the tolerance. `initial`, if
  /// given, receives the relative residual of the starting x.
  bool iterate(const Matrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x, int max_iterations, StaleLuReport& report,
               double* initial = nullptr);
  /// Fresh factors of a and the direct solution, polished if rounding left it above the
  /// tolerance; true if it is acceptable.
  bool factor_and_solve(const Matrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x, StaleLuReport& report);
  double relative_residual(const Matrix& a, const Eigen::VectorXd& b, const Eigen::VectorXd& x);

  StaleLuOptions options_;
  UmfpackLu lu_;
  bool stale_ = true;
  int factorizations_ = 0;
  double factor_seconds_ = 0;  // the last factorisation took this long
  double extra_seconds_ = 0;   // iterations beyond the first per solve since then took this long
  Gmres krylov_;
  std::vector<Eigen::Matrix3d> rotation_;
  Eigen::VectorXd rotated_;
  Eigen::VectorXd residual_, direct_;
  Interruption interruption_;
};

}  // namespace subflow
