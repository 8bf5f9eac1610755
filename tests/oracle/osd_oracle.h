#pragma once
// OpenSubdiv as an independent oracle for the pure-quad (Catmull–Clark) and pure-triangle
// (Loop) cases of the engine (ENGINE.md §10.1), and the machinery shared by the oracle tests:
// building a Far::TopologyRefiner from a ControlMesh, running both refinements side by side,
// and matching our child vertices to OpenSubdiv's through the parent relations that
// Far::TopologyLevel exposes (GetVertexChildVertex, GetEdgeChildVertex, GetFaceChildVertex),
// never by position.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include "engine/mesh/build_topology.h"
#include "engine/subdivision/limit.h"
#include "engine/subdivision/subdivide.h"
#include "tests/corpus/corpus.h"

namespace subflow::oracle {

namespace Far = OpenSubdiv::Far;
namespace Sdc = OpenSubdiv::Sdc;

/// A point primvar for Far::PrimvarRefinerReal<double>.
struct OsdPoint {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  void Clear() { p.setZero(); }
  void AddWithWeight(const OsdPoint& src, double w) { p += w * src.p; }
};
using OsdPoints = std::vector<OsdPoint>;

inline bool all_quads(const ControlMesh& m) {
  return std::all_of(m.faces.begin(), m.faces.end(), [](const Face& f) { return f.is_quad(); });
}

/// Catmull–Clark for quads, Loop for triangles; boundaries VTX_BOUNDARY_EDGE_AND_CORNER; every
/// curve edge and listed corner infinitely sharp. `levels` uniform levels, full topology in the
/// last one (PrimvarRefiner::Limit needs it).
inline std::unique_ptr<Far::TopologyRefiner> make_refiner(const ControlMesh& m, int levels) {
  std::vector<int> verts_per_face, indices, crease_pairs, corners(m.corners);
  for (const Face& f : m.faces) {
    verts_per_face.push_back(f.size());
    for (int i = 0; i < f.size(); ++i) indices.push_back(f[i]);
  }
  const SharpTags tags = sharp_tags(m);
  for (auto [a, b] : tags.edges) {
    crease_pairs.push_back(a);
    crease_pairs.push_back(b);
  }
  const std::vector<float> crease_weights(tags.edges.size(), Sdc::Crease::SHARPNESS_INFINITE);
  const std::vector<float> corner_weights(corners.size(), Sdc::Crease::SHARPNESS_INFINITE);

  Far::TopologyDescriptor desc;
  desc.numVertices = m.num_vertices();
  desc.numFaces = m.num_faces();
  desc.numVertsPerFace = verts_per_face.data();
  desc.vertIndicesPerFace = indices.data();
  desc.numCreases = static_cast<int>(tags.edges.size());
  desc.creaseVertexIndexPairs = crease_pairs.data();
  desc.creaseWeights = crease_weights.data();
  desc.numCorners = static_cast<int>(corners.size());
  desc.cornerVertexIndices = corners.data();
  desc.cornerWeights = corner_weights.data();

  Sdc::Options options;
  options.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
  using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
  const Sdc::SchemeType scheme = all_quads(m) ? Sdc::SCHEME_CATMARK : Sdc::SCHEME_LOOP;
  std::unique_ptr<Far::TopologyRefiner> refiner(Factory::Create(desc, Factory::Options(scheme, options)));
  if (!refiner) throw std::runtime_error("OpenSubdiv rejected the mesh");
  if (levels > 0) {
    Far::TopologyRefiner::UniformOptions uniform(levels);
    uniform.fullTopologyInLastLevel = true;
    refiner->RefineUniform(uniform);
  }
  return refiner;
}

inline OsdPoints to_osd(const Points& X) {
  OsdPoints out(X.rows());
  for (Eigen::Index i = 0; i < X.rows(); ++i) out[i].p = X.row(i).transpose();
  return out;
}

/// OpenSubdiv's refined points at levels 0..max level.
inline std::vector<OsdPoints> osd_refine(const Far::TopologyRefiner& r, const Points& X0) {
  std::vector<OsdPoints> levels = {to_osd(X0)};
  Far::PrimvarRefinerReal<double> primvar(r);
  for (int l = 1; l <= r.GetMaxLevel(); ++l) {
    levels.emplace_back(r.GetLevel(l).GetNumVertices());
    primvar.Interpolate(l, levels[l - 1], levels[l]);
  }
  return levels;
}

struct OsdLimit {
  OsdPoints position, tangent1, tangent2;
};

/// OpenSubdiv's limit points and tangents of the points `X` of the refiner's last level.
inline OsdLimit osd_limit(const Far::TopologyRefiner& r, const OsdPoints& X) {
  OsdLimit out;
  out.position.resize(X.size());
  out.tangent1.resize(X.size());
  out.tangent2.resize(X.size());
  Far::PrimvarRefinerReal<double> primvar(r);
  primvar.Limit(X, out.position, out.tangent1, out.tangent2);
  return out;
}

/// Our refinement levels 0..L of a mesh, with every level's vertices and faces matched to
/// OpenSubdiv's (to_osd[l][our vertex] = OSD vertex of level l; faces likewise).
struct Matched {
  std::vector<Topology> topology;
  std::vector<Points> X;
  std::vector<std::vector<int>> vertex_to_osd, face_to_osd;
  std::unique_ptr<Far::TopologyRefiner> refiner;  // refined to L
  std::vector<OsdPoints> osd;                     // OpenSubdiv's points at levels 0..L
  double diagonal = 1;                            // of the level-0 bounding box
};

/// Refines `m` L times with both engines and matches the vertices. Fails the calling test (and
/// returns false) if the parent relations do not give a bijection.
inline bool match_levels(const ControlMesh& m, int L, Matched& out) {
  out.topology = {build_topology(m)};
  out.X = {m.positions};
  out.refiner = make_refiner(m, L);
  out.osd = osd_refine(*out.refiner, m.positions);
  out.diagonal = (m.positions.colwise().maxCoeff() - m.positions.colwise().minCoeff()).norm();
  std::vector<int> identity_v(m.num_vertices()), identity_f(m.num_faces());
  for (int i = 0; i < m.num_vertices(); ++i) identity_v[i] = i;
  for (int i = 0; i < m.num_faces(); ++i) identity_f[i] = i;
  out.vertex_to_osd = {identity_v};
  out.face_to_osd = {identity_f};
  for (int l = 0; l < L; ++l) {
    const Topology& T = out.topology[l];
    const Far::TopologyLevel& level = out.refiner->GetLevel(l);
    const Far::TopologyLevel& next = out.refiner->GetLevel(l + 1);
    const std::vector<int>& vm = out.vertex_to_osd[l];
    const std::vector<int>& fm = out.face_to_osd[l];
    SubdivisionStep step = subdivide(T);
    const Topology& C = step.child;
    out.X.push_back(step.stencil * out.X[l]);
    const int V = T.num_vertices(), E = T.num_edges();
    std::vector<int> cv(C.num_vertices(), -1);
    for (int v = 0; v < V; ++v) cv[v] = level.GetVertexChildVertex(vm[v]);
    for (int e = 0; e < E; ++e) {
      const auto [a, b] = T.edge_vertices(e);
      const int oe = level.FindEdge(vm[a], vm[b]);
      EXPECT_GE(oe, 0) << "level " << l << ": our edge " << e << " is not an OpenSubdiv edge";
      if (oe < 0) return false;
      cv[V + e] = level.GetEdgeChildVertex(oe);
    }
    for (int f = 0; f < T.num_faces(); ++f)
      if (T.quad_index(f) >= 0) cv[V + E + T.quad_index(f)] = level.GetFaceChildVertex(fm[f]);
    // A bijection onto OpenSubdiv's child vertices.
    EXPECT_EQ(next.GetNumVertices(), C.num_vertices()) << "level " << l + 1;
    if (next.GetNumVertices() != C.num_vertices()) return false;
    std::vector<char> hit(C.num_vertices(), 0);
    for (int i = 0; i < C.num_vertices(); ++i) {
      const bool ok = cv[i] >= 0 && cv[i] < C.num_vertices() && !hit[cv[i]];
      EXPECT_TRUE(ok) << "level " << l + 1 << ": child vertex " << i << " has no unique OpenSubdiv match";
      if (!ok) return false;
      hit[cv[i]] = 1;
    }
    // Child faces: ours are 4f + i; find OpenSubdiv's among the children of the parent face.
    std::vector<int> cf(C.num_faces(), -1);
    for (int f = 0; f < T.num_faces(); ++f) {
      const auto children = level.GetFaceChildFaces(fm[f]);
      for (int i = 0; i < 4; ++i) {
        const Face& ours = C.face(4 * f + i);
        std::vector<int> want;
        for (int k = 0; k < ours.size(); ++k) want.push_back(cv[ours[k]]);
        std::sort(want.begin(), want.end());
        for (int c = 0; c < children.size(); ++c) {
          const auto fv = next.GetFaceVertices(children[c]);
          std::vector<int> have(fv.begin(), fv.end());
          std::sort(have.begin(), have.end());
          if (have == want) cf[4 * f + i] = children[c];
        }
        EXPECT_GE(cf[4 * f + i], 0) << "level " << l + 1 << ": child face " << 4 * f + i << " unmatched";
        if (cf[4 * f + i] < 0) return false;
      }
    }
    out.topology.push_back(std::move(step.child));
    out.vertex_to_osd.push_back(std::move(cv));
    out.face_to_osd.push_back(std::move(cf));
  }
  return true;
}

/// Angle between two directions, robust for tiny angles; pi (the worst) if either is zero or
/// not finite, so that a missing normal never passes for a match.
inline double angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  if (!(a.norm() > 0) || !(b.norm() > 0) || !a.allFinite() || !b.allFinite()) return std::numbers::pi;
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

/// The sectors of every vertex.
inline std::vector<std::vector<int>> sectors_by_vertex(const LimitMasks& masks, int V) {
  std::vector<std::vector<int>> out(V);
  for (int s = 0; s < masks.num_sectors(); ++s) out[masks.sector_vertex[s]].push_back(s);
  return out;
}

/// A running maximum with the place where it occurred, printed for the report.
struct MaxStat {
  std::string label;
  double value = 0;
  std::string where;
  long count = 0;
  void add(double v, const std::string& at) {
    ++count;
    if (!(v <= value) || count == 1) {  // NaN sticks
      value = v;
      where = at;
    }
  }
  void print() const {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.3e", value);
    std::cout << "[oracle] " << label << ": max " << buf << " over " << count << " samples";
    if (count > 0) std::cout << " (at " << where << ")";
    std::cout << "\n";
    testing::Test::RecordProperty(label, buf);
  }
};

/// The pure-quad and pure-triangle meshes of the corpus: OpenSubdiv's domain.
inline std::vector<corpus::NamedMesh> osd_meshes() {
  std::vector<corpus::NamedMesh> out = corpus::pure_quads();
  for (auto& m : corpus::pure_triangles()) out.push_back(std::move(m));
  return out;
}

}  // namespace subflow::oracle
