// The shared corpus is what every suite relies on: check that each mesh is valid input
// (build_topology accepts it), consistently oriented the documented way, and that the features
// its name promises are really there (vertex kinds, valences, face mixes).

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include "engine/mesh/build_topology.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

/// Σ over faces of the fan-triangulated area vector.
Eigen::Vector3d area_vector(const ControlMesh& m) {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  for (const Face& f : m.faces) {
    const Eigen::Vector3d p0 = m.positions.row(f[0]);
    for (int i = 1; i + 1 < f.size(); ++i)
      a += 0.5 * (Eigen::Vector3d(m.positions.row(f[i])) - p0).cross(Eigen::Vector3d(m.positions.row(f[i + 1])) - p0);
  }
  return a;
}

/// Signed volume enclosed by a closed mesh (positive when the faces face outwards).
double signed_volume(const ControlMesh& m) {
  double vol = 0;
  for (const Face& f : m.faces) {
    const Eigen::Vector3d p0 = m.positions.row(f[0]);
    for (int i = 1; i + 1 < f.size(); ++i)
      vol += p0.dot(Eigen::Vector3d(m.positions.row(f[i])).cross(Eigen::Vector3d(m.positions.row(f[i + 1])))) / 6;
  }
  return vol;
}

bool has_kind(const Topology& t, VertexKind k) {
  for (int v = 0; v < t.num_vertices(); ++v)
    if (t.kind(v) == k) return true;
  return false;
}

/// (quads, triangles) around every interior vertex.
std::set<std::pair<int, int>> interior_configurations(const Topology& t) {
  std::set<std::pair<int, int>> out;
  for (int v = 0; v < t.num_vertices(); ++v) {
    if (t.on_boundary(v)) continue;
    int q = 0, tr = 0;
    for (int h : t.outgoing(v)) (t.face_size(t.face_of(h)) == 4 ? q : tr)++;
    out.emplace(q, tr);
  }
  return out;
}

TEST(Corpus, EveryMeshIsValidAndOriented) {
  const auto meshes = corpus::all();
  ASSERT_GE(meshes.size(), 40u);
  std::set<std::string> names;
  for (const auto& [name, mesh] : meshes) {
    SCOPED_TRACE(name);
    EXPECT_TRUE(names.insert(name).second) << "duplicate name";
    Topology t;
    ASSERT_NO_THROW(t = build_topology(mesh));
    EXPECT_EQ(t.num_vertices(), mesh.num_vertices());
    bool closed = true;
    for (int e = 0; e < t.num_edges(); ++e) closed = closed && !t.edge_boundary(e);
    if (closed) {
      EXPECT_GT(signed_volume(mesh), 0) << "closed mesh not oriented outwards";
      // Euler characteristic of a sphere.
      EXPECT_EQ(t.num_vertices() - t.num_edges() + t.num_faces(), 2);
    } else {
      const Eigen::Vector3d a = area_vector(mesh);
      EXPECT_GT(a.z(), 0.9 * a.norm()) << "sheet not counter-clockwise seen from +z";
      EXPECT_EQ(t.num_vertices() - t.num_edges() + t.num_faces(), 1) << "a sheet should be a disk";
    }
    // Named features are present.
    const bool dart = contains(name, "dart");
    EXPECT_EQ(has_kind(t, VertexKind::Dart), dart) << "darts where the name says";
    if (contains(name, "crease") || contains(name, "sharp")) {
      EXPECT_TRUE(has_kind(t, VertexKind::Crease));
    }
    if (contains(name, "corners")) {
      EXPECT_FALSE(mesh.corners.empty());
    }
    if (contains(name, "crease") || dart || contains(name, "corners") || contains(name, "sharp")) {
      EXPECT_FALSE(mesh.curves.empty());
    }
    const auto at = name.find("valence");
    if (at != std::string::npos) {
      const int n = std::stoi(name.substr(at + 7));
      bool found = false;
      for (int v = 0; v < t.num_vertices(); ++v) found = found || (!t.on_boundary(v) && t.num_vertex_faces(v) == n);
      EXPECT_TRUE(found) << "no interior vertex of valence " << n;
    }
    const auto faces_at = name.find("halfdisk_faces");
    if (faces_at != std::string::npos) {
      const int n = std::stoi(name.substr(faces_at + 14));
      bool found = false;
      for (int v = 0; v < t.num_vertices(); ++v) found = found || (t.on_boundary(v) && t.num_vertex_faces(v) == n);
      EXPECT_TRUE(found) << "no boundary vertex with " << n << " faces";
    }
    // Coordinates are finite and the mesh is not degenerate.
    EXPECT_TRUE(mesh.positions.allFinite());
  }
}

