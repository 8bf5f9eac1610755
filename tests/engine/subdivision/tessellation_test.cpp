// Limit tessellation (ENGINE.md §2.4): exact limit points on the level-L mesh, one output
// vertex per sector, normals continuous across a quad/triangle junction.
#include "engine/subdivision/tessellation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "engine/mesh/build_topology.h"
#include "engine/subdivision/limit.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

ControlMesh wavy_hybrid_sheet() {
  ControlMesh m = corpus::hybrid_sheet(8, 8, 1.0);
  for (int v = 0; v < m.num_vertices(); ++v) {
    const double x = m.positions(v, 0), y = m.positions(v, 1);
    m.positions(v, 2) = 0.3 * std::sin(3 * x + 1) * std::cos(2 * y) + 0.2 * x * y;
  }
  return m;
}

Eigen::Vector3d facet_normal(const Tessellation& t, const Face& f) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (int i = 0; i < f.size(); ++i) {
    const Eigen::Vector3d a = t.positions.row(f[i]), b = t.positions.row(f[(i + 1) % f.size()]);
    n += a.cross(b);
  }
  return n.normalized();
}

TEST(Tessellation, CountsAndExactLimitPoints) {
  const ControlMesh m = wavy_hybrid_sheet();
  const Topology t = build_topology(m);
  for (int level : {0, 1, 2}) {
    const Tessellation tess = limit_tessellation(t, m.positions, level);
    EXPECT_EQ(tess.faces.size(), t.num_faces() * (std::size_t{1} << (2 * level)));
    EXPECT_EQ(tess.num_quads(), t.num_quads() << (2 * level));
    for (int v = 0; v < tess.num_vertices(); ++v) EXPECT_NEAR(tess.normals.row(v).norm(), 1.0, 1e-12);
  }
  // Level 0: output positions are the limit masks applied to the control points.
  const Tessellation t0 = limit_tessellation(t, m.positions, 0);
  const Points limit = limit_masks(t).position * m.positions;
  for (int v = 0; v < t0.num_vertices(); ++v)
    EXPECT_EQ((t0.positions.row(v) - limit.row(t0.source_vertex[v])).norm(), 0.0);
  // The sheet has only one sector per vertex (boundary vertices have one too).
  EXPECT_EQ(t0.num_vertices(), m.num_vertices());
}

TEST(Tessellation, LimitPointsOfALevelAreThoseOfTheSurface) {
  // The limit point of a vertex does not depend on the level it is computed from.
  const ControlMesh m = wavy_hybrid_sheet();
  const Topology t = build_topology(m);
  const Tessellation t0 = limit_tessellation(t, m.positions, 0), t2 = limit_tessellation(t, m.positions, 2);
  for (int v = 0; v < t0.num_vertices(); ++v) {
    int match = -1;
    for (int w = 0; w < t2.num_vertices(); ++w)
      if (t2.source_vertex[w] == t0.source_vertex[v]) match = w;  // parent vertices keep their index
    ASSERT_GE(match, 0);
    EXPECT_LT((t0.positions.row(v) - t2.positions.row(match)).norm(), 1e-13);
  }
}

TEST(Tessellation, NormalsAreContinuousAcrossTheQuadTriangleJunction) {
  // The largest angle between the facets on the two sides of a junction edge, and between a
  // junction vertex's limit normal and its facets, shrink like h as the level grows.
  const ControlMesh m = wavy_hybrid_sheet();
  const Topology t = build_topology(m);
  double previous_facets = 0, previous_vertex = 0;
  for (int level = 1; level <= 4; ++level) {
    const Tessellation tess = limit_tessellation(t, m.positions, level);
    const Topology lt = Topology::build(tess.num_vertices(), tess.faces);
    double facets = 0, vertex = 0;
    for (int e = 0; e < lt.num_edges(); ++e) {
      if (lt.edge_boundary(e)) continue;
      const int h = lt.edge_halfedge(e);
      const Face& f = lt.face(lt.face_of(h));
      const Face& g = lt.face(lt.face_of(lt.twin(h)));
      if (f.is_quad() == g.is_quad()) continue;
      const Eigen::Vector3d nf = facet_normal(tess, f), ng = facet_normal(tess, g);
      facets = std::max(facets, std::acos(std::min(1.0, nf.dot(ng))));
      for (int v : {lt.edge_vertices(e).first, lt.edge_vertices(e).second})
        for (const Eigen::Vector3d& n : {nf, ng})
          vertex = std::max(vertex, std::acos(std::min(1.0, n.dot(Eigen::Vector3d(tess.normals.row(v))))));
    }
    ASSERT_GT(facets, 0);
    if (level > 1) {
      EXPECT_LT(facets, 0.65 * previous_facets) << "level " << level;
      EXPECT_LT(vertex, 0.65 * previous_vertex) << "level " << level;
    }
    previous_facets = facets;
    previous_vertex = vertex;
  }
  EXPECT_LT(previous_facets, 0.05);
}

TEST(Tessellation, InnerCreaseKeepsOneVertexAndNormalPerSide) {
  ControlMesh m = corpus::quad_grid(6, 6, 1.0);
  // Fold the sheet along the middle column x = 0.5 and tag that column as a sharp curve.
  std::vector<int> column;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const double x = m.positions(v, 0);
    m.positions(v, 2) = 0.8 * std::abs(x - 0.5);
    if (std::abs(x - 0.5) < 1e-12) column.push_back(v);
  }
  std::sort(column.begin(), column.end(), [&](int a, int b) { return m.positions(a, 1) < m.positions(b, 1); });
  m.curves.push_back({column, false, {}, {}});
  const Topology t = build_topology(m);
  const Tessellation tess = limit_tessellation(t, m.positions, 2);
  int split = 0;
  for (int v : column) {
    std::vector<int> outs;
    for (int w = 0; w < tess.num_vertices(); ++w)
      if (tess.source_vertex[w] == v) outs.push_back(w);
    const bool interior = m.positions(v, 1) > 1e-12 && m.positions(v, 1) < 1 - 1e-12;
    ASSERT_EQ(outs.size(), interior ? 2u : 2u) << v;  // boundary ends of the curve are corners with two sectors
    ++split;
    const Eigen::Vector3d a = tess.normals.row(outs[0]), b = tess.normals.row(outs[1]);
    // The two planes z = 0.8 |x - 0.5| meet at angle 2 atan(0.8): the crease stays sharp.
    EXPECT_NEAR(std::acos(a.dot(b)), 2 * std::atan(0.8), 1e-12) << v;
    EXPECT_EQ(tess.positions.row(outs[0]), tess.positions.row(outs[1]));
  }
  EXPECT_EQ(split, 7);
}

}  // namespace
}  // namespace subflow
