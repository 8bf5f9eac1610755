#pragma once
// Willmore flow by subdivision finite elements (seed eqs. (1)–(2), ENGINE.md §6.2), the mixed
// form with the mean-curvature vector 𝐇 = H n as a second unknown:
//   (W1) ∫ x_t φ dA − ∫ [nᵀ(∇φ ⊙ ∇𝐇)] n dA + ∫ 2(H² − K) φ (nᵀ𝐇) n dA = 0   φ interior
//   (W2) ∫ 𝐇 ψ dA + ½ ∫ (∇x)ᵀ∇ψ dA − ½ ∫_∂S n_c ψ ds = 0                    ψ ∈ A
// semi-implicit in time (geometry frozen at step k, the nonlinear term linearised as
// 2(H_k² − K_k) n_k n_kᵀ 𝐇^{k+1}), giving one non-symmetric block system per step
//   [ M_II ⊗ I3      τ (C − B − D)_IA ] [X]   [ (M_II ⊗ I3) X^k            ]
//   [ ½ L_AI ⊗ I3    M_AA ⊗ I3        ] [Y] = [ ½ b_A − ½ (L_AB ⊗ I3) X_B   ]
// with B_ij = ∫⟨∇φ_i,∇φ_j⟩ n nᵀ dA, C_ij = ∫ 2(H² − K) φ_i φ_j n nᵀ dA and D below.
//
// Correction to the seed's (W1) (ENGINE.md §6.2 follows it): tested with the vector functions
// φ e_i, its term ∫ [nᵀ(∇φ ⊙ ∇𝐇)] n integrates by parts to −∫ φ (ΔH n + ⟨∇n, ∇H⟩), so the
// flow it discretises is x_t = −(ΔH + 2H(H² − K)) n − ⟨∇n, ∇H⟩: the Willmore velocity plus a
// tangential one wherever H varies. That tangential part only reparametrises the surface in
// the continuum, but it slides control points (the drift of closed surfaces in ENGINE.md §11,
// and an O(1) control-point velocity on the Clifford torus, a Willmore surface). The stepper
// adds D_ij = ∫ φ_i ⟨∇n, ∇φ_j⟩ nᵀ dA to the coupling, which cancels it: the velocity is
// normal and the Clifford torus's discrete velocity falls as O(h⁴) (tests).
//
// A = the interior vertices plus the curve vertices (per piece) with a prescribed co-normal; on
// curve sides without one 𝐇 = 0 (the Navier condition of ENGINE.md §6.2, not the literal zero
// co-normal). The element matrices are computed in willmore_element.h.
//
// Small systems are solved by UMFPACK's sparse LU, the factors kept across steps and refined
// against each new matrix (StaleLuSolver, GMRES): the system drifts slowly with the geometry,
// so most steps cost a few triangular solves. The kept factors are applied through per-vertex rotations from the
// normals they were made with to the current ones, which keeps them useful while the surface
// bends (on the Fig. 6 benchmark: 2 factorisations in 20 steps instead of 7). (The seed uses
// plain GMRES; incomplete-LU preconditioned BiCGSTAB and GMRES stalled or needed 50–100
// iterations on this indefinite system beyond small meshes. Treating D explicitly, with 𝐇 of
// the last step, saves a third of the assembly but is unstable: tangential control-point
// motion feeds back into the discrete H at a rate of order τ/h⁴.) Systems from a few thousand
// unknowns on, and any whose LU factors would exceed the solver's memory limit (the seed's
// 43k-vertex sheet of twice Fig. 7's patches: 13 GB), are solved by multigrid-preconditioned GMRES instead
// (multigrid_solver.h), faster from about 4000 unknowns on.

#include <Eigen/SparseCore>
#include <memory>
#include <utility>
#include <vector>

#include "engine/core/interruption.h"
#include "engine/fem/basis_table.h"
#include "engine/fem/element_bands.h"
#include "engine/fem/knot_geometry.h"
#include "engine/flow/mean_curvature_flow.h"
#include "engine/flow/pieces.h"
#include "engine/flow/willmore_element.h"
#include "engine/solvers/multigrid_solver.h"
#include "engine/solvers/stale_lu_solver.h"

namespace subflow {

/// Unknown blocks, the 3x3-block pattern and the scatter map. Depends on the topology and on
/// which curve sides carry co-normals.
struct WillmorePattern {
  int num_blocks = 0;  // 3 scalar unknowns each
  std::vector<int> x_block;  // per vertex: block of its position unknown, or -1 (fixed)
  std::vector<int> y_block_interior;  // per vertex: block of its 𝐇 unknown if interior, else -1
  std::vector<ConormalSide> sides;    // curve sides with co-normals: their 𝐇 blocks follow
  std::vector<int> side_block;        // per side
  Pieces pieces;
  /// Full 3x3 blocks for the coupling (position rows, 𝐇 columns), diagonals alone for the mass
  /// and stiffness blocks; the three scalar rows of a block row have the same length.
  Eigen::SparseMatrix<double, Eigen::RowMajor> matrix;
  /// The same pattern as a block matrix (one value per mass or stiffness block), which the
  /// steps assemble into; `block_source` maps it to `matrix` (BlockMatrix::from_scalar).
  BlockMatrix blocks;
  std::vector<int> block_source;
  std::vector<int> y_of_support;      // parallel to BasisTable::support: 𝐇 block of (a, piece of e), or -1
  /// Per element: for each (a, b) of its support, where its 4 blocks (XX, XY, YX, YY) start
  /// among the values of `blocks`, or -1.
  std::vector<std::size_t> scatter_first;
  std::vector<int> scatter;
  std::vector<std::pair<int, int>> edges;  // the control mesh's edges (the multigrid's aggregation graph)
  std::vector<int> block_piece;            // per block: the piece of its vertex or side
};

WillmorePattern build_willmore_pattern(const Topology& t, const BasisTable& table, Pieces pieces,
                                       std::vector<ConormalSide> sides);

/// The linear solver of the Willmore steps. Automatic: multigrid from kMultigridFromUnknowns
/// unknowns, LU below; multigrid if LU's factors would exceed its memory limit, LU if
/// multigrid does not converge.
enum class WillmoreSolver { Automatic, DirectLu, Multigrid };

class WillmoreStepper {
 public:
  /// Measured on bent hybrid sheets, τ = 1e-4, per step after the first two: LU is faster at
  /// 2.2k unknowns (15 against 27 ms), multigrid from 5k (28 against 55 ms; 74 against 278 ms
  /// at 11.6k; 71 against 96 ms on the seed's Fig. 1 sheet, 151 against 313 ms on the earlier square Fig. 6 sheet;
  /// the multigrid has since become faster still).
  static constexpr int kMultigridFromUnknowns = 4000;

