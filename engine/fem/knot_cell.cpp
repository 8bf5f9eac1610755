#include "engine/fem/knot_cell.h"

#include <Eigen/Dense>

namespace subflow {
namespace {

using Vec2 = Eigen::Vector2d;

/// Parameters (s, t) of p in the frame with origin a and axes b - a, c - a.
Vec2 frame_coordinates(const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c) {
  Eigen::Matrix2d A;
  A.col(0) = b - a;
  A.col(1) = c - a;
  return A.inverse() * (p - a);
}

}  // namespace

ChildParam child_containing(int size, double u, double v) {
  const Vec2 p(u, v);
  if (size == 4) {
    // Corners (0,0), (1,0), (1,1), (0,1); child i = (v_i, e_i, centre, e_{i-1}).
    const Vec2 P[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    const int i = u < 0.5 ? (v < 0.5 ? 0 : 3) : (v < 0.5 ? 1 : 2);
    const Vec2 a = P[i], b = (P[i] + P[(i + 1) % 4]) / 2, c = (P[i] + P[(i + 3) % 4]) / 2;
    const Vec2 st = frame_coordinates(p, a, b, c);
    return {i, st.x(), st.y()};
  }
  // Triangle corners (0,0), (1,0), (0,1); barycentrics (1-u-v, u, v).
  const Vec2 P[3] = {{0, 0}, {1, 0}, {0, 1}};
  const double w[3] = {1 - u - v, u, v};
  for (int i = 0; i < 3; ++i)
    if (w[i] > 0.5) {
      const Vec2 a = P[i], b = (P[i] + P[(i + 1) % 3]) / 2, c = (P[i] + P[(i + 2) % 3]) / 2;
      const Vec2 st = frame_coordinates(p, a, b, c);
      return {i, st.x(), st.y()};
    }
  const Vec2 e0 = (P[0] + P[1]) / 2, e1 = (P[1] + P[2]) / 2, e2 = (P[2] + P[0]) / 2;
  const Vec2 st = frame_coordinates(p, e0, e1, e2);
  return {3, st.x(), st.y()};
}

KnotCell locate_knot(int size, double u, double v) {
  KnotCell cell{};
  for (int level = 0; level < 3; ++level) {
    const ChildParam c = child_containing(size, u, v);
    cell.path[level] = c.child;
    u = c.s;
    v = c.t;
  }
  cell.s = u;
  cell.t = v;
  return cell;
}

}  // namespace subflow
