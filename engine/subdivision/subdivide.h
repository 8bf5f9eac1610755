#pragma once
// One level of hybrid quad/triangle subdivision (Stam & Loop 2003; seed §3.2; ENGINE.md §2):
// a topology-only step. Positions are applied afterwards as X_child = S X_parent.
//
// Child vertex numbering: parent vertices keep their index [0, V); the point of parent edge e
// is V + e; the point of the q-th parent quad is V + E + q. Child faces: parent face f becomes
// child faces 4f .. 4f+3, the sub-face at corner i being 4f + i; for a triangle, 4f + 3 is the
// middle triangle (e0, e1, e2).

#include <Eigen/SparseCore>

#include "engine/core/interruption.h"
#include "engine/mesh/topology.h"

namespace subflow {

/// Row-major sparse matrix: stencils, limit masks, basis weights.
using SparseMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor>;

struct SubdivisionStep {
  Topology child;
  SparseMatrix stencil;  // #child vertices by #parent vertices; every row sums to 1
};

/// Linear split (ENGINE.md §2.1) followed by one averaging pass (§2.2). Sharpness, crease and
/// corner tags are inherited by the child.
/// \throws InterruptedError if `interruption` fires (checked every few thousand stencil rows:
///         the step to level 4 of 400 quads takes 0.3 s).
SubdivisionStep subdivide(const Topology& parent, const Interruption& interruption = {});

/// The child topology alone (no stencil): faces, inherited sharp edges and corners.
Topology refine_topology(const Topology& parent);

/// Averaging weight alpha of a smooth vertex with n_quads quads and n_tris triangles (§2.2).
double smooth_alpha(int n_quads, int n_tris);

}  // namespace subflow