  WillmoreStepper(const BasisTable& table, const WillmorePattern& pattern, StaleLuOptions solver = {});

  /// Assembles on `threads` threads from now on, in element bands (element_bands.h); the
  /// result is the same to rounding. A multigrid solve (below) uses two of them if given.
  void set_threads(int threads);
  /// From now on assembly and solve check `interruption` (per few elements, before each
  /// solver phase) and throw InterruptedError when it fires.
  void set_interruption(const Interruption& interruption) {
    interruption_ = interruption;
    solver_.set_interruption(interruption);
    if (multigrid_) multigrid_->set_interruption(interruption);
  }
  void assemble(const std::vector<KnotGeometry>& geometry, const Points& X, double tau);
  /// Solves and writes the moving vertices into X.
  /// \throws NumericalError if the system cannot be solved to the tolerance.
  SolveReport solve(Points& X);

  /// The assembled block system (for benchmarks and tests of the solver), in scalar form.
  const Eigen::SparseMatrix<double, Eigen::RowMajor>& matrix() const {
    update_scalar_form();
    return A_;
  }
  const Eigen::VectorXd& rhs() const { return rhs_; }
  /// Fresh LU factorisations so far (the other steps refined stale factors).
  int factorizations() const { return solver_.factorizations(); }
  /// The multigrid's nodes: each control vertex with its position block and 𝐇 blocks (one per
  /// curve side with co-normals), joined by the control mesh's edges.
  MultigridNodes multigrid_nodes() const;
  /// Before the first solve: the multigrid's options (its threads follow set_threads()).
  void set_multigrid_options(const MultigridSolverOptions& options) { multigrid_options_ = options; }
  /// Before the first solve: which solver to use (default Automatic).
  void set_solver(WillmoreSolver choice) { solver_choice_ = choice; }
  /// True once the steps are solved by multigrid.
  bool uses_multigrid() const { return multigrid_ != nullptr; }
  /// Multigrid hierarchies built so far (the other steps kept the coarse levels).
  int multigrid_builds() const { return multigrid_ ? multigrid_->builds() : 0; }

 private:
  /// Adds the elements' shares into system_, rhs_ and normal_.
  void assemble_elements(const std::vector<int>& elements, const std::vector<KnotGeometry>& geometry, const Points& X,
                         double tau, WillmoreElementMatrices& element);

  const BasisTable& table_;
  /// Adds shift_ to every diagonal entry of system_ (computing the entries and shift_ on first use).
  void add_diagonal_shift();
  void start_multigrid();
  SolveReport solve_by_multigrid(Points& X);
  SolveReport solve_by_lu(Points& X);
  /// A_ from system_, A_ first made (the pattern's copy) on first use: a multigrid run never
  /// needs it (255k unknowns: 240 MB).
  void update_scalar_form() const;
  /// Copies the solution's positions into X. \throws NumericalError if it is not finite.
  void write_positions(Points& X) const;
  static constexpr double kSingularShift = 1e-10;  // relative to the largest diagonal entry

  const WillmorePattern& pattern_;
  BlockMatrix system_;  // assembled here; the multigrid solves it as it is
  mutable Eigen::SparseMatrix<double, Eigen::RowMajor> A_;  // its scalar form, for LU (and matrix()), made on first use
  bool shifted_ = false;
  double shift_ = 0;
  std::vector<std::size_t> diagonal_;  // value indices of system_'s diagonal blocks (multiples of I3)
  Eigen::VectorXd rhs_, solution_, previous_, older_, guess_;  // the last three solutions give the next guess
  StaleLuSolver solver_;
  std::unique_ptr<MultigridSolver> multigrid_;  // instead of solver_ once LU's factors do not fit
  int threads_ = 1;
  MultigridSolverOptions multigrid_options_;
  WillmoreSolver solver_choice_ = WillmoreSolver::Automatic;
  bool lu_refused_ = false;        // LU's factors did not fit
  bool multigrid_failed_ = false;  // multigrid did not converge: LU instead
  ElementBands bands_;                            // one band per thread
  std::vector<WillmoreElementMatrices> element_;  // one per thread
  std::vector<int> block_vertex_;  // the control vertex of each block of unknowns
  // Per control vertex: Σ φ_v n dA over the knots (the limit normal near v), now and at the
  // last factorisation; per block the rotation between them (see solve()).
  std::vector<Eigen::Vector3d> normal_, factored_normal_;
  std::vector<Eigen::Matrix3d> rotation_;
  Interruption interruption_;
};

}  // namespace subflow
