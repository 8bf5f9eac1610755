// Where OpenSubdiv is not an oracle (ENGINE.md §2.4: darts, irregular crease and boundary
// vertices, and every mixed quad/triangle configuration), the engine's limit masks are checked
// against the engine's own refinement, which the OpenSubdiv suite validates rule by rule:
//  - invariance: a limit mask is a left eigenvector of the local subdivision matrix, so the
//    limit point of a vertex computed at level 1 equals the one computed at level 0, and so
//    does the normal of each of its sectors (to rounding), on every corpus mesh;
//  - positions: the position of a vertex after L levels approaches its limit point like
//    lambda^L, lambda < 0.6 (ENGINE.md §2.4 measures up to 0.55 at mixed vertices);
//  - normals: the normal of the fan of limit points around the vertex (one sector) at level L
//    approaches the engine's limit normal geometrically. The fan is followed to level 16 by
//    refining only the faces around the vertex (Zoom, exact); Aitken's extrapolation of the
//    angles must go to zero (a wrong normal would leave a constant offset). Sectors where the
//    standard rules give no tangent plane are reported, not checked (no_tangent_plane).
// Each test prints its largest deviations per category ("[oracle] ...", "[convergence] ...").

#include "tests/oracle/osd_oracle.h"

namespace subflow::oracle {
namespace {

/// What kind of vertex, for the statistics: "dart", "irregular_crease", "regular_crease",
/// "corner", "smooth_regular", "smooth_extraordinary", "mixed_smooth", "mixed_crease".
std::string category(const Topology& t, const LimitMasks& masks, const std::vector<int>& sector_faces, int v) {
  int quads = 0, tris = 0;
  for (int h : t.outgoing(v)) (t.face_size(t.face_of(h)) == 4 ? quads : tris)++;
  const bool mixed = quads > 0 && tris > 0;
  switch (t.kind(v)) {
    case VertexKind::Dart: return "dart";
    case VertexKind::Corner: return "corner";
    case VertexKind::Smooth:
      if (mixed) return "mixed_smooth";
      return (quads == 4 || tris == 6) ? "smooth_regular" : "smooth_extraordinary";
    case VertexKind::Crease: {
      if (mixed) return "mixed_crease";
      bool regular = true;
      for (int s = 0; s < masks.num_sectors(); ++s)
        if (masks.sector_vertex[s] == v) regular = regular && sector_faces[s] == (quads > 0 ? 2 : 3);
      return regular ? "regular_crease" : "irregular_crease";
    }
  }
  return "?";
}

std::vector<int> faces_per_sector(const Topology& t, const LimitMasks& masks) {
  std::vector<int> n(masks.num_sectors(), 0);
  for (int h = 0; h < t.num_halfedges(); ++h) n[masks.halfedge_sector[h]]++;
  return n;
}

/// Each sector of level l continues in level l + 1 through one of its face corners: corner i of
/// face f becomes corner 0 of child face 4f + i (subdivide.h).
struct SectorCorner {
  int face, corner;
};
std::vector<SectorCorner> sector_corners(const Topology& t, const LimitMasks& masks) {
  std::vector<SectorCorner> out(masks.num_sectors(), {-1, -1});
  for (int h = 0; h < t.num_halfedges(); ++h) {
    const int s = masks.halfedge_sector[h];
    if (out[s].face < 0) out[s] = {t.face_of(h), h - t.face_first(t.face_of(h))};
  }
  return out;
}

/// Is the normal of this sector a tangent-plane normal? Not at a listed corner with no sharp
/// edge (an interpolated cone point: no tangent plane; the engine reports the smooth normal).
bool has_tangent_plane(const Topology& t, const LimitMasks& masks, int s) {
  const int v = masks.sector_vertex[s];
  return !(t.kind(v) == VertexKind::Corner && t.num_sharp_edges(v) == 0);
}

TEST(LimitMasks, InvariantUnderRefinement) {
  std::map<std::string, MaxStat> point_stats, normal_stats;
  for (const auto& [name, mesh] : corpus::all()) {
    SCOPED_TRACE(name);
    const Topology t0 = build_topology(mesh);
    const SubdivisionStep step = subdivide(t0);
    const Points X1 = step.stencil * mesh.positions;
    const LimitMasks m0 = limit_masks(t0), m1 = limit_masks(step.child);
    const Points P0 = m0.position * mesh.positions, P1 = m1.position * X1;
    const Points N0 = limit_normals(m0, t0, mesh.positions), N1 = limit_normals(m1, step.child, X1);
    const double diag = (mesh.positions.colwise().maxCoeff() - mesh.positions.colwise().minCoeff()).norm();
    const auto faces = faces_per_sector(t0, m0);
    for (int v = 0; v < t0.num_vertices(); ++v) {
      const std::string cat = category(t0, m0, faces, v);
      const double err = (P1.row(v) - P0.row(v)).norm() / diag;
      point_stats[cat].label = "invariance_limit_point_" + cat;
      point_stats[cat].add(err, name + " v" + std::to_string(v));
      EXPECT_LT(err, 1e-12) << "vertex " << v << " (" << cat << ")";
    }
    const auto corners = sector_corners(t0, m0);
    for (int s = 0; s < m0.num_sectors(); ++s) {
      if (!has_tangent_plane(t0, m0, s)) continue;
      const int v = m0.sector_vertex[s];
      const int h1 = step.child.face_first(4 * corners[s].face + corners[s].corner);
      ASSERT_EQ(step.child.origin(h1), v);
      const int s1 = m1.halfedge_sector[h1];
      const std::string cat = category(t0, m0, faces, v);
      const double a = angle(N0.row(s).transpose(), N1.row(s1).transpose());
      normal_stats[cat].label = "invariance_limit_normal_" + cat;
      normal_stats[cat].add(a, name + " v" + std::to_string(v));
      EXPECT_LT(a, 1e-9) << "vertex " << v << " sector " << s << " (" << cat << ")";
    }
  }
  for (const auto& [c, st] : point_stats) st.print();
  for (const auto& [c, st] : normal_stats) st.print();
}

/// Small meshes holding the vertices where OpenSubdiv is no oracle, with the levels to refine.
struct Case {
  const char* name;
  int levels;
};
const Case kCases[] = {
    {"quad_grid_6x6_dart", 5},         {"quad_grid_5x5_dart_edge", 5},  {"quad_disk_valence3_dart", 6},
    {"quad_disk_valence5_crease", 5},  {"quad_grid_6x6_crease_bent", 5}, {"quad_halfdisk_faces3", 6},
    {"quad_halfdisk_faces5", 5},       {"cube_split_once_sharp_edges", 5}, {"cube_split_once_crease_loop", 5},
    {"tri_disk_valence5_dart", 5},     {"tri_grid_5x5_dart_edge", 5},   {"tri_disk_valence7_crease", 5},
    {"tri_halfdisk_faces2", 6},        {"tri_halfdisk_faces4", 6},      {"octahedron_crease_equator", 6},
    {"icosahedron_dart_edge", 5},      {"hybrid_disk_qqttt", 5},         {"hybrid_disk_qtttt", 5},
    {"hybrid_disk_qqqt", 5},           {"hybrid_disk_qtqt", 5},          {"hybrid_disk_qqqqqt", 5},
    {"hybrid_disk_qttttttt", 5},       {"hybrid_halfdisk_qt", 6},        {"hybrid_halfdisk_tqt", 6},
    {"hybrid_halfdisk_qtq", 6},        {"hybrid_disk_qqttt_crease", 5},  {"hybrid_disk_qtqtt_dart", 5},
    {"triangular_prism", 6},           {"cube_split_faces", 6},          {"cuboctahedron", 5},
    {"quad_grid_6x6_corners", 5},      {"tri_grid_6x6_corners", 4},      {"hybrid_sheet_6x4_corners", 5},
    {"quad_grid_6x6_crease_bent_corners", 5}, {"tri_grid_6x6_crease_bent_corners", 4},
};

/// Vertices worth checking here: everything OpenSubdiv does not cover exactly.
bool beyond_osd(const std::string& cat) {
  return cat == "dart" || cat == "irregular_crease" || cat == "mixed_smooth" || cat == "mixed_crease" ||
         cat == "smooth_extraordinary" || cat == "corner";
}

TEST(RefinementConvergence, PositionsApproachLimitPoints) {
  std::map<std::string, MaxStat> rate_stats, err_stats;
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name);
    const ControlMesh mesh = corpus::by_name(c.name);
    const Topology t0 = build_topology(mesh);
    const LimitMasks m0 = limit_masks(t0);
    const Points P = m0.position * mesh.positions;
    const auto faces = faces_per_sector(t0, m0);
    const double diag = (mesh.positions.colwise().maxCoeff() - mesh.positions.colwise().minCoeff()).norm();
    const int V = t0.num_vertices();
    std::vector<std::vector<double>> err(V);
    Topology t = t0;
    Points X = mesh.positions;
    for (int l = 0;; ++l) {
      for (int v = 0; v < V; ++v) err[v].push_back((X.row(v) - P.row(v)).norm() / diag);
      if (l == c.levels) break;
      SubdivisionStep step = subdivide(t);
      X = step.stencil * X;
      t = std::move(step.child);
    }
    const int L = c.levels;
    for (int v = 0; v < V; ++v) {
      const std::string cat = category(t0, m0, faces, v);
      if (!beyond_osd(cat) || t0.kind(v) == VertexKind::Corner) continue;  // corners: interpolated
      const std::string where = std::string(c.name) + " v" + std::to_string(v);
      err_stats[cat].label = "convergence_position_error_at_level_5_or_6_" + cat;
      err_stats[cat].add(err[v][L], where);
      EXPECT_LT(err[v][L], 1e-3) << "vertex " << v << " (" << cat << ")";
      if (err[v][L - 3] < 1e-13) continue;  // already exact (e.g. symmetric)
      const double rate = std::cbrt(err[v][L] / err[v][L - 3]);
      rate_stats[cat].label = "convergence_position_rate_" + cat;
      rate_stats[cat].add(rate, where);
      EXPECT_LT(rate, 0.6) << "vertex " << v << " (" << cat << "): errors " << err[v][L - 3] << " -> " << err[v][L];
    }
  }
  for (const auto& [c, st] : err_stats) st.print();
  for (const auto& [c, st] : rate_stats) st.print();
}

