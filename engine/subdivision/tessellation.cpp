#include "engine/subdivision/tessellation.h"

#include <Eigen/Geometry>
#include <algorithm>

#include "engine/subdivision/limit.h"
#include "engine/subdivision/subdivide.h"

namespace subflow {

int Tessellation::num_triangles() const {
  return static_cast<int>(std::count_if(faces.begin(), faces.end(), [](const Face& f) { return !f.is_quad(); }));
}

int Tessellation::num_quads() const { return static_cast<int>(faces.size()) - num_triangles(); }

LevelMesh refine_to_level(const Topology& topology, const Points& X0, int level) {
  // Level by level, carrying positions (cheaper than composing stencils).
  LevelMesh m{topology, X0};
  for (int l = 0; l < level; ++l) {
    SubdivisionStep step = subdivide(m.topology);
    m.X = step.stencil * m.X;
    m.topology = std::move(step.child);
  }
  return m;
}

Tessellation tessellate_level(const LevelMesh& level, const LimitMasks& masks) {
  const Topology& t = level.topology;
  const Points limit = masks.position * level.X;
  Tessellation out;
  const int S = masks.num_sectors();
  out.positions.resize(S, 3);
  out.normals = limit_normals(masks, t, level.X);
  out.source_vertex = masks.sector_vertex;
  for (int s = 0; s < S; ++s) out.positions.row(s) = limit.row(masks.sector_vertex[s]);
  out.faces.resize(t.num_faces());
  for (int f = 0; f < t.num_faces(); ++f)
    for (int i = 0; i < t.face_size(f); ++i) out.faces[f].v[i] = masks.halfedge_sector[t.face_first(f) + i];
  return out;
}

Tessellation limit_tessellation(const Topology& topology, const Points& X0, int level) {
  const LevelMesh m = refine_to_level(topology, X0, level);
  return tessellate_level(m, limit_masks(m.topology));
}

Tessellation control_tessellation(const Topology& topology, const Points& X0) {
  Tessellation out;
  out.positions = X0;
  out.faces = topology.faces();
  out.normals = Points::Zero(X0.rows(), 3);
  for (int h = 0; h < topology.num_halfedges(); ++h) {
    const Eigen::Vector3d p = X0.row(topology.origin(h));
    const Eigen::Vector3d a = X0.row(topology.target(h)), b = X0.row(topology.origin(topology.prev(h)));
    out.normals.row(topology.origin(h)) += (a - p).cross(b - p);  // area-weighted corner normal
  }
  for (int v = 0; v < out.normals.rows(); ++v) {
    const double len = out.normals.row(v).norm();
    if (len > 0) out.normals.row(v) /= len;
  }
  out.source_vertex.resize(X0.rows());
  for (int v = 0; v < X0.rows(); ++v) out.source_vertex[v] = v;
  return out;
}

}  // namespace subflow
