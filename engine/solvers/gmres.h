#pragma once
// Restarted GMRES with right preconditioning, in the flexible form that keeps the
// preconditioned directions (Saad, "Iterative Methods for Sparse Linear Systems", 2nd ed.,
// Alg. 9.5 FGMRES): one preconditioner application per iteration and none to form the
// solution, and the residual it minimises and tests is that of A x = b itself, not of a
// preconditioned system. Arnoldi by modified Gram–Schmidt, the least-squares problem by Givens
// rotations. The workspace is kept between solves of equal size.

#include <Eigen/Core>
#include <functional>

namespace subflow {

class Gmres {
 public:
  /// out = A v, or out ≈ A⁻¹ v (the preconditioner).
  using Operator = std::function<void(const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> out)>;

  struct Result {
    int iterations = 0;           // preconditioner applications
    double initial_residual = 0;  // ‖b − A x‖ / ‖b‖ at the starting guess
    double residual = 0;          // ‖b − A x‖ / ‖b‖, computed afresh at the end
    bool converged = false;
  };

  explicit Gmres(int restart = 30) : restart_(restart) {}

  /// Improves x (the starting guess, of b's size) until ‖b − A x‖ ≤ tolerance ‖b‖ or
  /// max_iterations preconditioner applications.
  Result solve(const Operator& apply, const Operator& precondition, const Eigen::VectorXd& b, Eigen::VectorXd& x,
               double tolerance, int max_iterations) {
    return solve(apply, apply, precondition, b, x, tolerance, max_iterations);
  }
  /// The same, with the Krylov space built by `approximate`, a cheaper approximation of A
  /// (rounded values, say), while every cycle starts from, and the tolerance tests, the
  /// residual of `apply` itself: a cycle that met the tolerance for the approximation but not
  /// for A is followed by another.
  Result solve(const Operator& apply, const Operator& approximate, const Operator& precondition, const Eigen::VectorXd& b,
               Eigen::VectorXd& x, double tolerance, int max_iterations);

 private:
  int restart_;
  Eigen::MatrixXd basis_, directions_, hessenberg_;  // V (n × m+1), Z = M⁻¹V (n × m), H
  Eigen::VectorXd cosines_, sines_, projected_, residual_, coefficients_;
};

}  // namespace subflow