/// The region around vertex v that determines its limit normal: the faces touching its 1-ring
/// (R(v)), as a standalone mesh with the sharp edges and corners inside it. One subdivision
/// level of R(v) gives R(v) of the child mesh exactly: the children of v's star only need rules
/// at v's 1-ring and its star's edges, whose neighbourhoods lie in R(v). So refining and
/// re-extracting R(v) level by level reproduces the global refinement near v at any depth for
/// the cost of a few dozen faces. `face_map` gives the face of `t` behind each local face.
struct Zoom {
  Topology t;
  Points X;
  int v = -1;
  std::vector<int> face_map;
};
Zoom zoom(const Topology& t, const Points& X, int v) {
  std::vector<char> in_ring(t.num_vertices(), 0);
  in_ring[v] = 1;
  for (int h : t.outgoing(v))
    for (int k = 0, g = h; k < t.face_size(t.face_of(h)); ++k, g = t.next(g)) in_ring[t.origin(g)] = 1;
  std::vector<char> take(t.num_faces(), 0);
  for (int w = 0; w < t.num_vertices(); ++w)
    if (in_ring[w])
      for (int h : t.outgoing(w)) take[t.face_of(h)] = 1;
  std::vector<int> local(t.num_vertices(), -1), global;
  Zoom z;
  std::vector<Face> faces;
  for (int f = 0; f < t.num_faces(); ++f) {
    if (!take[f]) continue;
    Face face = t.face(f);
    for (int i = 0; i < face.size(); ++i) {
      int& id = local[face.v[i]];
      if (id < 0) {
        id = static_cast<int>(global.size());
        global.push_back(face.v[i]);
      }
      face.v[i] = id;
    }
    faces.push_back(face);
    z.face_map.push_back(f);
  }
  SharpTags tags;
  for (int e = 0; e < t.num_edges(); ++e) {
    if (!t.edge_sharp(e)) continue;
    const auto [a, b] = t.edge_vertices(e);
    const int h = t.edge_halfedge(e), g = t.twin(h);
    const bool inside = take[t.face_of(h)] && (g < 0 || take[t.face_of(g)]);
    // A sharp edge with one face inside becomes a boundary edge of the region (sharp anyway).
    if (inside && local[a] >= 0 && local[b] >= 0) tags.edges.emplace_back(local[a], local[b]);
  }
  for (int c : t.listed_corners())
    if (local[c] >= 0) tags.corners.push_back(local[c]);
  // Boundary vertices with one face are corners of the whole mesh: keep them for the ring.
  for (int w = 0; w < t.num_vertices(); ++w)
    if (in_ring[w] && t.kind(w) == VertexKind::Corner) tags.corners.push_back(local[w]);
  z.t = Topology::build(static_cast<int>(global.size()), std::move(faces), tags);
  z.X.resize(static_cast<Eigen::Index>(global.size()), 3);
  for (std::size_t i = 0; i < global.size(); ++i) z.X.row(static_cast<Eigen::Index>(i)) = X.row(global[i]);
  z.v = local[v];
  const Eigen::RowVector3d centre = z.X.row(z.v);
  z.X.rowwise() -= centre;  // centred on v: rounding stays relative to the region's size
  return z;
}

