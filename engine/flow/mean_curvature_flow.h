#pragma once
// Mean curvature flow by subdivision finite elements (seed eqs. (3)–(4), ENGINE.md §6.1):
// semi-implicit (Dziuk) steps
//   (M_II + τ L_II) X_I^{k+1} = M_II X_I^k − τ L_IB X_B,
// M the mass and L the stiffness (Laplace–Beltrami) matrix of the basis functions on the
// surface of step k, I the moving (interior) control vertices, B the fixed ones (on sharp
// curves, corners). The matrix is symmetric positive definite. It is solved by conjugate
// gradients with a Jacobi preconditioner, warm-started from X^k (the step changes X little, and
// M + τL is mass-dominated for the useful τ, so a few dozen iterations reach 1e-10); should CG
// not converge, a sparse LDLᵀ factorisation (ordering analysed once) takes over. The pattern and
// the scatter map are computed once per topology.

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <vector>

#include "engine/core/interruption.h"
#include "engine/fem/basis_table.h"
#include "engine/fem/element_bands.h"
#include "engine/fem/knot_geometry.h"
#include "engine/mesh/topology.h"

namespace subflow {

/// The unknowns, the pattern of M_II + τ L_II and where each element's entries go (topology only).
struct McfPattern {
  std::vector<int> unknown;  // per control vertex: its unknown index, or -1 if fixed
  int num_unknowns = 0;
  Eigen::SparseMatrix<double> matrix;  // column-major, full symmetric pattern, values zero
  /// Per element, support_size² slots into matrix.valuePtr() (row-major (a, b)), -1 unless both
  /// a and b are unknowns.
  std::vector<std::size_t> scatter_first;
  std::vector<int> scatter;

  std::size_t bytes() const;
};

/// Vertices that move: interior, untagged (ENGINE.md §1: vertices on sharp edges, darts and
/// corners are fixed data of the problem).
std::vector<char> moving_vertices(const Topology& t);

McfPattern build_mcf_pattern(const Topology& t, const BasisTable& table);

struct SolveReport {
  int iterations = 0;   // CG iterations (max over the coordinates); 1 for a direct solve
  double residual = 0;  // ‖A x − b‖ / ‖b‖ (max over the three coordinates)
};

/// One semi-implicit step at a time; holds the values, the right-hand side and the factorisation
/// so that a step allocates nothing after the first.
class McfStepper {
 public:
  McfStepper(const BasisTable& table, const McfPattern& pattern);

  /// Assembles the system on the surface given by `geometry` (evaluated at X) into the matrix.
  void assemble(const std::vector<KnotGeometry>& geometry, const Points& X, double tau);
  /// Assembles on `threads` threads from now on, in element bands (element_bands.h); the
  /// result is the same to rounding.
  void set_threads(int threads);
  /// From now on assembly and solve check `interruption` (per few elements, per coordinate
  /// solved) and throw InterruptedError when it fires.
  void set_interruption(const Interruption& interruption) { interruption_ = interruption; }
  /// Solves it and writes the new positions of the moving vertices into X.
  /// Throws NumericalError if the factorisation fails or the solution is not finite.
  SolveReport solve(Points& X);

 private:
  const BasisTable& table_;
  const McfPattern& pattern_;
  Eigen::SparseMatrix<double> A_;
  Eigen::MatrixXd rhs_, solution_;
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> direct_;
  bool analysed_ = false;
  struct ElementBuffers {
    std::vector<double> mass, stiffness, gs, gt;
  };
  void assemble_elements(const std::vector<int>& elements, const std::vector<KnotGeometry>& geometry, const Points& X,
                         double tau, ElementBuffers& buffers);
  ElementBands bands_;                  // one band per thread
  std::vector<ElementBuffers> buffers_;  // one per thread
  Interruption interruption_;
};

}  // namespace subflow
