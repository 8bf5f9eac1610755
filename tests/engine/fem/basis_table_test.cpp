// Basis tables at the Gaussian knots (ENGINE.md §4, §10.3): partition of unity, agreement with
// an independent evaluation on the globally refined mesh, exact planar areas without
// extraordinary vertices and the λ_n^2-per-level convergence next to them.
#include "engine/fem/basis_table.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "engine/fem/knot_cell.h"
#include "engine/fem/quadrature.h"
#include "engine/mesh/build_topology.h"
#include "engine/patch/regular_cell.h"
#include "engine/patch/regular_patch.h"
#include "engine/subdivision/subdivide.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

/// Position and first/second derivatives at a knot from the table.
struct KnotJet {
  Eigen::Vector3d d[kNumDerivatives];
};
KnotJet table_jet(const BasisTable& table, int q, int e, const Points& X) {
  KnotJet j;
  const int n = table.support_size(e);
  for (int d = 0; d < kNumDerivatives; ++d) {
    j.d[d].setZero();
    const double* b = table.basis(q, e, d);
    for (int a = 0; a < n; ++a) j.d[d] += b[a] * Eigen::Vector3d(X.row(table.element_support(e)[a]));
  }
  return j;
}

int element_of(const BasisTable& t, int q) {
  return static_cast<int>(std::upper_bound(t.knot_first.begin(), t.knot_first.end(), q) - t.knot_first.begin()) - 1;
}

TEST(BasisTable, PartitionOfUnityAtEveryKnotOfEveryCorpusMesh) {
  for (const auto& [name, mesh] : corpus::all()) {
    const Topology t = build_topology(mesh);
    for (int k : {0, 1}) {
      const BasisTable table = build_basis_table(t, k);
      ASSERT_EQ(table.num_knots(), 4 * t.num_faces() * (1 << (2 * k))) << name;
      double worst[kNumDerivatives] = {0, 0, 0, 0, 0, 0};
      for (int e = 0; e < table.num_elements; ++e)
        for (int q = table.knot_first[e]; q < table.knot_first[e + 1]; ++q)
          for (int d = 0; d < kNumDerivatives; ++d) {
            const double* b = table.basis(q, e, d);
            double s = 0;
            for (int a = 0; a < table.support_size(e); ++a) s += b[a];
            worst[d] = std::max(worst[d], std::abs(s - (d == kValue ? 1.0 : 0.0)));
          }
      // Derivatives are in cell parameters (1/8 of a level-k face): scale-free sums of O(1) terms.
      EXPECT_LT(worst[kValue], 1e-13) << name << " k=" << k;
      for (int d = 1; d < kNumDerivatives; ++d) EXPECT_LT(worst[d], 1e-11) << name << " k=" << k << " d=" << d;
    }
  }
}

/// Independent evaluation: refine the whole mesh k + 3 times and evaluate the regular patch of
/// the knot's cell there.
KnotJet refined_jet(const std::vector<Topology>& levels, const std::vector<Points>& X, int k, int face_k, int size,
                    double u, double v) {
  const KnotCell cell = locate_knot(size, u, v);
  const Topology& t = levels[k + 3];
  const int face = cell.cell_face(face_k);
  KnotJet j;
  for (auto& d : j.d) d.setZero();
  auto add = [&](const auto& basis, const auto& points) {
    const std::array<const double*, kNumDerivatives> rows = {basis.f.data(), basis.du.data(), basis.dv.data(),
                                                              basis.duu.data(), basis.duv.data(), basis.dvv.data()};
    for (std::size_t l = 0; l < points.size(); ++l)
      for (int d = 0; d < kNumDerivatives; ++d) j.d[d] += rows[d][l] * Eigen::Vector3d(X[k + 3].row(points[l]));
  };
  if (size == 4) add(eval_bspline(cell.s, cell.t), quad_patch_points(t, face).value());
  else add(eval_box_spline(cell.s, cell.t), triangle_patch_points(t, face).value());
  return j;
}

TEST(BasisTable, AgreesWithEvaluationOnTheGloballyRefinedMesh) {
  for (const char* name : {"hybrid_disk_qqttt", "hybrid_disk_qtqtt_dart", "quad_disk_valence3_dart", "tri_disk_valence5_dart",
                           "hybrid_sheet_6x4_crease", "triangular_prism", "cube", "icosahedron", "hybrid_halfdisk_qt",
                           "quad_grid_6x6_corners", "tri_grid_6x6_crease_bent_corners"}) {
    const ControlMesh mesh = corpus::by_name(name);
    const Topology t0 = build_topology(mesh);
    for (int k : {0, 1}) {
      std::vector<Topology> levels{t0};
      std::vector<Points> X{mesh.positions};
      for (int l = 0; l < k + 3; ++l) {
        SubdivisionStep step = subdivide(levels.back());
        X.push_back(step.stencil * X.back());
        levels.push_back(std::move(step.child));
      }
      const BasisTable table = build_basis_table(t0, k);
      double worst = 0, scale = 0;
      for (int q = 0; q < table.num_knots(); ++q) {
        const int e = element_of(table, q);
        const int f = table.knot_face[q];
        const int size = levels[k].face_size(f);
        const auto& rule = size == 4 ? quad_rule() : triangle_rule();
        const int local = (q - table.knot_first[e]) % 4;
        const KnotJet a = table_jet(table, q, e, mesh.positions);
        const KnotJet b = refined_jet(levels, X, k, f, size, rule[local].u, rule[local].v);
        for (int d = 0; d < kNumDerivatives; ++d) {
          worst = std::max(worst, (a.d[d] - b.d[d]).norm());
          scale = std::max(scale, b.d[d].norm());
        }
      }
      EXPECT_LT(worst, 1e-12 * scale) << name << " k=" << k;
    }
  }
}

