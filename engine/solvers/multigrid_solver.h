#pragma once
// Solves the sequence of Willmore block systems of a flow (one per step, the pattern fixed, the
// values drifting) by GMRES preconditioned with one V-cycle of aggregation multigrid
// (block_multigrid.h).
//
// The finest level follows every new matrix (its node blocks are re-inverted); the coarse
// levels are kept across steps while they serve. A solve with kept coarse levels first probes
// a few iterations: if, at the rate they show, finishing would cost more than rebuilding the
// hierarchy and finishing at the rate a fresh one showed, it rebuilds and goes on from there.
// The kept levels are corrected through the normals' rotations since the build
// (set_rotation): without that, one-step-old coarse levels needed 100–185 iterations instead
// of 28 in the first steps of the 43k-vertex benchmark sheet (twice Fig. 7's patches); with it,
// no step of the benchmark rebuilds.
// GMRES builds its space with the finest level's float copy of the matrix (half the bytes
// of the double one) and tests the tolerance on the double residual at each cycle's start:
// on that sheet the iterations per step went only from 21.2 to 21.4.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <vector>

#include "engine/core/interruption.h"
#include "engine/solvers/block_matrix.h"
#include "engine/solvers/block_multigrid.h"
#include "engine/solvers/gmres.h"

namespace subflow {

struct MultigridSolverOptions {
  double tolerance = 1e-10;  // ‖b − A x‖ ≤ tolerance ‖b‖
  int max_iterations = 300;  // GMRES iterations before the coarse levels are rebuilt (or, fresh, it fails)
  int restart = 40;
  BlockMultigrid::Options multigrid;  // its `threads` also splits GMRES's products
};

struct MultigridReport {
  int iterations = 0;    // preconditioned GMRES iterations (one V-cycle each)
  bool rebuilt = false;  // the coarse levels were built afresh in this solve
  double residual = 0;   // ‖b − A x‖ / ‖b‖ on return
};

class MultigridSolver {
 public:
  using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor>;

  explicit MultigridSolver(MultigridNodes nodes, MultigridSolverOptions options = {});
  /// From now on every iteration checks `interruption` (InterruptedError when it fires).
  void set_interruption(const Interruption& interruption) { interruption_ = interruption; }

  /// Solves a x = b, starting from x (zeros if its size is wrong). `a` keeps one pattern across
  /// calls.
  /// \throws NumericalError if the iterations do not reach the tolerance even with a fresh
  ///         hierarchy, or a node block or the coarsest matrix is singular.
  MultigridReport solve(const BlockMatrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x);
  /// The same for the scalar form of such a matrix (BlockMatrix::from_scalar), copied into
  /// block form at each call.
  MultigridReport solve(const Matrix& a, const Eigen::VectorXd& b, Eigen::VectorXd& x);
  /// Per block, the rotation since the hierarchy was last built (BlockMultigrid::set_rotation);
  /// cleared by a rebuild (report.rebuilt tells the caller).
  void set_rotation(const std::vector<Eigen::Matrix3d>& rotation) {
    if (multigrid_.built()) multigrid_.set_rotation(rotation);
  }
  /// The next solve builds the hierarchy afresh (after the caller changed the matrix itself).
  void invalidate() { stale_ = true; }
  int builds() const { return builds_; }
  const BlockMultigrid& multigrid() const { return multigrid_; }

 private:
  Interruption interruption_;
  /// GMRES from x for at most max_iterations; true if it reached the tolerance.
  bool iterate(const Eigen::VectorXd& b, Eigen::VectorXd& x, int max_iterations, MultigridReport& report,
               double* initial_residual = nullptr);
  void rebuild(MultigridReport& report);
  static constexpr int kProbeIterations = 4;

  MultigridSolverOptions options_;
  const BlockMatrix* a_ = nullptr;  // the matrix of the solve under way
  BlockMatrix copy_;                // a scalar matrix's, in block form
  std::vector<int> source_;         // copy_'s values in the scalar matrix
  BlockMultigrid multigrid_;
  Gmres krylov_;
  bool stale_ = true;
  int builds_ = 0;
  double build_seconds_ = 0;
  double fresh_rate_ = 0;  // residual reduction per iteration in the first solve after a build (0: none yet)
};

}  // namespace subflow
