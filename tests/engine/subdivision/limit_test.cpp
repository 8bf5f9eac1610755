// Limit masks (ENGINE.md §2.4): closed forms for Catmull–Clark and Loop, power iteration of the
// local subdivision matrix for mixed vertices and darts, the regular patches for regular
// vertices (limit point and normal of a regular vertex = the patch at its corner).
#include "engine/subdivision/limit.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

#include "engine/mesh/build_topology.h"
#include "engine/patch/regular_patch.h"
#include "tests/engine/subdivision/fan.h"

namespace subflow {
namespace {

using test::fan;

TEST(LimitMasks, CatmullClarkClosedForm) {
  for (int n = 3; n <= 9; ++n) {
    const ControlMesh m = fan(std::string(n, 'q'), 0.3);
    const LimitMasks masks = limit_masks(build_topology(m));
    const double denom = n * (n + 5.0);
    EXPECT_NEAR(masks.position.coeff(0, 0), n / (n + 5.0), 1e-14) << n;
    for (int i = 1; i <= n; ++i) EXPECT_NEAR(masks.position.coeff(0, i), 4 / denom, 1e-14) << n;
    for (int d = n + 1; d <= 2 * n; ++d) EXPECT_NEAR(masks.position.coeff(0, d), 1 / denom, 1e-14) << n;
  }
}

TEST(LimitMasks, LoopClosedForm) {
  for (int n = 3; n <= 10; ++n) {
    const ControlMesh m = fan(std::string(n, 't'), 0.3);
    const LimitMasks masks = limit_masks(build_topology(m));
    const double c = 3.0 / 8 + std::cos(2 * std::numbers::pi / n) / 4;
    const double beta = (5.0 / 8 - c * c) / n;
    const double chi = 1 / (3 / (8 * beta) + n);
    EXPECT_NEAR(masks.position.coeff(0, 0), 1 - n * chi, 1e-14) << n;
    for (int i = 1; i <= n; ++i) EXPECT_NEAR(masks.position.coeff(0, i), chi, 1e-14) << n;
  }
}

TEST(LimitMasks, MixedAndDartMasksAreFixedPointsOfTheLocalMatrix) {
  // The limit of repeated local subdivision of any ring equals the mask applied to it.
  for (const std::string pattern : {"qqttt", "qtttt", "qqqt", "qtqt", "qqtqtt", "tqqqqq", "qqtttt"}) {
    for (bool dart : {false, true}) {
      ControlMesh m = fan(pattern, 0.4);
      if (dart) m.curves.push_back({{0, 2}, false, {}, {}});
      const Topology t = build_topology(m);
      ASSERT_EQ(t.kind(0), dart ? VertexKind::Dart : VertexKind::Smooth);
      const LimitMasks masks = limit_masks(t);
      const auto out = t.outgoing(0);
      const std::vector<int> sector(out.begin(), out.end());
      const VertexRing ring = vertex_ring(t, 0, sector, true);
      Eigen::MatrixXd P(ring.ring.size(), 3);
      for (std::size_t i = 0; i < ring.ring.size(); ++i) P.row(i) = m.positions.row(ring.ring[i]);
      for (int k = 0; k < 200; ++k) P = ring.local * P;  // subdominant eigenvalues <= 0.6
      const Eigen::Vector3d mask_limit = (masks.position * m.positions).row(0);
      EXPECT_LT((Eigen::Vector3d(P.row(0)) - mask_limit).norm(), 1e-12) << pattern << (dart ? " dart" : "");
      // The whole ring contracts to the same point.
      for (int i = 1; i < P.rows(); ++i) EXPECT_LT((P.row(i) - P.row(0)).norm(), 1e-12);
    }
  }
}

TEST(LimitMasks, RingEigenvaluesAreThoseOfAC1Scheme) {
  // ENGINE.md §2.3: 1 > lambda1 >= lambda2 > |lambda3| with lambda1, lambda2 real.
  for (const std::string pattern : {"qqttt", "qtttt", "qqqt", "qtqt", "qqtqtt", "tqqqqq", "qqtttt", "qqqqqt", "qttttttt"}) {
    const ControlMesh m = fan(pattern);
    const Topology t = build_topology(m);
    const auto out = t.outgoing(0);
    const VertexRing ring = vertex_ring(t, 0, std::vector<int>(out.begin(), out.end()), true);
    Eigen::VectorXcd ev = ring.local.eigenvalues();
    std::vector<std::complex<double>> e(ev.data(), ev.data() + ev.size());
    std::sort(e.begin(), e.end(), [](auto a, auto b) { return std::abs(a) > std::abs(b); });
    EXPECT_NEAR(e[0].real(), 1.0, 1e-12) << pattern;
    EXPECT_NEAR(e[1].imag(), 0.0, 1e-12) << pattern;
    EXPECT_NEAR(e[2].imag(), 0.0, 1e-12) << pattern;
    EXPECT_LT(e[1].real(), 1.0 - 1e-6) << pattern;
    EXPECT_GT(e[2].real(), std::abs(e[3]) + 1e-9) << pattern;
  }
}

/// A quad grid with a smooth random height field: vertex (i, j) at index j*(n+1)+i.
ControlMesh wavy_quad_grid(int n) {
  ControlMesh m;
  m.positions.resize((n + 1) * (n + 1), 3);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.positions.row(j * (n + 1) + i) << i, j, std::sin(1.1 * i + 0.3 * j * j) + 0.2 * std::cos(0.7 * i * j);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      m.faces.push_back(Face::quad(a, a + 1, a + n + 2, a + n + 1));
    }
  return m;
}

TEST(LimitMasks, RegularQuadVertexIsTheBicubicPatchCorner) {
  const int n = 7;
  const ControlMesh m = wavy_quad_grid(n);
  const Topology t = build_topology(m);
  const LimitMasks masks = limit_masks(t);
  const Points limit = masks.position * m.positions;
  const Points normals = limit_normals(masks, t, m.positions);
  // Patch with corner 6 at grid (3, 3): label k+1 at grid (3 + k%4 - 1, 3 + k/4 - 1).
  const QuadBasis b = eval_bspline(0, 0);
  Eigen::Vector3d x = Eigen::Vector3d::Zero(), xu = x, xv = x;
  for (int k = 0; k < 16; ++k) {
    const Eigen::Vector3d p = m.positions.row((3 + k / 4 - 1) * (n + 1) + 3 + k % 4 - 1);
    x += b.f[k] * p;
    xu += b.du[k] * p;
    xv += b.dv[k] * p;
  }
  const int v = 3 * (n + 1) + 3;
  EXPECT_LT((Eigen::Vector3d(limit.row(v)) - x).norm(), 1e-14);
  int sector = -1;
  for (int s = 0; s < masks.num_sectors(); ++s)
    if (masks.sector_vertex[s] == v) sector = s;
  EXPECT_GT(Eigen::Vector3d(normals.row(sector)).dot(xu.cross(xv).normalized()), 1 - 1e-14);
}

/// Triangle lattice with a random height field: vertex (i, j) of the lattice at
/// i (1,0) + j (1/2, sqrt(3)/2), index (j + o) * w + (i + o).
struct Lattice {
  ControlMesh mesh;
  int w, o;
  int index(int i, int j) const { return (j + o) * w + (i + o); }
};
Lattice wavy_tri_lattice(int o) {
  Lattice L{{}, 2 * o + 1, o};
  const int w = L.w;
  L.mesh.positions.resize(w * w, 3);
  for (int j = -o; j <= o; ++j)
    for (int i = -o; i <= o; ++i)
      L.mesh.positions.row(L.index(i, j)) << i + 0.5 * j, std::sqrt(3.0) / 2 * j, std::sin(1.3 * i + 0.7 * j * j) + 0.3 * std::cos(2.1 * j - 0.4 * i * j);
  for (int j = -o; j < o; ++j)
    for (int i = -o; i < o; ++i) {
      L.mesh.faces.push_back(Face::tri(L.index(i, j), L.index(i + 1, j), L.index(i, j + 1)));
      L.mesh.faces.push_back(Face::tri(L.index(i + 1, j), L.index(i + 1, j + 1), L.index(i, j + 1)));
    }
  return L;
}

TEST(LimitMasks, RegularTriangleVertexIsTheBoxSplineCorner) {
  const Lattice L = wavy_tri_lattice(4);
  const Topology t = build_topology(L.mesh);
  const LimitMasks masks = limit_masks(t);
  const Points limit = masks.position * L.mesh.positions;
  const Points normals = limit_normals(masks, t, L.mesh.positions);
  constexpr int kI[12] = {-1, 0, -1, 0, 1, -1, 0, 1, 2, 0, 1, 2};
  constexpr int kJ[12] = {2, 2, 1, 1, 1, 0, 0, 0, 0, -1, -1, -1};
  const TriangleBasis b = eval_box_spline(0, 0);  // corner 4 = lattice (0, 1)
  Eigen::Vector3d x = Eigen::Vector3d::Zero(), xu = x, xv = x;
  for (int k = 0; k < 12; ++k) {
    const Eigen::Vector3d p = L.mesh.positions.row(L.index(kI[k], kJ[k]));
    x += b.f[k] * p;
    xu += b.du[k] * p;
    xv += b.dv[k] * p;
  }
  const int v = L.index(0, 1);
  EXPECT_LT((Eigen::Vector3d(limit.row(v)) - x).norm(), 1e-14);
  int sector = -1;
  for (int s = 0; s < masks.num_sectors(); ++s)
    if (masks.sector_vertex[s] == v) sector = s;
  // (u, v) run from 4 towards 7 and 8; patch (4, 7, 8) is counter-clockwise.
  EXPECT_GT(Eigen::Vector3d(normals.row(sector)).dot(xu.cross(xv).normalized()), 1 - 1e-14);
}

/// Limit point of a vertex of `t`'s refinement (`levels` deep) sampled by a stencil row.
Eigen::Vector3d refined_limit(const Topology& t, const Points& X, int levels, int child_vertex) {
  Topology level = t;
  Points P = X;
  for (int l = 0; l < levels; ++l) {
    SubdivisionStep step = subdivide(level);
    P = step.stencil * P;
    level = std::move(step.child);
  }
  return (limit_masks(level).position * P).row(child_vertex);
}

TEST(LimitMasks, RefinedRegularQuadRegionReproducesTheBicubicPatch) {
  const int n = 7;
  const ControlMesh m = wavy_quad_grid(n);
  const Topology t = build_topology(m);
  auto patch = [&](double u, double v) {
    const QuadBasis b = eval_bspline(u, v);
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int k = 0; k < 16; ++k) x += b.f[k] * Eigen::Vector3d(m.positions.row((3 + k / 4 - 1) * (n + 1) + 3 + k % 4 - 1));
    return x;
  };
  const int v0 = 3 * (n + 1) + 3, v1 = v0 + 1, v3 = v0 + n + 1;
  const int V = t.num_vertices(), E = t.num_edges();
  EXPECT_LT((refined_limit(t, m.positions, 1, V + t.find_edge(v0, v1)) - patch(0.5, 0)).norm(), 1e-13);
  EXPECT_LT((refined_limit(t, m.positions, 1, V + t.find_edge(v0, v3)) - patch(0, 0.5)).norm(), 1e-13);
  int face = -1;
  for (int f = 0; f < t.num_faces(); ++f)
    if (t.face(f)[0] == v0) face = f;
  EXPECT_LT((refined_limit(t, m.positions, 1, V + E + t.quad_index(face)) - patch(0.5, 0.5)).norm(), 1e-13);
}

