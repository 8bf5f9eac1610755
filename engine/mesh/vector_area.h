#pragma once
// Vector areas of control faces and the area-weighted control normal of a vertex: the tangent
// plane of the control polygon, used where the limit normal is not wanted or not defined.

#include <Eigen/Geometry>

#include "engine/mesh/control_mesh.h"
#include "engine/mesh/topology.h"

namespace subflow {

/// Vector area of face f: ½ Σ p_k × p_{k+1}; for a quad ½ (p2 − p0) × (p3 − p1).
inline Eigen::Vector3d face_vector_area(const Topology& t, const Points& X, int f) {
  const Face& F = t.face(f);
  auto p = [&](int k) -> Eigen::Vector3d { return X.row(F[k]).transpose(); };
  if (F.is_quad()) return 0.5 * (p(2) - p(0)).cross(p(3) - p(1));
  return 0.5 * (p(1) - p(0)).cross(p(2) - p(0));
}

/// Σ of the vector areas of the faces around v (not normalised; zero if they cancel).
inline Eigen::Vector3d vertex_vector_area(const Topology& t, const Points& X, int v) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (const int h : t.outgoing(v)) n += face_vector_area(t, X, t.face_of(h));
  return n;
}

}  // namespace subflow