/// Area of the planar region bounded by the mesh boundary's limit curve (Green's theorem):
/// boundary chains between corners are cubic B-splines with phantom ends (ENGINE.md §2.4).
double green_area(const Topology& t, const Points& X) {
  // Walk the boundary loops counter-clockwise; split at corners.
  std::vector<char> done(t.num_halfedges(), 0);
  double area = 0;
  for (int h0 = 0; h0 < t.num_halfedges(); ++h0) {
    if (t.twin(h0) >= 0 || done[h0]) continue;
    std::vector<int> loop;  // boundary vertices in order
    for (int h = h0; !done[h];) {
      done[h] = 1;
      loop.push_back(t.origin(h));
      // next boundary half-edge from target(h): rotate clockwise around target until boundary
      int g = t.next(h);
      while (t.twin(g) >= 0) g = t.next(t.twin(g));
      h = g;
    }
    const int n = static_cast<int>(loop.size());
    int start = 0;
    while (start < n && t.kind(loop[start]) != VertexKind::Corner) ++start;
    if (start == n) throw std::logic_error("green_area expects a corner on each boundary loop");
    std::vector<int> chain;
    auto flush = [&] {
      const int m = static_cast<int>(chain.size()) - 1;
      auto P = [&](int i) -> Eigen::Vector2d {
        if (i < 0) return 2 * X.row(chain[0]).head<2>().transpose() - X.row(chain[1]).head<2>().transpose();
        if (i > m) return 2 * X.row(chain[m]).head<2>().transpose() - X.row(chain[m - 1]).head<2>().transpose();
        return X.row(chain[i]).head<2>().transpose();
      };
      for (int i = 0; i < m; ++i)
        for (const auto& [s, w] : line_rule()) {
          const CubicBasis b = eval_cubic_bspline(s);
          Eigen::Vector2d c = Eigen::Vector2d::Zero(), dc = c;
          for (int l = 0; l < 4; ++l) {
            c += b.f[l] * P(i - 1 + l);
            dc += b.d1[l] * P(i - 1 + l);
          }
          area += w * 0.5 * (c.x() * dc.y() - c.y() * dc.x());
        }
    };
    for (int i = 0; i <= n; ++i) {
      const int v = loop[(start + i) % n];
      chain.push_back(v);
      if (i > 0 && t.kind(v) == VertexKind::Corner) {
        flush();
        chain = {v};
      }
    }
  }
  return area;
}

double table_area(const BasisTable& table, const Points& X) {
  double area = 0;
  for (int e = 0; e < table.num_elements; ++e)
    for (int q = table.knot_first[e]; q < table.knot_first[e + 1]; ++q) {
      const KnotJet j = table_jet(table, q, e, X);
      area += table.weight[q] * j.d[kDs].cross(j.d[kDt]).norm();
    }
  return area;
}

TEST(BasisTable, PlanarAreaIsExactOnAffineRegularGrids) {
  // An affine image of a regular quad grid: every patch is an affine map, so √g is constant
  // on regular patches and the degree-3 rules integrate the boundary patches exactly too.
  for (const Eigen::Matrix2d& A : {Eigen::Matrix2d::Identity().eval(), (Eigen::Matrix2d() << 1.3, 0.4, -0.2, 0.9).finished()}) {
    ControlMesh m = corpus::quad_grid(5, 4, 1.0);
    m.positions.col(2).setZero();
    m.positions.leftCols<2>() = (m.positions.leftCols<2>() * A.transpose()).eval();
    const Topology t = build_topology(m);
    const double exact = green_area(t, m.positions);
    for (int k : {0, 1}) EXPECT_NEAR(table_area(build_basis_table(t, k), m.positions), exact, 1e-13 * exact) << "k=" << k;
  }
}

