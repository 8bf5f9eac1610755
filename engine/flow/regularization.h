#pragma once
// Tangential regularisation of the control mesh (seed §4, ENGINE.md §7).
//
// \brief Moves the free control vertices within their tangent planes so that edge lengths
// approach the target a of target_edge_length(), the L2 gradient flow of
//   E = ½ Σ_{i moving} Σ_{j ∈ N(i)} (|x_j − x_i| − a)²                 (seed §4, ENGINE.md §7)
// discretised in the stable split form of ENGINE.md §7: the uniform (convex) part implicit, the
// rest-length (concave) part explicit, the projection P_i = I − n_i n_iᵀ frozen at step k:
//   x_i^{k+1} + τ P_i Σ_j (x_i^{k+1} − x_j^{k+1}) = x_i^k + τ P_i Σ_j a (x_i^k − x_j^k) / l_ij^k,
// fixed neighbours on the right-hand side. Subtracting the same operator applied to x^k gives
// the equivalent system for the displacement δ = x^{k+1} − x^k that is actually solved:
//   δ_i + τ P_i Σ_{j moving} (δ_i − δ_j) = −τ P_i g_i,   g_i = Σ_j (l_ij − a)(x_i − x_j)/l_ij,
// i.e. the solve is warm-started at x^k and its tolerance is relative to the initial residual
// τ|P g|, which does not depend on where the mesh sits in space.
//
// Why it is stable for every τ: g is the exact gradient of F = ½ Σ_{edges e touching a moving
// vertex} (l_e − a)² (each edge once); F = ½Σ l² − aΣ l + const is a convex minus a convex
// function, and the scheme is Eyre's convex-concave splitting with a symmetric projection, so
// F(x^{k+1}) − F(x^k) ≤ −τ |P (∇F_c(x^{k+1}) − ∇F_e(x^k))|² ≤ 0 whatever τ. E (the figure the
// seed defines and RegularizationResult reports) weighs edges between two moving vertices twice
// and edges to a fixed vertex once; in practice it decreases too (tests check both).
//
// The matrix I + τ P L (3n × 3n, n moving vertices, L the graph Laplacian with fixed vertices
// eliminated) is not symmetric because P_i multiplies block row i, but its eigenvalues are real
// and in [1, 1 + τ λ_max(L)] (the non-zero eigenvalues of P L are those of the PSD P L P), so
// it is invertible, and BiCGSTAB (diagonal preconditioner, relative residual 1e-10) needs more
// iterations only as τ grows (about 13 at τ = 0.2, 70 at τ = 5 on 5k faces). Its pattern
// (full 3×3 blocks per edge) and the value slots are built once per topology by Regularizer;
// each iteration refills the values in place.
//
// Normals: the unit limit normal of the vertex's (single) sector, from the topology-only
// tangent masks of limit_masks() (ENGINE.md §2.4), n_i = (T1 X)_i × (T2 X)_i. Chosen over an
// area-weighted control normal because the seed's point is that a tangent move leaves the
// *surface* unchanged, and the surface is the limit surface: moving x_i within the limit
// tangent plane at its limit point leaves the limit surface unchanged to first order near
// that point, whereas the control polygon's normal only approximates that plane, and worst on
// the distorted meshes that need regularising. It is also the normal the tessellation reports.
// Measured on the jittered curved sheet of the tests (10 iterations, τ = 5): control points
// end up 1.0e-2 from the sampled surface with limit normals, 1.9e-2 with control normals.
// The masks are topology data (cached in Regularizer), so the cost per iteration is two sparse
// products. A moving vertex that is not smooth or a dart (only possible when the caller frees
// a vertex on a sharp curve: it has no single closed-ring limit normal) or whose limit normal
// degenerates uses the area-weighted control normal Σ_faces (vector area) instead; if that
// vanishes too, NumericalError.
//
// Options: time_step τ is dimensionless (the operator counts neighbours, a/l is a ratio), so a
// mesh and a scaled copy regularise alike; useful range 0.05–1 (seed Fig. 5: 0.05, 10 loops),
// stable well beyond (tested up to 5). `enabled` and `every` are the time loop's business:
// these functions always run when called. The target a is computed once per call, from the
// positions at entry, so that E is one functional throughout the call.
//
// Stop (ENGINE.md §7), checked in this order: "regular" when l_max − l_min < l_min / 2 over the
// edges touching a moving vertex (the seed's rule), tested before the first iteration so that a
// regular mesh is returned bit for bit unchanged, and after every iteration; "stalled" when E
// fell by less than 1e-4 relative in an iteration; "max_iterations" otherwise. With no moving
// vertex at all the mesh counts as regular.
//
// Caveat (ENGINE.md §7, last bullet): a tangential move of *control* points is not tangential
// for the limit surface beyond first order, so regularisation changes the shape slightly and
// biases a flow's fixed point (prototype: the catenoid error stalls near 2e-4 with it). It is
// therefore off by default (RegularizationOptions::enabled = false) and runs every N flow
// steps when enabled; leave it off for accuracy work.

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <string>
#include <vector>