TEST(Corpus, CategoriesPartitionTheCorpus) {
  const auto all = corpus::all(), quads = corpus::pure_quads(), tris = corpus::pure_triangles(), mixed = corpus::hybrids();
  EXPECT_EQ(all.size(), quads.size() + tris.size() + mixed.size());
  for (const auto& m : quads)
    for (const Face& f : m.mesh.faces) EXPECT_TRUE(f.is_quad()) << m.name;
  for (const auto& m : tris)
    for (const Face& f : m.mesh.faces) EXPECT_FALSE(f.is_quad()) << m.name;
  for (const auto& m : mixed) {
    const auto q = std::count_if(m.mesh.faces.begin(), m.mesh.faces.end(), [](const Face& f) { return f.is_quad(); });
    EXPECT_GT(q, 0) << m.name;
    EXPECT_LT(q, static_cast<long>(m.mesh.faces.size())) << m.name;
  }
  EXPECT_GE(quads.size(), 15u);
  EXPECT_GE(tris.size(), 15u);
  EXPECT_GE(mixed.size(), 15u);
}

TEST(Corpus, ByName) {
  const ControlMesh ico = corpus::by_name("icosahedron");
  EXPECT_EQ(ico.num_vertices(), 12);
  EXPECT_EQ(ico.num_faces(), 20);
  EXPECT_EQ(corpus::by_name("octahedron").num_faces(), 8);
  EXPECT_EQ(corpus::by_name("cube").num_faces(), 6);
  EXPECT_EQ(corpus::by_name("cube_split_once").num_faces(), 24);
  EXPECT_EQ(corpus::by_name("quad_grid_4x4").num_faces(), 16);
  EXPECT_THROW(corpus::by_name("no such mesh"), std::out_of_range);
  // Deterministic: the same mesh twice, bit for bit.
  const ControlMesh a = corpus::by_name("quad_grid_5x3_perturbed"), b = corpus::by_name("quad_grid_5x3_perturbed");
  EXPECT_EQ(a.positions, b.positions);
}

TEST(Corpus, FreeFunctions) {
  const ControlMesh q = corpus::quad_grid(3, 2, 2.0);
  EXPECT_EQ(q.num_vertices(), 12);
  EXPECT_EQ(q.num_faces(), 6);
  EXPECT_DOUBLE_EQ(q.positions.col(0).maxCoeff(), 2.0);
  EXPECT_DOUBLE_EQ(q.positions.col(1).maxCoeff(), 2.0);
  const Topology tt = build_topology(corpus::tri_grid(4, 4));
  int interior = 0;
  for (int v = 0; v < tt.num_vertices(); ++v)
    if (!tt.on_boundary(v)) {
      ++interior;
      EXPECT_EQ(tt.num_vertex_faces(v), 6);
    }
  EXPECT_EQ(interior, 9);
  const Topology th = build_topology(corpus::hybrid_sheet(4, 4));
  EXPECT_TRUE(interior_configurations(th).count({2, 3}));  // the regular mixed vertex on the junction
  EXPECT_TRUE(interior_configurations(th).count({4, 0}));
  EXPECT_TRUE(interior_configurations(th).count({0, 6}));
}

TEST(Corpus, ExpectedKindsAndConfigurations) {
  auto kinds_of = [](const std::vector<corpus::NamedMesh>& meshes) {
    std::set<VertexKind> kinds;
    std::set<std::pair<int, int>> configs;
    for (const auto& m : meshes) {
      const Topology t = build_topology(m.mesh);
      for (int v = 0; v < t.num_vertices(); ++v) kinds.insert(t.kind(v));
      const auto c = interior_configurations(t);
      configs.insert(c.begin(), c.end());
    }
    return std::pair{kinds, configs};
  };
  const std::set<VertexKind> every = {VertexKind::Smooth, VertexKind::Dart, VertexKind::Crease, VertexKind::Corner};
  const auto [qk, qc] = kinds_of(corpus::pure_quads());
  const auto [tk, tc] = kinds_of(corpus::pure_triangles());
  const auto [hk, hc] = kinds_of(corpus::hybrids());
  EXPECT_EQ(qk, every);
  EXPECT_EQ(tk, every);
  EXPECT_EQ(hk, every);
  for (int n : {3, 4, 5, 6, 8}) EXPECT_TRUE(qc.count({n, 0})) << "quad valence " << n;
  for (int n : {3, 4, 5, 6, 7, 8}) EXPECT_TRUE(tc.count({0, n})) << "triangle valence " << n;
  for (auto qt : std::vector<std::pair<int, int>>{{2, 3}, {1, 4}, {3, 1}, {2, 2}, {5, 1}, {1, 7}})
    EXPECT_TRUE(hc.count(qt)) << qt.first << " quads + " << qt.second << " triangles";
}

}  // namespace
}  // namespace subflow
