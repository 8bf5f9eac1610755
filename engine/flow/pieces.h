#pragma once
// Pieces of the surface and the co-normal boundary data of the Willmore flow (ENGINE.md §1,
// §6.2). Inner sharp curves cut the surface into pieces (components of the faces with adjacency
// across sharp edges removed); each piece has its own mean-curvature unknowns on its curves.
// A curve side with a prescribed co-normal gets the boundary integral
//   b_i = ∫_{∂S} n_c ψ_i ds
// over the cubic B-spline limit curve (4-point Gauss per segment, co-normals interpolated with
// the curve's own basis and normalised pointwise); a side without one gets the Navier condition
// H = 0 (its vertices carry no unknown).
//
// Convention: a prescribed co-normal is the outward unit co-normal of its piece: tangent to the
// surface, perpendicular to the curve, pointing away from the piece (∂x/∂ν in Green's formula).

#include <Eigen/Core>
#include <vector>

#include "engine/mesh/control_mesh.h"
#include "engine/mesh/topology.h"

namespace subflow {

struct Pieces {
  std::vector<int> face_piece;  // #F: piece of each face
  int num_pieces = 0;
};
Pieces surface_pieces(const Topology& t);

/// A (vertex, piece) pair on a curve side with prescribed co-normal, and its boundary integral.
struct ConormalSide {
  int vertex, piece;
  Eigen::Vector3d integral;  // b_i = ∫ n_c ψ_i ds over the curve sides of that piece
};

/// The curve sides with prescribed co-normals and their boundary integrals, for control points X
/// (curve vertices are fixed, so this is computed once per run).
/// \throws InvalidInputError if two curves with co-normals meet at a corner and a co-normal lies
///         more than 1 degree out of the plane of the two curve tangents (incompatible data,
///         ENGINE.md §6.2), and for co-normals build_topology() refuses (checked_conormal(): not
///         of unit length, a count other than the curve's). A vertex whose own co-normal is
///         zero gets no entry (Navier there).
std::vector<ConormalSide> conormal_sides(const Topology& t, const Pieces& pieces, const std::vector<FeatureCurve>& curves,
                                         const Points& X);

}  // namespace subflow