TEST(LimitMasks, RefinedRegularTriangleRegionReproducesTheBoxSpline) {
  const Lattice L = wavy_tri_lattice(4);
  const Topology t = build_topology(L.mesh);
  constexpr int kI[12] = {-1, 0, -1, 0, 1, -1, 0, 1, 2, 0, 1, 2};
  constexpr int kJ[12] = {2, 2, 1, 1, 1, 0, 0, 0, 0, -1, -1, -1};
  auto patch = [&](double u, double v) {
    const TriangleBasis b = eval_box_spline(u, v);
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int k = 0; k < 12; ++k) x += b.f[k] * Eigen::Vector3d(L.mesh.positions.row(L.index(kI[k], kJ[k])));
    return x;
  };
  const int p4 = L.index(0, 1), p7 = L.index(0, 0), p8 = L.index(1, 0);
  const int V = t.num_vertices();
  EXPECT_LT((refined_limit(t, L.mesh.positions, 1, V + t.find_edge(p4, p7)) - patch(0.5, 0)).norm(), 1e-13);
  EXPECT_LT((refined_limit(t, L.mesh.positions, 1, V + t.find_edge(p4, p8)) - patch(0, 0.5)).norm(), 1e-13);
  EXPECT_LT((refined_limit(t, L.mesh.positions, 1, V + t.find_edge(p7, p8)) - patch(0.5, 0.5)).norm(), 1e-13);
  // Two levels: the edge point of the edge point, at (1/4, 0).
  const SubdivisionStep s1 = subdivide(t);
  const int m47 = V + t.find_edge(p4, p7);
  const int q = s1.child.num_vertices() + s1.child.find_edge(p4, m47);
  EXPECT_LT((refined_limit(t, L.mesh.positions, 2, q) - patch(0.25, 0)).norm(), 1e-13);
}

TEST(LimitMasks, CreaseAndCornerPositions) {
  const ControlMesh m = wavy_quad_grid(4);
  const Topology t = build_topology(m);
  const LimitMasks masks = limit_masks(t);
  // Boundary vertex (2, 0): the cubic B-spline rule (1, 4, 1)/6 along the boundary.
  EXPECT_NEAR(masks.position.coeff(2, 2), 4.0 / 6, 1e-15);
  EXPECT_NEAR(masks.position.coeff(2, 1), 1.0 / 6, 1e-15);
  EXPECT_NEAR(masks.position.coeff(2, 3), 1.0 / 6, 1e-15);
  EXPECT_EQ(masks.position.row(2).nonZeros(), 3);
  // Corner (0, 0) with one face: interpolated.
  EXPECT_EQ(masks.position.coeff(0, 0), 1.0);
  EXPECT_EQ(masks.position.row(0).nonZeros(), 1);
}

}  // namespace
}  // namespace subflow
