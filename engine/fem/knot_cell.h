#pragma once
// Where a Gaussian knot of a face lies after further subdivision (seed Lemma 1, ENGINE.md §4):
// the path of child faces down to the cell that contains it, and its parameters in that cell.
//
// Child faces follow subdivide(): parent face f has children 4f + i, child i at corner i (for a
// quad (v_i, e_i, centre, e_{i-1}); for a triangle (v_i, e_i, e_{i-1}), and 4f + 3 = (e0, e1, e2)
// the middle one). Each child's parameters start at its own first vertex, so the descent
// re-expresses the point in every child's frame.

#include <array>

namespace subflow {

struct KnotCell {
  std::array<int, 3> path;  // child index at each of the 3 levels below the face
  double s, t;              // parameters in the cell's own frame (its first vertex at (0,0))
  /// Face index of the cell, given the face index f at the starting level: 64f + 16 p0 + 4 p1 + p2.
  int cell_face(int f) const { return 64 * f + 16 * path[0] + 4 * path[1] + path[2]; }
};

/// Descends 3 levels from a face with `size` corners at parameters (u, v).
KnotCell locate_knot(int size, double u, double v);

/// One level of that descent: the child holding (u, v) and the parameters in its frame.
struct ChildParam {
  int child;
  double s, t;
};
ChildParam child_containing(int size, double u, double v);

}  // namespace subflow