TEST(BasisTable, PlanarAreaConvergesLikeH4OnPerturbedRegularGrids) {
  // ENGINE.md §4 says "exact already at k = 0" away from extraordinary vertices. That holds for
  // affine grids only: with in-plane perturbation √g = |x_s × x_t| is a degree-(5,5)
  // polynomial on each bicubic patch, beyond the degree-3 rule, so the error falls like h_k^4
  // (x16 per level). Measured: 8.7e-7, 5.5e-8 (ratio 16.0) on quad_grid_5x3_perturbed.
  ControlMesh m = corpus::by_name("quad_grid_5x3_perturbed");
  m.positions.col(2).setZero();
  const Topology t = build_topology(m);
  const double exact = green_area(t, m.positions);
  double previous = 0;
  for (int k = 0; k <= 2; ++k) {
    const double error = std::abs(table_area(build_basis_table(t, k), m.positions) - exact);
    EXPECT_LT(error, 2e-6 * exact);
    if (k > 0) {
      EXPECT_GT(previous / error, 12.0) << "k=" << k;
    }
    previous = error;
  }
}

TEST(BasisTable, PlanarAreaConvergesAtTheSubdominantRateNextToAnExtraordinaryVertex) {
  // Catmull–Clark valence 3 and 5 (lambda = 0.410, 0.553 in ENGINE.md's λ_n): error ratio per
  // level about 1/λ_n^2 = 6, 3.3. Accept a ratio above 0.6 of that.
  for (auto [name, lambda] : {std::pair{"quad_disk_valence3", 0.4101}, std::pair{"quad_disk_valence5", 0.5531},
                              std::pair{"tri_grid_5x4_perturbed", 0.45}}) {  // Loop boundary corners of 2 faces: measured 5.33 per level
    ControlMesh m = corpus::by_name(name);
    m.positions.col(2).setZero();
    const Topology t = build_topology(m);
    const double exact = green_area(t, m.positions);
    double previous = 0;
    for (int k = 0; k <= 3; ++k) {
      const double error = std::abs(table_area(build_basis_table(t, k), m.positions) - exact);
      if (k > 0) {
        std::cout << name << " k=" << k << " error " << error << " ratio " << previous / error << "\n";
        EXPECT_GT(previous / error, 0.6 / (lambda * lambda)) << name << " k=" << k;
      }
      previous = error;
    }
  }
}

TEST(KnotCell, LemmaOneCellsAndLocalCoordinates) {
  // Quads (ENGINE.md §4): 8 x 0.2113 lies in cell 1 at 0.690599; our frames turn with each
  // child, so check the composed map back to the face and that the cell is strictly inside.
  for (int size : {3, 4}) {
    for (const QuadraturePoint& q : size == 4 ? quad_rule() : triangle_rule()) {
      const KnotCell cell = locate_knot(size, q.u, q.v);
      EXPECT_GT(std::min(cell.s, cell.t), 0.05);
      if (size == 4) EXPECT_LT(std::max(cell.s, cell.t), 0.95);
      else EXPECT_LT(cell.s + cell.t, 0.95);
      // Walk back up: each level maps the child frame to the parent frame.
      double u = cell.s, v = cell.t;
      for (int level = 2; level >= 0; --level) {
        // Reconstruct from child_containing: find (u', v') whose descent gives this child.
        const int c = cell.path[level];
        Eigen::Vector2d a, b, d;
        if (size == 4) {
          const Eigen::Vector2d P[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
          a = P[c], b = (P[c] + P[(c + 1) % 4]) / 2, d = (P[c] + P[(c + 3) % 4]) / 2;
        } else {
          const Eigen::Vector2d P[3] = {{0, 0}, {1, 0}, {0, 1}};
          if (c < 3) a = P[c], b = (P[c] + P[(c + 1) % 3]) / 2, d = (P[c] + P[(c + 2) % 3]) / 2;
          else a = (P[0] + P[1]) / 2, b = (P[1] + P[2]) / 2, d = (P[2] + P[0]) / 2;
        }
        const Eigen::Vector2d p = a + u * (b - a) + v * (d - a);
        u = p.x();
        v = p.y();
      }
      EXPECT_NEAR(u, q.u, 1e-14);
      EXPECT_NEAR(v, q.v, 1e-14);
    }
  }
  // The spec's numbers: quad knot 0.2113 -> 0.690599 in the unrotated cell frame; the rotated
  // frame of child 2 reads 1 - 0.690599. Triangle (3/5, 1/5, 1/5): inverted cell, local (0.4, 0.4, 0.2).
  const KnotCell q = locate_knot(4, quad_rule()[0].u, quad_rule()[0].v);
  EXPECT_NEAR(std::min(q.s, 1 - q.s), 1 - 0.690598, 1e-6);
  const KnotCell tri = locate_knot(3, 0.2, 0.2);  // barycentrics (0.6, 0.2, 0.2)
  EXPECT_EQ(std::count(tri.path.begin(), tri.path.end(), 3), 1);  // one middle child: an inverted cell
  const double w[3] = {1 - tri.s - tri.t, tri.s, tri.t};
  EXPECT_NEAR(std::max({w[0], w[1], w[2]}), 0.4, 1e-12);
  EXPECT_NEAR(std::min({w[0], w[1], w[2]}), 0.2, 1e-12);
}

}  // namespace
}  // namespace subflow