/// Why the engine's normal of sector s cannot be the limit of the refined surface's normals,
/// or nullptr. With the standard (OpenSubdiv) rules a sector's interior eigenvalues grow with
/// its span in regular angles (pi/2 per quad, pi/3 per triangle):
///  - crease sectors spanning >= 2 pi (4+ quads, 6+ triangles): the second interior eigenvalue
///    reaches the curve tangent's 1/2 (quads: 3 faces 0.41, 4: 0.50, 5: 0.55; triangles:
///    5 faces 0.45, 6: 0.50, 7: 0.53), so the surface is not C1 there;
///  - corner sectors spanning >= pi (2+ quads, 3+ triangles, quad + 2 triangles): the first
///    interior eigenvalue reaches the two curve tangents' 1/2 (qq, ttt: 0.5; qqq 0.58, tttt
///    0.55, qqt 0.56, tqt 0.54), so the sector is a cone, not the plane of its two edges;
///  - corner sectors whose two sharp edges are nearly collinear (> 150 degrees, e.g. a corner
///    listed on a straight boundary): the engine's normal, the cross product of the two edge
///    directions, is ill-conditioned (see the report).
/// Biermann–Levin–Zorin's modified rules would remove the first two.
const char* no_tangent_plane(const Topology& t, const LimitMasks& masks, int s, const Points& X) {
  const int v = masks.sector_vertex[s];
  int span = 0, first = -1, last = -1;  // span in units of pi/6
  for (int h : t.outgoing(v)) {
    if (masks.halfedge_sector[h] != s) continue;
    span += t.face_size(t.face_of(h)) == 4 ? 3 : 2;
    if (t.edge_sharp(t.edge_of(h))) first = h;
    if (t.edge_sharp(t.edge_of(t.prev(h)))) last = h;
  }
  if (t.kind(v) == VertexKind::Crease && span >= 12) return "crease_sector_not_C1";
  if (t.kind(v) != VertexKind::Corner) return nullptr;
  if (span >= 6) return "corner_sector_not_C1";
  if (first < 0 || last < 0) return nullptr;
  const Eigen::Vector3d p = X.row(v), a = Eigen::Vector3d(X.row(t.target(first))) - p,
                        b = Eigen::Vector3d(X.row(t.origin(t.prev(last)))) - p;
  return angle(a, b) > 5 * std::numbers::pi / 6 ? "corner_sector_collinear_edges" : nullptr;
}

