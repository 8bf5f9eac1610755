#include "engine/patch/regular_cell.h"

namespace subflow {
namespace {

int ccw_times(const Topology& t, int h, int m) {
  for (int i = 0; i < m; ++i) h = t.ccw(h);
  return h;
}

}  // namespace

bool is_regular_vertex(const Topology& t, int v, int face_size, int valence) {
  if (t.kind(v) != VertexKind::Smooth || t.on_boundary(v) || t.num_vertex_faces(v) != valence) return false;
  for (int h : t.outgoing(v))
    if (t.face_size(t.face_of(h)) != face_size) return false;
  return true;
}

std::optional<std::array<int, 16>> quad_patch_points(const Topology& t, int f) {
  if (t.face_size(f) != 4) return std::nullopt;
  for (int i = 0; i < 4; ++i)
    if (!is_regular_vertex(t, t.face(f)[i], 4, 4)) return std::nullopt;
  const int h0 = t.face_first(f);
  // Each inner corner: its grid position and its outgoing half-edge in the +u direction.
  // Around a regular vertex the outgoing edges turn counter-clockwise +u, +v, -u, -v.
  const int corner_i[4] = {0, 1, 1, 0}, corner_j[4] = {0, 0, 1, 1};
  const int plus_u[4] = {h0, ccw_times(t, t.twin(h0), 2), ccw_times(t, h0 + 2, 2), t.ccw(h0 + 3)};
  constexpr int step_i[4] = {1, 0, -1, 0}, step_j[4] = {0, 1, 0, -1};
  constexpr int diag_i[4] = {1, -1, -1, 1}, diag_j[4] = {1, 1, -1, -1};
  std::array<int, 16> points;
  points.fill(-1);
  auto put = [&](int i, int j, int v) { points[(j + 1) * 4 + (i + 1)] = v; };
  for (int c = 0; c < 4; ++c) {
    int h = plus_u[c];
    put(corner_i[c], corner_j[c], t.origin(h));
    for (int m = 0; m < 4; ++m, h = t.ccw(h)) {
      put(corner_i[c] + step_i[m], corner_j[c] + step_j[m], t.target(h));
      put(corner_i[c] + diag_i[m], corner_j[c] + diag_j[m], t.target(t.next(h)));
    }
  }
  return points;
}

std::optional<std::array<int, 12>> triangle_patch_points(const Topology& t, int f) {
  if (t.face_size(f) != 3) return std::nullopt;
  for (int i = 0; i < 3; ++i)
    if (!is_regular_vertex(t, t.face(f)[i], 3, 6)) return std::nullopt;
  // Lattice coordinates of the labels (ENGINE.md §3.1) and the six lattice directions in
  // counter-clockwise order.
  constexpr int label_i[12] = {-1, 0, -1, 0, 1, -1, 0, 1, 2, 0, 1, 2};
  constexpr int label_j[12] = {2, 2, 1, 1, 1, 0, 0, 0, 0, -1, -1, -1};
  constexpr int dir_i[6] = {1, 0, -1, -1, 0, 1}, dir_j[6] = {0, 1, 1, 0, -1, -1};
  auto label_of = [&](int i, int j) {
    for (int k = 0; k < 12; ++k)
      if (label_i[k] == i && label_j[k] == j) return k;
    return -1;
  };
  const int h0 = t.face_first(f);
  // Corners 4 = (0,1), 7 = (0,0), 8 = (1,0); their face half-edges point along d4, d0, d2.
  const int corner_i[3] = {0, 0, 1}, corner_j[3] = {1, 0, 0}, first_dir[3] = {4, 0, 2};
  std::array<int, 12> points;
  points.fill(-1);
  for (int c = 0; c < 3; ++c) {
    int h = h0 + c;
    points[label_of(corner_i[c], corner_j[c])] = t.origin(h);
    for (int m = 0; m < 6; ++m, h = t.ccw(h)) {
      const int d = (first_dir[c] + m) % 6;
      const int k = label_of(corner_i[c] + dir_i[d], corner_j[c] + dir_j[d]);
      if (k >= 0) points[k] = t.target(h);
    }
  }
  return points;
}

}  // namespace subflow
