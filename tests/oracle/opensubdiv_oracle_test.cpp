// ENGINE.md §10.1: pure quads = Catmull–Clark and pure triangles = Loop, against OpenSubdiv 3.5
// (VTX_BOUNDARY_EDGE_AND_CORNER, infinitely sharp curves and corners), on every pure-quad and
// pure-triangle mesh of the corpus:
//  - refined points after 1 and 2 levels, every vertex (darts included), to 1e-12 of the
//    bounding-box diagonal;
//  - limit points at levels 0, 1, 2 of every vertex except darts (OpenSubdiv applies the
//    smooth limit mask there, ENGINE.md §2.4), to 1e-12 of the diagonal;
//  - limit normals (OpenSubdiv: tan1 x tan2) where OpenSubdiv's tangents are exact: smooth
//    vertices, regular boundary vertices (2 quads / 3 triangles), regular inner crease
//    vertices (2 + 2 quads / 3 + 3 triangles, the sector OpenSubdiv evaluates: counter-clockwise
//    from its first sharp edge) and corners with a single face; to 1e-9 rad, same sign.
// Child vertices are matched through OpenSubdiv's parent relations (osd_oracle.h).
// The largest deviation of each category is printed ("[oracle] ...") and recorded as a
// test property.

#include "tests/oracle/osd_oracle.h"

