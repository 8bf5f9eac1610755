#pragma once
// Regular faces and the control points of their patches (ENGINE.md §3.3): a quad whose four
// corners are interior, untagged vertices of valence 4 among quads is a bicubic B-spline patch;
// a triangle whose corners are such vertices of valence 6 among triangles is a quartic
// box-spline patch, whatever the outer ring of control points.

#include <array>
#include <optional>

#include "engine/mesh/topology.h"

namespace subflow {

/// True for an interior vertex with no sharp edge (not even a dart), not a corner, of valence
/// `valence`, all of whose faces have `face_size` corners.
bool is_regular_vertex(const Topology& t, int v, int face_size, int valence);

/// The 16 control points of quad f in the numbering of ENGINE.md §3.2, the face's first vertex
/// as point 6 (patch parameters (0,0)) and its second as 7; nullopt if f is not regular.
std::optional<std::array<int, 16>> quad_patch_points(const Topology& t, int f);

/// The 12 control points of triangle f in the numbering of ENGINE.md §3.1, the face's vertices
/// in order as 4, 7, 8 (patch parameters (0,0), (1,0), (0,1)); nullopt if f is not regular.
std::optional<std::array<int, 12>> triangle_patch_points(const Topology& t, int f);

}  // namespace subflow
