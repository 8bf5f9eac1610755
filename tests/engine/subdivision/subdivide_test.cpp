// One subdivision step against the one-step masks of ENGINE.md §2.3, which reduce to
// Catmull–Clark on quads and Loop on triangles; affine invariance; tag inheritance.
#include "engine/subdivision/subdivide.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>

#include "engine/mesh/build_topology.h"
#include "tests/engine/subdivision/fan.h"

namespace subflow {
namespace {

using test::fan;

double weight(const SparseMatrix& S, int row, int col) { return S.coeff(row, col); }

/// Stencil row of child vertex `row` as a map col -> weight.
std::map<int, double> row_of(const SparseMatrix& S, int row) {
  std::map<int, double> r;
  for (SparseMatrix::InnerIterator it(S, row); it; ++it) r[static_cast<int>(it.col())] = it.value();
  return r;
}

void expect_rows_sum_to_one(const SparseMatrix& S) {
  for (int r = 0; r < S.rows(); ++r) {
    double s = 0;
    for (SparseMatrix::InnerIterator it(S, r); it; ++it) s += it.value();
    EXPECT_NEAR(s, 1.0, 1e-14) << "row " << r;
  }
}

TEST(Subdivide, CentreVertexMasksForEveryConfiguration) {
  for (const std::string pattern : {"qqq", "qqqq", "qqqqq", "qqqqqqq", "ttt", "tttt", "ttttt", "tttttt", "ttttttttt",
                                    "qqttt", "qtttt", "qqqt", "qtqt", "qqtqtt", "tqqqqq"}) {
    const ControlMesh m = fan(pattern);
    const Topology t = build_topology(m);
    const SubdivisionStep step = subdivide(t);
    int nq = 0, nt = 0;
    for (char c : pattern) (c == 'q' ? nq : nt)++;
    const int n = nq + nt;
    const auto row = row_of(step.stencil, 0);
    double centre, spoke_base;
    if (nt == 0) {  // Catmull–Clark: (n-2)/n v + 1/n^2 Σ e + 1/n^2 Σ face centroids
      centre = (n - 2.0) / n + 1.0 / (n * n) * (nq / 4.0);
      spoke_base = 1.0 / (n * n);
    } else if (nq == 0) {  // Loop
      const double c = 3.0 / 8 + std::cos(2 * std::numbers::pi / n) / 4;
      const double beta = (5.0 / 8 - c * c) / n;
      centre = 1 - n * beta;
      spoke_base = beta;
    } else {  // mixed, D = 2 n_t + 3 n_q
      const double D = 2.0 * nt + 3.0 * nq;
      centre = 1 - 9 / D + 9 * n / (D * D) + 9 * nq / (4 * D * D);
      spoke_base = 9 / (D * D);
    }
    EXPECT_NEAR(row.at(0), centre, 1e-14) << pattern;
    for (int i = 0; i < n; ++i) {
      const int quads_on_edge = (pattern[i] == 'q') + (pattern[(i + n - 1) % n] == 'q');
      double expect = spoke_base;
      if (nt == 0) expect += quads_on_edge * 1.0 / (n * n) / 4;  // from the two face centroids
      else if (nq > 0) expect += 9 / (4 * std::pow(2.0 * nt + 3.0 * nq, 2)) * quads_on_edge;
      EXPECT_NEAR(row.at(1 + i), expect, 1e-14) << pattern << " spoke " << i;
    }
    for (int d = 1 + n; d < m.num_vertices(); ++d) {
      const double expect = nt == 0 ? 1.0 / (4 * n * n) : 9 / (4 * std::pow(2.0 * nt + 3.0 * nq, 2));
      EXPECT_NEAR(row.at(d), expect, 1e-14) << pattern << " diagonal " << d;
    }
    expect_rows_sum_to_one(step.stencil);
  }
}

TEST(Subdivide, RegularMixedVertexHasCentreWeight19Over32) {
  const SubdivisionStep step = subdivide(build_topology(fan("qqttt")));
  EXPECT_NEAR(weight(step.stencil, 0, 0), 19.0 / 32, 1e-15);
}

TEST(Subdivide, EdgeMasks) {
  // Fan "qqtt": spoke edges (0,1) quad|tri, (0,2) quad|quad, (0,3) tri|quad... see pattern.
  const ControlMesh m = fan("qqtt");
  const Topology t = build_topology(m);
  const SubdivisionStep step = subdivide(t);
  const int V = t.num_vertices();
  // Spoke i lies between face i-1 and face i. Faces: 0 quad(0,1,5,2) 1 quad(0,2,6,3) 2 tri(0,3,4) 3 tri(0,4,1).
  {  // quad|quad: spoke 2, between quad 0 (0,1,5,2) and quad 1 (0,2,6,3): CC edge mask
    const auto r = row_of(step.stencil, V + t.find_edge(0, 2));
    EXPECT_NEAR(r.at(0), 3.0 / 8, 1e-15);
    EXPECT_NEAR(r.at(2), 3.0 / 8, 1e-15);
    for (int v : {1, 5, 6, 3}) EXPECT_NEAR(r.at(v), 1.0 / 16, 1e-15);
  }
  {  // tri|tri: spoke 4 between tri (0,3,4) and tri (0,4,1): Loop 3/8, 1/8
    const auto r = row_of(step.stencil, V + t.find_edge(0, 4));
    EXPECT_NEAR(r.at(0), 3.0 / 8, 1e-15);
    EXPECT_NEAR(r.at(4), 3.0 / 8, 1e-15);
    EXPECT_NEAR(r.at(3), 1.0 / 8, 1e-15);
    EXPECT_NEAR(r.at(1), 1.0 / 8, 1e-15);
  }
  {  // quad|tri: spoke 1 between tri (0,4,1) and quad (0,1,5,2): 3(a+b)/8 + (c+d)/16 + e/8
    const auto r = row_of(step.stencil, V + t.find_edge(0, 1));
    EXPECT_NEAR(r.at(0), 3.0 / 8, 1e-15);
    EXPECT_NEAR(r.at(1), 3.0 / 8, 1e-15);
    EXPECT_NEAR(r.at(5), 1.0 / 16, 1e-15);
    EXPECT_NEAR(r.at(2), 1.0 / 16, 1e-15);
    EXPECT_NEAR(r.at(4), 1.0 / 8, 1e-15);
    EXPECT_EQ(r.size(), 5u);
  }
  {  // boundary (sharp) edge (1,5): midpoint
    const auto r = row_of(step.stencil, V + t.find_edge(1, 5));
    EXPECT_EQ(r.size(), 2u);
    EXPECT_NEAR(r.at(1), 0.5, 1e-15);
    EXPECT_NEAR(r.at(5), 0.5, 1e-15);
  }
  {  // quad face point: centroid
    const auto r = row_of(step.stencil, V + t.num_edges() + 0);
    for (int v : {0, 1, 5, 2}) EXPECT_NEAR(r.at(v), 0.25, 1e-15);
  }
  // Boundary vertex 2 (a crease: two boundary edges to 5 and 6): (a + 6v + b)/8.
  const auto r = row_of(step.stencil, 2);
  EXPECT_EQ(r.size(), 3u);
  EXPECT_NEAR(r.at(2), 6.0 / 8, 1e-15);
  EXPECT_NEAR(r.at(5), 1.0 / 8, 1e-15);
  EXPECT_NEAR(r.at(6), 1.0 / 8, 1e-15);
  expect_rows_sum_to_one(step.stencil);
}

TEST(Subdivide, CornersStayAndTagsAreInherited) {
  ControlMesh m = fan("qqtqt", 0.2);
  m.curves.push_back({{0, 1}, false, {}, {}});  // a dart at the centre, inner curve to the rim
  m.corners = {3};
  const Topology t = build_topology(m);
  EXPECT_EQ(t.kind(0), VertexKind::Dart);
  EXPECT_EQ(t.kind(1), VertexKind::Corner);  // boundary + inner curve: three sharp edges
  EXPECT_EQ(t.kind(3), VertexKind::Corner);
  EXPECT_EQ(t.kind(2), VertexKind::Crease);
  const SubdivisionStep s1 = subdivide(t);
  const SubdivisionStep s2 = subdivide(s1.child);
  EXPECT_EQ(s2.child.kind(0), VertexKind::Dart);
  EXPECT_EQ(s2.child.kind(1), VertexKind::Corner);
  EXPECT_EQ(s2.child.kind(3), VertexKind::Corner);
  // The corner is interpolated at every level, the crease point of the dart's edge is a crease.
  EXPECT_EQ(row_of(s1.stencil, 3), (std::map<int, double>{{3, 1.0}}));
  const int mid = t.num_vertices() + t.find_edge(0, 1);
  EXPECT_EQ(s1.child.kind(mid), VertexKind::Crease);
  const auto r = row_of(s1.stencil, mid);
  EXPECT_EQ(r.size(), 2u);
  EXPECT_NEAR(r.at(0), 0.5, 1e-15);
  // Two levels: every face has split in four each time.
  EXPECT_EQ(s2.child.num_faces(), 16 * t.num_faces());
  expect_rows_sum_to_one(s1.stencil);
  expect_rows_sum_to_one(s2.stencil);
}

}  // namespace
}  // namespace subflow