namespace subflow::oracle {
namespace {

constexpr int kLevels = 2;

std::string at(const std::string& mesh, int level, int v) {
  return mesh + " L" + std::to_string(level) + " v" + std::to_string(v);
}

TEST(OpenSubdivOracle, RefinedPointsMatchCatmullClarkAndLoop) {
  MaxStat stats[2][kLevels + 1];  // [quads, triangles][level]
  for (int s = 0; s < 2; ++s)
    for (int l = 1; l <= kLevels; ++l)
      stats[s][l].label = std::string(s == 0 ? "refined_points_catmark" : "refined_points_loop") + "_L" + std::to_string(l);
  for (const auto& [name, mesh] : osd_meshes()) {
    SCOPED_TRACE(name);
    Matched m;
    ASSERT_TRUE(match_levels(mesh, kLevels, m));
    const int s = all_quads(mesh) ? 0 : 1;
    for (int l = 1; l <= kLevels; ++l) {
      double worst = 0;
      int worst_v = -1;
      for (int v = 0; v < m.topology[l].num_vertices(); ++v) {
        const double err = (m.X[l].row(v).transpose() - m.osd[l][m.vertex_to_osd[l][v]].p).norm() / m.diagonal;
        if (!(err <= worst) || worst_v < 0) worst = err, worst_v = v;  // NaN sticks
      }
      stats[s][l].add(worst, at(name, l, worst_v));
      EXPECT_LT(worst, 1e-12) << "level " << l << " vertex " << worst_v << " (kind "
                              << static_cast<int>(m.topology[l].kind(worst_v)) << ")";
    }
  }
  for (auto& per_scheme : stats)
    for (int l = 1; l <= kLevels; ++l) per_scheme[l].print();
}

/// Category of a vertex for the limit statistics.
const char* kind_name(VertexKind k) {
  switch (k) {
    case VertexKind::Smooth: return "smooth";
    case VertexKind::Dart: return "dart";
    case VertexKind::Crease: return "crease";
    case VertexKind::Corner: return "corner";
  }
  return "?";
}

TEST(OpenSubdivOracle, LimitPointsMatchExceptAtDarts) {
  std::map<std::string, MaxStat> stats;
  for (const auto& [name, mesh] : osd_meshes()) {
    SCOPED_TRACE(name);
    Matched m;
    ASSERT_TRUE(match_levels(mesh, kLevels, m));
    const std::string scheme = all_quads(mesh) ? "catmark" : "loop";
    for (int l = 0; l <= kLevels; ++l) {
      const auto refiner = make_refiner(mesh, l);
      const OsdPoints X = osd_refine(*refiner, mesh.positions).back();
      ASSERT_EQ(X.size(), m.osd[l].size());
      for (std::size_t i = 0; i < X.size(); ++i) ASSERT_EQ(X[i].p, m.osd[l][i].p) << "OpenSubdiv levels are not reproducible";
      const OsdLimit limit = osd_limit(*refiner, X);
      const Topology& T = m.topology[l];
      const Points P = limit_masks(T).position * m.X[l];
      for (int v = 0; v < T.num_vertices(); ++v) {
        const double err = (P.row(v).transpose() - limit.position[m.vertex_to_osd[l][v]].p).norm() / m.diagonal;
        if (T.kind(v) == VertexKind::Dart) {  // not an oracle there: reported, not checked
          const std::string label = "limit_points_" + scheme + "_dart_osd_uses_smooth_mask_not_checked";
          stats[label].label = label;
          stats[label].add(err, at(name, l, v));
          continue;
        }
        MaxStat& st = stats["limit_points_" + scheme + "_" + kind_name(T.kind(v))];
        st.label = "limit_points_" + scheme + "_" + kind_name(T.kind(v));
        st.add(err, at(name, l, v));
        EXPECT_LT(err, 1e-12) << "level " << l << " vertex " << v << " (" << kind_name(T.kind(v)) << ")";
      }
    }
  }
  for (const auto& [label, st] : stats) st.print();
}

/// Where OpenSubdiv's limit tangents are exact (see the file comment), or nullptr.
/// `sector_faces` counts the faces of every sector.
const char* normal_category(const Topology& T, int v, bool quads, const std::vector<int>& sectors,
                            const std::vector<int>& sector_faces) {
  const int faces = T.num_vertex_faces(v), regular = quads ? 2 : 3;
  switch (T.kind(v)) {
    case VertexKind::Smooth: return "smooth";
    case VertexKind::Crease:
      if (T.on_boundary(v)) return faces == regular ? "regular_boundary" : nullptr;
      return sectors.size() == 2 && sector_faces[sectors[0]] == regular && sector_faces[sectors[1]] == regular
                 ? "regular_inner_crease"
                 : nullptr;
    case VertexKind::Corner: return faces == 1 ? "corner_one_face" : nullptr;
    case VertexKind::Dart: return nullptr;
  }
  return nullptr;
}

TEST(OpenSubdivOracle, LimitNormalsMatchWhereOpenSubdivIsExact) {
  std::map<std::string, MaxStat> stats;
  long same_sign = 0, opposite_sign = 0;
  for (const auto& [name, mesh] : osd_meshes()) {
    SCOPED_TRACE(name);
    Matched m;
    ASSERT_TRUE(match_levels(mesh, kLevels, m));
    const bool quads = all_quads(mesh);
    const std::string scheme = quads ? "catmark" : "loop";
    for (int l = 0; l <= kLevels; ++l) {
      const auto refiner = make_refiner(mesh, l);
      const OsdLimit limit = osd_limit(*refiner, m.osd[l]);
      const Far::TopologyLevel& level = refiner->GetLevel(l);
      const Topology& T = m.topology[l];
      const LimitMasks masks = limit_masks(T);
      const Points N = limit_normals(masks, T, m.X[l]);
      const auto sectors = sectors_by_vertex(masks, T.num_vertices());
      std::vector<int> face_from_osd(T.num_faces());
      for (int f = 0; f < T.num_faces(); ++f) face_from_osd[m.face_to_osd[l][f]] = f;
      std::vector<int> sector_faces(masks.num_sectors(), 0);
      for (int h = 0; h < T.num_halfedges(); ++h) sector_faces[masks.halfedge_sector[h]]++;
      for (int v = 0; v < T.num_vertices(); ++v) {
        const char* category = normal_category(T, v, quads, sectors[v], sector_faces);
        if (!category) continue;
        const int ov = m.vertex_to_osd[l][v];
        int sector = sectors[v].front();
        if (sectors[v].size() != 1) {
          // An inner crease: OpenSubdiv evaluates the side counter-clockwise from its first
          // sharp edge, i.e. the sector holding its vertex face number `first`.
          const auto edges = level.GetVertexEdges(ov);
          int first = 0;
          while (first < edges.size() && !level.IsEdgeInfSharp(edges[first])) ++first;
          ASSERT_LT(first, edges.size());
          const int f = face_from_osd[level.GetVertexFaces(ov)[first]];
          int h = -1;
          for (int k = 0; k < T.face_size(f); ++k)
            if (T.origin(T.face_first(f) + k) == v) h = T.face_first(f) + k;
          ASSERT_GE(h, 0);
          sector = masks.halfedge_sector[h];
          // Sanity: that face lies between the first sharp edge and the next edge.
          const auto fv = level.GetFaceVertices(level.GetVertexFaces(ov)[first]);
          const auto ev = level.GetEdgeVertices(edges[first]);
          const int other = ev[0] == ov ? ev[1] : ev[0];
          ASSERT_NE(std::find(fv.begin(), fv.end(), other), fv.end());
        }
        ASSERT_EQ(masks.sector_vertex[sector], v);
        const Eigen::Vector3d osd_n = limit.tangent1[ov].p.cross(limit.tangent2[ov].p);
        const Eigen::Vector3d ours = N.row(sector).transpose();
        ASSERT_GT(osd_n.norm(), 0);
        const double a = angle(ours, osd_n);
        (a < std::numbers::pi / 2 ? same_sign : opposite_sign)++;
        const std::string label = "limit_normals_" + scheme + "_" + category;
        stats[label].label = label;
        stats[label].add(a, at(name, l, v));
        EXPECT_LT(a, 1e-9) << "level " << l << " vertex " << v << " (" << category << ")";
      }
    }
  }
  for (const auto& [label, st] : stats) st.print();
  std::cout << "[oracle] normal orientation: " << same_sign << " same sign as OpenSubdiv's tan1 x tan2, " << opposite_sign
            << " opposite\n";
  EXPECT_EQ(opposite_sign, 0);
}

}  // namespace
}  // namespace subflow::oracle