#include "engine/flow/flow_options.h"
#include "engine/mesh/control_mesh.h"
#include "engine/mesh/topology.h"

namespace subflow {

/// Target edge length a = (2·3^(−1/4)·√(A1/m1) + √(A2/m2)) / 2 (seed §4): A1/m1 the mean
/// control triangle area, A2/m2 the mean control quad area, a quad's area taken as
/// |(p2 − p0) × (p3 − p1)| / 2. With one face kind only its term is used; the factor makes an
/// equilateral triangle and a square of side s both give s. Returns 0 for a mesh with no faces.
/// X is #V by 3.
double target_edge_length(const Topology& t, const Points& X);

/// The fixed vertices of regularisation: every vertex whose kind is not Smooth, i.e. on a sharp
/// edge (boundary or inner feature curve, darts included: they lie on a sharp curve) or a
/// corner (ENGINE.md §1: vertices on sharp edges are fixed data). 1 = fixed, one per vertex.
std::vector<char> fixed_vertices(const Topology& t);

struct RegularizationResult {
  int iterations = 0;         // iterations applied to X
  double energy_before = 0;   // E at entry and at return (same target a)
  double energy_after = 0;
  double spread_before = 0;   // l_max − l_min over the edges touching a moving vertex
  double spread_after = 0;
  int solver_iterations = 0;  // BiCGSTAB iterations and relative residual of the last solve
  double solver_residual = 0;
  std::string stop;           // "regular", "stalled" or "max_iterations"
};

/// Topology-dependent state of regularisation, built once and reused across calls (the flow's
/// time loop): moving-vertex numbering, tangent masks of the moving vertices, the sparsity
/// pattern of the 3n × 3n system with its value slots, and the solver workspace. Holds a
/// reference to `t`, which must outlive it. Not thread-safe (the workspace is mutable); one
/// per job.
class Regularizer {
 public:
  /// `fixed` has one flag per vertex (non-zero = fixed). Throws std::invalid_argument on a size
  /// mismatch, NumericalError if the limit masks are degenerate.
  Regularizer(const Topology& t, std::vector<char> fixed);

  /// Runs up to options.max_iterations iterations on X (#V by 3, modified in place; fixed rows
  /// are never written). Throws InvalidInputError for time_step ≤ 0 or non-finite or
  /// max_iterations < 0; NumericalError for non-finite positions, a zero-length edge at a
  /// moving vertex, a vanishing normal, or a solve that does not converge or is not finite;
  /// X then holds the last completed iteration.
  RegularizationResult run(Points& X, const RegularizationOptions& options);

  int num_moving() const { return static_cast<int>(moving_.size()); }

 private:
  struct Neighbour {
    int vertex;  // neighbour vertex id
    int slot;    // moving neighbour: value slot of entry (3u, 3·unknown(vertex)); fixed: -1
  };

  void build_pattern();
  double energy(const Points& X, double a) const;
  void edge_range(const Points& X, double& l_min, double& l_max) const;
  Eigen::Vector3d normal(const Points& X, int u) const;  // needs T1X_, T2X_ of X
  void iterate(Points& X, double a, double tau, RegularizationResult& r);

  const Topology& topo_;
  std::vector<char> fixed_;
  std::vector<int> moving_;         // unknown u -> vertex
  std::vector<int> unknown_;        // vertex -> unknown u, or -1
  std::vector<int> nb_first_;       // CSR over unknowns of their edge neighbours
  std::vector<Neighbour> nb_;
  std::vector<int> self_slot_;      // per unknown: slot of (3u, 3u)
  std::vector<int> row_stride_;     // per unknown: slot(3u+1, c) − slot(3u, c)
  std::vector<char> limit_normal_;  // per unknown: 1 if a single sector gives its normal
  Eigen::SparseMatrix<double, Eigen::RowMajor> T1_, T2_;  // #moving by #V tangent masks
  std::vector<std::pair<int, int>> edges_;  // edges touching a moving vertex
  std::vector<double> edge_weight_;         // ½ per moving endpoint: E = Σ w (l − a)²
  Eigen::SparseMatrix<double, Eigen::RowMajor> A_;
  Points T1X_, T2X_;  // tangents of the moving vertices at the current X
  Eigen::VectorXd rhs_, delta_;
  Eigen::BiCGSTAB<Eigen::SparseMatrix<double, Eigen::RowMajor>, Eigen::DiagonalPreconditioner<double>> solver_;
};

/// One-shot regularisation: builds a Regularizer for (t, fixed) and runs it on X. In a time
/// loop keep a Regularizer instead, so the topology work is done once.
RegularizationResult regularize(const Topology& t, Points& X, const std::vector<char>& fixed, const RegularizationOptions& options);

}  // namespace subflow
