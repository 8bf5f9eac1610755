#pragma once
// Exact limit positions and limit normals of the hybrid scheme (ENGINE.md §2.4).
//
// A vertex's 1-ring (the vertex, its edge neighbours, the opposite corners of its quads) is
// invariant under subdivision; the limit mask is the left eigenvector of the local subdivision
// matrix for eigenvalue 1, the tangent masks those of the subdominant pair. The local matrix is
// obtained by running the real subdivision step on the vertex's fan, so the masks agree with
// the rules by construction. Masks are computed once per configuration signature (cyclic face
// sizes, sharp spokes) and reused.
//
// Sharp edges split the faces around a vertex into sectors; a crease or corner has one normal
// per sector, so that sharp features stay sharp in the tessellation.

#include <span>
#include <vector>

#include "engine/mesh/control_mesh.h"
#include "engine/subdivision/subdivide.h"

namespace subflow {

struct LimitMasks {
  SparseMatrix position;  // #V by #V: limit point of every vertex
  SparseMatrix tangent1;  // #sectors by #V
  SparseMatrix tangent2;  // #sectors by #V; normal = tangent1 x tangent2 (counter-clockwise side)
  std::vector<int> sector_vertex;      // #sectors: the vertex of each sector
  std::vector<int> halfedge_sector;    // #half-edges: the sector holding that face corner
  std::vector<char> sector_is_corner;  // tangents along the two sharp edges: sign from geometry
  /// #sectors by #V: for corner sectors of 2+ faces, the sector's cross tangent (used where
  /// the two sharp edges are nearly collinear); empty rows elsewhere.
  SparseMatrix corner_cross;

  int num_sectors() const { return static_cast<int>(sector_vertex.size()); }
};

/// Limit masks of every vertex of `t`. Topology only.
LimitMasks limit_masks(const Topology& t);

/// Unit limit normal of every sector for control points X (#V by 3).
Points limit_normals(const LimitMasks& masks, const Topology& t, const Points& X);

/// The local 1-ring of a vertex (or of one sector of it) in the order used by the masks:
/// ring[0] = the vertex, then the spoke neighbours counter-clockwise, then the opposite corner
/// of each quad in the same order. `local` is the local subdivision matrix on that ring.
struct VertexRing {
  std::vector<int> ring;
  Eigen::MatrixXd local;
  int num_spokes = 0;
  bool closed = true;  // a full ring around a smooth vertex (else one sector of a sharp one)
};
/// `sector` lists the outgoing half-edges of v counter-clockwise: all of them for a smooth or
/// dart vertex (closed = true), or those of one sector between two sharp edges.
/// `corner` tags v as a corner in the fan (interpolated).
VertexRing vertex_ring(const Topology& t, int v, std::span<const int> sector, bool closed, bool corner = false);

}  // namespace subflow