TEST(RefinementConvergence, FanNormalsApproachLimitNormals) {
  constexpr int kLevels = 16;
  std::map<std::string, MaxStat> angle_stats, rate_stats, excluded_stats;
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.name);
    const ControlMesh mesh = corpus::by_name(c.name);
    const Topology t0 = build_topology(mesh);
    const LimitMasks m0 = limit_masks(t0);
    const Points N0 = limit_normals(m0, t0, mesh.positions);
    const auto faces = faces_per_sector(t0, m0);
    const SubdivisionStep step = subdivide(t0);
    const Points X1 = step.stencil * mesh.positions;
    const std::vector<SectorCorner> corners = sector_corners(t0, m0);
    for (int s = 0; s < m0.num_sectors(); ++s) {
      const int v = m0.sector_vertex[s];
      const std::string cat = category(t0, m0, faces, v);
      if (!beyond_osd(cat) || !has_tangent_plane(t0, m0, s)) continue;
      if (cat == "corner" && faces[s] == 1) continue;  // one face: both are that face's edge plane
      const Eigen::Vector3d ours = N0.row(s).transpose();
      // Level 1 globally, then zoom in.
      Zoom z = zoom(step.child, X1, v);
      int face = static_cast<int>(std::find(z.face_map.begin(), z.face_map.end(), 4 * corners[s].face + corners[s].corner) -
                                  z.face_map.begin());
      ASSERT_LT(face, z.t.num_faces());
      std::vector<double> a;
      for (int l = 1; l <= kLevels; ++l) {
        const LimitMasks m = limit_masks(z.t);
        const Points P = m.position * z.X;
        const int h0 = z.t.face_first(face);
        ASSERT_EQ(z.t.origin(h0), z.v);
        const int sl = m.halfedge_sector[h0];
        Eigen::Vector3d n = Eigen::Vector3d::Zero();
        for (int h : z.t.outgoing(z.v))
          if (m.halfedge_sector[h] == sl) {
            const Eigen::Vector3d p = P.row(z.v), q = P.row(z.t.target(h)), r = P.row(z.t.origin(z.t.prev(h)));
            n += (q - p).cross(r - p);
          }
        a.push_back(angle(ours, n));
        if (l == kLevels) break;
        const SubdivisionStep next = subdivide(z.t);
        const Points X = next.stencil * z.X;
        const int child_face = 4 * face;  // z.v is corner 0 of `face`
        Zoom nz = zoom(next.child, X, z.v);
        face = static_cast<int>(std::find(nz.face_map.begin(), nz.face_map.end(), child_face) - nz.face_map.begin());
        ASSERT_LT(face, nz.t.num_faces());
        z = std::move(nz);
      }
      const std::string where = std::string(c.name) + " v" + std::to_string(v) + " s" + std::to_string(s);
      const double last = a.back(), rate = std::pow(last / a[kLevels - 5], 0.25);
      // Aitken's estimate of the offset the angles converge to (0 if ours is the limit normal).
      const double d1 = a[kLevels - 2] - a[kLevels - 3], d2 = a[kLevels - 1] - a[kLevels - 2];
      const double offset = d2 - d1 != 0 ? a[kLevels - 1] - d2 * d2 / (d2 - d1) : a[kLevels - 1];
      if (const char* why = no_tangent_plane(t0, m0, s, mesh.positions)) {  // reported, not checked
        const std::string label = std::string("fan_normal_angle_L") + std::to_string(kLevels) + "_" + why + "_not_checked";
        excluded_stats[label].label = label;
        excluded_stats[label].add(last, where);
        std::cout << "[convergence] " << why << " " << where << ": fan normals at L" << kLevels << " " << last
                  << " rad from the engine's normal, converging to " << offset << " (Aitken)\n";
        continue;
      }
      EXPECT_LT(last, 1e-2) << where << " (" << cat << ")";
      if (last > 1e-7) {  // above rounding: still decaying geometrically, towards our normal
        EXPECT_LT(rate, 0.9) << where << " (" << cat << ")";
        EXPECT_LT(std::abs(offset), 0.25 * last) << where << " (" << cat << ")";
      }
      angle_stats[cat].label = "fan_normal_angle_L" + std::to_string(kLevels) + "_" + cat;
      angle_stats[cat].add(last, where);
      if (last > 1e-7) {  // per-level rate, where the angle is above rounding
        rate_stats[cat].label = "fan_normal_rate_" + cat;
        rate_stats[cat].add(rate, where);
      }
    }
  }
  for (const auto& [c, st] : angle_stats) st.print();
  for (const auto& [c, st] : rate_stats) st.print();
  for (const auto& [c, st] : excluded_stats) st.print();
}

// Engine defect found by the test above (reported to the lead, enable once fixed): a corner
// sector's normal is the cross product of its two sharp edges, which vanishes when they are
// collinear, e.g. a corner listed on a straight boundary. On a flat sheet every sane normal is
// +z; the engine returns the zero vector.
TEST(LimitNormals, CornerListedOnAStraightBoundaryHasTheSheetNormal) {
  for (ControlMesh m : {corpus::quad_grid(4, 4), corpus::tri_grid(4, 4)}) {
    m.corners = {2};  // boundary vertex (2, 0): two quads / three triangles, straight boundary
    const Topology t = build_topology(m);
    const LimitMasks masks = limit_masks(t);
    const Points N = limit_normals(masks, t, m.positions);
    for (int s = 0; s < masks.num_sectors(); ++s)
      if (masks.sector_vertex[s] == 2) {
        EXPECT_LT(angle(N.row(s).transpose(), Eigen::Vector3d::UnitZ()), 1e-12) << N.row(s);
      }
  }
}

}  // namespace
}  // namespace subflow::oracle
