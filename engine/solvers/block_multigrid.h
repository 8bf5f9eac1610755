#pragma once
// Aggregation multigrid for the Willmore block system (one V-cycle as the preconditioner of
// GMRES, multigrid_solver.h): the solver of the larger systems, and of those whose LU factors
// no longer fit (on a 43k-vertex sheet, twice the seed's Fig. 7, they take 13 GB and 4 minutes).
//
// Unknowns are grouped by node (a control vertex: its position block and its 𝐇 blocks).
// - Coarsening: nodes are aggregated greedily over the mesh edges (a free node whose
//   neighbours are all free takes them), and a coarse node carries one position and one 𝐇
//   block per aggregate and piece of the surface. The prolongation is the aggregates'
//   indicator smoothed by one damped Jacobi step of the mesh graph's Laplacian, the same
//   weights for all six unknowns of a node: smooth fields on the surface are interpolated by
//   smooth fields.
// - Coarse matrices are Galerkin products PᵀAP, in the fine matrix's shape (block_matrix.h),
//   in float: they only precondition.
// - Smoothing: symmetric Gauss–Seidel over nodes, each node's whole block solved exactly.
//   Pointwise smoothing of a position unknown alone cannot work: in the stiff regime a
//   position and the curvature at the same vertex are coupled much more strongly than either
//   is to itself. On two threads the nodes are cut in two halves, and the nodes of the second
//   half coupled to the first (a separator) are relaxed after the two halves, which are then
//   independent: the same Gauss–Seidel, in another order.
// - The coarsest level is factored by UMFPACK.
// Measured on the seed sizes (τ = 1e-4, from the positions and 𝐇 = 0 to 1e-10): GMRES needs
// 19–23, 32–35 and 32 iterations on Fig. 1, 6 and 7, about independent of the mesh size. Very
// stiff steps (τ/h⁴ above about 1e5, h the shortest control edge) converge slowly or not at
// all: the coarse spaces, piecewise smooth, then miss the fourth-order operator's smooth modes.

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "engine/core/thread_team.h"
#include "engine/solvers/block_matrix.h"
#include "engine/solvers/umfpack_lu.h"

namespace subflow {

/// How the blocks of the fine system group into nodes, and which nodes neighbour each other.
struct MultigridNodes {
  int num_nodes = 0;
  std::vector<int> block_node;                // per block: its node
  std::vector<char> block_is_position;        // per block: a position block (else a 𝐇 block)
  /// Per block (or empty: all one): blocks of different groups never share a coarse block
  /// (the pieces of a surface cut by sharp curves, whose 𝐇 is discontinuous across them).
  std::vector<int> block_group;
  std::vector<std::pair<int, int>> edges;     // node pairs (the control mesh's edges)
};

class BlockMultigrid {
 public:
  struct Options {
    // Gauss–Seidel sweeps before and after the coarse correction. 3 rather than 2: the fine
    // sweeps a step needs grow a little (43k-vertex sheet: 94 instead of 86), but the iterations
    // fall (15.6 instead of 21.4), and with them GMRES's own products and orthogonalisation:
    // solve 0.67–0.79 against 0.76–0.83 s per step; 4 is slower again (12.6 iterations, 101 sweeps).
    int smoothing_steps = 3;
    // Coarsening stops at a level of at most max(coarsest_blocks_floor, finest / 30) blocks,
    // and at most coarsest_blocks; that level is factored directly. Its triangular solves, once
    // per cycle, should cost little against a fine sweep: on the Fig. 1 sheet (6720 blocks) a
    // coarsest level of 1138 blocks took 8% of the step, and stopping at 190 made the solve
    // 10% faster at the same iterations. On Fig. 7 (46k blocks) the coarsest of 800 blocks
    // is cheap, and one more level costs iterations (17.8 instead of 16.4 per step).
    int coarsest_blocks = 1500;
    int coarsest_blocks_floor = 250;
    int max_levels = 12;
    int threads = 1;              // 1 or 2: sweeps and products split in two decoupled halves
  };

  explicit BlockMultigrid(MultigridNodes nodes) : BlockMultigrid(std::move(nodes), Options{}) {}
  BlockMultigrid(MultigridNodes nodes, Options options);
  ~BlockMultigrid();

  /// Builds every level for `a` (its values rounded to float: the levels are a preconditioner).
  /// \throws NumericalError if a node's block or the coarsest matrix is singular.
  void build(const BlockMatrix& a);
  /// `a` has new values (same pattern): the finest level takes them, the coarse levels stay
  /// as built (they only need to approximate the smooth part of the operator).
  void refresh_fine(const BlockMatrix& a);
  bool built() const { return !levels_.empty(); }
  /// Per fine block, the rotation Q its unknowns' frame has turned by since the hierarchy was
  /// built (or empty): the kept coarse levels then correct through Q P (coarse) Pᵀ Qᵀ, since
  /// most of what changes in the system while the surface bends is its normals turning (the
  /// n nᵀ of the coupling blocks). Cleared by build().
  void set_rotation(const std::vector<Eigen::Matrix3d>& rotation);

  /// z ≈ A⁻¹ r by one V-cycle (3 size() entries each).
  void apply(const double* r, double* z);

  int num_levels() const { return static_cast<int>(levels_.size()); }
  /// Blocks of level l (0 = finest).
  int level_blocks(int l) const;
  /// The finest level's matrix: the last build's or refresh's, rounded to float.
  const FloatBlockMatrix& fine_matrix() const;
  /// Runs work(0) and work(1): at once, on the caller and the multigrid's helper thread, if
  /// the options give two threads; else one after the other.
  void run_halves(const std::function<void(int half)>& work) const;

 private:
  struct Level;
  void smooth(Level& level, const double* b, double* x, bool forward);
  /// out = b − A x on `level`.
  void residual(const Level& level, const double* b, const double* x, double* out) const;
  void cycle(std::size_t l, const double* b, double* x);

  MultigridNodes nodes_;
  Options options_;
  std::vector<std::unique_ptr<Level>> levels_;
  std::unique_ptr<ThreadTeam> team_;  // with two threads: kept for the solves' many short steps
  UmfpackLu coarsest_;
  std::vector<double> rotation_;  // 9 per fine block (row-major), or empty
};

}  // namespace subflow
