// Geometry at the Gaussian knots (ENGINE.md §5, §8, §10 item 4): cylinder |H| = 1/(2r), K = 0;
// sphere umbilic (H² − K = 0) with ∫H² dA, area and volume of the unit sphere; Gauss–Bonnet
// ∫K dA = 2πχ on genus-0 and genus-1 surfaces; planar sheets; orientation reversal.
//
// Every analytic value is approached by a sequence of control meshes (or quadrature levels);
// the tests check the error at the finest level against a bound and that it falls at the
// measured rate. Measured numbers are quoted in the comments (Release build, x86-64).
#include "engine/fem/knot_geometry.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "engine/core/errors.h"
#include "engine/fem/basis_table.h"
#include "engine/fem/surface_metrics.h"
#include "engine/mesh/build_topology.h"
#include "engine/patch/regular_patch.h"
#include "engine/subdivision/subdivide.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

constexpr double kPi = std::numbers::pi;

/// A control mesh as topology + points (possibly refined by subdivide()).
struct Surface {
  Topology topology;
  Points X;
};

Surface surface_of(const ControlMesh& m) { return {build_topology(m), m.positions}; }

/// `levels` global subdivision steps; with `onto_unit_sphere` the control points of every level
/// (including the input) are pushed radially onto the unit sphere.
Surface refined(const ControlMesh& m, int levels, bool onto_unit_sphere) {
  Surface s = surface_of(m);
  auto project = [&] {
    if (onto_unit_sphere)
      for (int v = 0; v < s.X.rows(); ++v) s.X.row(v).normalize();
  };
  project();
  for (int l = 0; l < levels; ++l) {
    SubdivisionStep step = subdivide(s.topology);
    s.X = step.stencil * s.X;
    s.topology = std::move(step.child);
    project();
  }
  return s;
}

struct Evaluated {
  BasisTable table;
  std::vector<KnotGeometry> knots;
  SurfaceMetrics metrics;
};

Evaluated evaluate(const Surface& s, int k) {
  Evaluated e;
  e.table = build_basis_table(s.topology, k);
  evaluate_knot_geometry(e.table, s.X, e.knots);
  e.metrics = surface_metrics(e.table, e.knots, is_closed(s.topology));
  return e;
}

/// Open tube of radius r around the z axis: `around` vertices per ring, `bands` bands of
/// height equal to the ring's edge length. Every ring is scaled by 1/bspline_mean_radius so
/// that the limit cross-section has mean radius r. hybrid: the half 2i >= around is cut into
/// triangles (a, b, c), (a, c, d) (valence-6 lattice, regular 2-quad + 3-triangle junctions).
/// Faces counter-clockwise seen from outside.
ControlMesh tube(int around, int bands, double r, bool hybrid) {
  ControlMesh m;
  const double rho = r / corpus::bspline_mean_radius(around);
  const double dz = 2 * kPi * r / around;
  m.positions.resize(around * (bands + 1), 3);
  for (int j = 0; j <= bands; ++j)
    for (int i = 0; i < around; ++i) {
      const double a = 2 * kPi * i / around;
      m.positions.row(j * around + i) << rho * std::cos(a), rho * std::sin(a), dz * j;
    }
  for (int j = 0; j < bands; ++j)
    for (int i = 0; i < around; ++i) {
      const int a = j * around + i, b = j * around + (i + 1) % around, c = b + around, d = a + around;
      if (hybrid && 2 * i >= around) {
        m.faces.push_back(Face::tri(a, b, c));
        m.faces.push_back(Face::tri(a, c, d));
      } else {
        m.faces.push_back(Face::quad(a, b, c, d));
      }
    }
  return m;
}

/// Torus with `nu` vertices around the z axis and `nv` around the tube (radii R, rr), faces
/// counter-clockwise seen from outside; hybrid: the half 2i >= nu in triangles.
ControlMesh torus(int nu, int nv, double R, double rr, bool hybrid) {
  ControlMesh m;
  m.positions.resize(nu * nv, 3);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * kPi * i / nu, v = 2 * kPi * j / nv;
      m.positions.row(i * nv + j) << (R + rr * std::cos(v)) * std::cos(u), (R + rr * std::cos(v)) * std::sin(u),
          rr * std::sin(v);
    }
  auto id = [&](int i, int j) { return (i % nu) * nv + j % nv; };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if (hybrid && 2 * i >= nu) {
        m.faces.push_back(Face::tri(a, b, c));
        m.faces.push_back(Face::tri(a, c, d));
      } else {
        m.faces.push_back(Face::quad(a, b, c, d));
      }
    }
  return m;
}

double rate(double coarse, double fine, double h_ratio = 2) { return std::log(coarse / fine) / std::log(h_ratio); }

// --- 1. Cylinder -----------------------------------------------------------------------------
//
// Open tubes of radius r = 0.7 with 6 bands of square-ish faces, quadrature level k = 1. Every
// ring is the same n-gon scaled so that the cross-section's limit curve has mean radius r.

/// The cross-section of `tube(around, ...)` is the periodic cubic B-spline of its ring polygon.
/// For a knot x returns {(|C(t)| - |x_xy|) / r, H + κ(t)/2} at the curve parameter t whose point
/// C(t) has the knot's polar angle (κ > 0 for the counter-clockwise ring, H < 0 outward).
/// rho: the ring polygon's radius.
std::pair<double, double> cross_section_residual(int around, double r, double rho, const KnotGeometry& G) {
  const double a = 2 * kPi / around;
  double theta = std::atan2(G.x.y(), G.x.x());
  if (theta < 0) theta += 2 * kPi;
  const int i = std::min(around - 1, static_cast<int>(theta / a));
  auto curve = [&](double t, Eigen::Vector2d& c, Eigen::Vector2d& d1, Eigen::Vector2d& d2) {
    const CubicBasis b = eval_cubic_bspline(t);
    c.setZero(), d1.setZero(), d2.setZero();
    for (int l = 0; l < 4; ++l) {
      const Eigen::Vector2d p(rho * std::cos((i - 1 + l) * a), rho * std::sin((i - 1 + l) * a));
      c += b.f[l] * p, d1 += b.d1[l] * p, d2 += b.d2[l] * p;
    }
  };
  // C(0) lies at angle i a and C(1) at (i + 1) a (symmetric control points): bisect on the angle.
  const Eigen::Vector2d u(std::cos(theta), std::sin(theta));
  double lo = 0, hi = 1;
  Eigen::Vector2d c, d1, d2;
  for (int it = 0; it < 60; ++it) {
    const double t = (lo + hi) / 2;
    curve(t, c, d1, d2);
    (c.x() * u.y() - c.y() * u.x() > 0 ? lo : hi) = t;
  }
  curve((lo + hi) / 2, c, d1, d2);
  const double kappa = (d1.x() * d2.y() - d1.y() * d2.x()) / std::pow(d1.norm(), 3);
  return {(c.norm() - std::hypot(G.x.x(), G.x.y())) / r, G.H + kappa / 2};
}

/// Identical rings give a generalised cylinder: the limit surface is the cubic B-spline of one
/// ring times a straight line (Catmull–Clark on a tensor grid is the bicubic B-spline; Loop's
/// box spline on the sheared valence-6 lattice sums along the lattice to the same univariate
/// cubic B-spline; the quad|tri junctions run along the axis, and the boundary rows' phantom
/// 2P0 − P1 repeats the ring). So H = −κ/2 and K = 0 at every knot, boundary strip included,
/// exactly. Measured worst (n = 16 / 64): quads radius 8e-16, H r 1.1e-13 / 1.8e-12,
/// K r² 1.6e-13 / 2.5e-12; hybrid radius 9e-16, H r 5.0e-13 / 8.1e-12, K r² 7.6e-13 / 1.2e-11.
/// Round-off grows like n² (the derivatives are in cell parameters, |x_s| ~ h/16, and b_ij are
/// differences of O(|X|) sums divided by g ~ |x_s|⁴); 1e-10 leaves a factor 8 at n = 64.
void check_exact_cylinder(bool hybrid) {
  const double r = 0.7;
  for (int around : {16, 64}) {
    const Surface s = surface_of(tube(around, 6, r, hybrid));
    const Evaluated e = evaluate(s, 1);
    const double rho = r / corpus::bspline_mean_radius(around);
    double worst_r = 0, worst_h = 0, worst_k = 0;
    for (const KnotGeometry& G : e.knots) {
      const auto [dr, dh] = cross_section_residual(around, r, rho, G);
      worst_r = std::max(worst_r, std::abs(dr));
      worst_h = std::max(worst_h, std::abs(dh) * r);
      worst_k = std::max(worst_k, std::abs(G.K) * r * r);
    }
    std::printf("[cylinder %s n=%d vs B-spline cross-section] radius %.2e  H r %.2e  K r^2 %.2e\n",
                hybrid ? "hybrid" : "quads", around, worst_r, worst_h, worst_k);
    EXPECT_LT(worst_r, 1e-10) << around;
    EXPECT_LT(worst_h, 1e-10) << around;
    EXPECT_LT(worst_k, 1e-10) << around;
  }
}

TEST(KnotGeometry, QuadCylinderIsExactlyTheBSplineCrossSectionTimesALine) { check_exact_cylinder(false); }
TEST(KnotGeometry, HybridCylinderIsExactlyTheBSplineCrossSectionTimesALine) { check_exact_cylinder(true); }

struct CylinderErrors {
  double h_max = 0;  // max |2r|H| − 1| over the knots of faces not touching a boundary ring
  double h_l2 = 0;   // its dA-weighted RMS
  double k_max = 0;  // max |K| r²
  bool h_negative = true;
};

CylinderErrors cylinder_errors(int around, bool hybrid) {
  const double r = 0.7;
  const Surface s = surface_of(tube(around, 6, r, hybrid));
  const Evaluated e = evaluate(s, 1);
  CylinderErrors out;
  double sum2 = 0, area = 0;
  for (int f = 0; f < e.table.num_elements; ++f) {
    const Face& face = s.topology.face(f);
    bool touches_boundary = false;
    for (int i = 0; i < face.size(); ++i) touches_boundary = touches_boundary || s.topology.on_boundary(face[i]);
    if (touches_boundary) continue;  // ENGINE.md §11: the boundary strip has the wrong curvature
    for (int q = e.table.knot_first[f]; q < e.table.knot_first[f + 1]; ++q) {
      const KnotGeometry& G = e.knots[q];
      const double err = std::abs(2 * r * std::abs(G.H) - 1);
      out.h_max = std::max(out.h_max, err);
      out.k_max = std::max(out.k_max, std::abs(G.K) * r * r);
      out.h_negative = out.h_negative && G.H < 0;
      sum2 += err * err * G.dA;
      area += G.dA;
    }
  }
  out.h_l2 = std::sqrt(sum2 / area);
  return out;
}

/// |H| 2r → 1 as n = 16, 32, 64 vertices around. Measured max |2r|H| − 1| (RMS):
///   quads   5.785e-3 (5.781e-3), 1.405e-3 (1.405e-3), 3.486e-4 (3.486e-4): rates 2.04, 2.01;
///   hybrid  6.139e-3 (5.798e-3), 1.492e-3 (1.409e-3), 3.703e-4 (3.498e-4): rates 2.04, 2.01.
/// Second order is the theory: the cubic B-spline of a regular n-gon reproduces cubics, so its
/// radius oscillates by O(h⁴) with period h and its curvature is off by O(h²) (max ≈ RMS: every
/// span is sampled at the same Gauss parameters). Bounds: rate > 1.8 per doubling and 4.5e-4
/// at n = 64 (the n = 32 value over 4, i.e. exact rate 2, is 3.5e-4 / 3.7e-4, plus 20 %).
/// K = 0 identically (a generalised cylinder, see above): max |K| r² 2.5e-12 (quads) and
/// 8.5e-12 (hybrid) at n = 64, against 1e-10.
void check_cylinder(bool hybrid) {
  const int arounds[] = {16, 32, 64};
  CylinderErrors err[3];
  for (int i = 0; i < 3; ++i) {
    err[i] = cylinder_errors(arounds[i], hybrid);
    std::printf("[cylinder %s n=%d] max|2r|H|-1| = %.3e  rms = %.3e  max|K|r^2 = %.3e\n", hybrid ? "hybrid" : "quads",
                arounds[i], err[i].h_max, err[i].h_l2, err[i].k_max);
    // Faces counter-clockwise seen from outside: outward normals, so H < 0 (the sphere's sign).
    EXPECT_TRUE(err[i].h_negative) << "n=" << arounds[i];
    EXPECT_LT(err[i].k_max, 1e-10) << "n=" << arounds[i];
  }
  for (int i = 0; i + 1 < 3; ++i) {
    const double p = rate(err[i].h_max, err[i + 1].h_max), p2 = rate(err[i].h_l2, err[i + 1].h_l2);
    std::printf("[cylinder %s] rate %d->%d: max %.2f  rms %.2f\n", hybrid ? "hybrid" : "quads", arounds[i],
                arounds[i + 1], p, p2);
    EXPECT_GT(p, 1.8) << arounds[i] << " -> " << arounds[i + 1];
    EXPECT_GT(p2, 1.8) << arounds[i] << " -> " << arounds[i + 1];
  }
  EXPECT_LT(err[2].h_max, 4.5e-4);
}

TEST(KnotGeometry, QuadCylinderMeanCurvatureConvergesToHalfInverseRadius) { check_cylinder(false); }
TEST(KnotGeometry, HybridCylinderMeanCurvatureConvergesToHalfInverseRadius) { check_cylinder(true); }

// --- 2. Sphere -------------------------------------------------------------------------------
//
// Closed meshes refined L times with subdivide(), the control points of every level pushed onto
// the unit sphere, quadrature level k = 1. The limit surface lies O(h²) inside the sphere of
// its control points, so area and volume converge at second order; ∫H² dA is scale-invariant
// and its excess over 4π is ∫(H² − K) dA (up to the Gauss–Bonnet quadrature error, <= 1e-5
// relative here), which measures the non-umbilic part.

struct SphereErrors {
  double umbilic = 0;      // ∫(H² − K) dA / ∫H² dA
  double willmore = 0;     // (∫H² dA − 4π) / 4π (signed: >= 0 by the Willmore inequality)
  double area = 0;         // |area − 4π| / 4π
  double volume = 0;       // |volume − 4π/3| / (4π/3)
  double min_deficit = 0;  // min over knots of (H² − K) / H²
  bool h_negative = true;
};

SphereErrors sphere_errors(const ControlMesh& m, int levels) {
  const Surface s = refined(m, levels, true);
  const Evaluated e = evaluate(s, 1);
  SphereErrors out;
  double deficit = 0;
  out.min_deficit = 1e300;
  for (const KnotGeometry& G : e.knots) {
    deficit += (G.H * G.H - G.K) * G.dA;
    out.min_deficit = std::min(out.min_deficit, (G.H * G.H - G.K) / (G.H * G.H));
    out.h_negative = out.h_negative && G.H < 0;
  }
  out.umbilic = deficit / e.metrics.willmore_energy;
  out.willmore = (e.metrics.willmore_energy - 4 * kPi) / (4 * kPi);
  out.area = std::abs(e.metrics.area - 4 * kPi) / (4 * kPi);
  out.volume = std::abs(e.metrics.volume.value() - 4 * kPi / 3) / (4 * kPi / 3);
  return out;
}

struct SphereCase {
  const char* name;
  int first_level;        // levels first_level .. first_level + 3
  double umbilic_rate;    // lower bound of the last step's rate of umbilic and willmore
  double bound[4];        // umbilic, willmore, area, volume at the finest level
};

void check_sphere(const SphereCase& c) {
  const ControlMesh m = corpus::by_name(c.name);
  SphereErrors err[4];
  for (int i = 0; i < 4; ++i) {
    err[i] = sphere_errors(m, c.first_level + i);
    std::printf("[sphere %s L=%d] umbilic %.3e  W %.3e  area %.3e  volume %.3e  min (H^2-K)/H^2 %.3e\n", c.name,
                c.first_level + i, err[i].umbilic, err[i].willmore, err[i].area, err[i].volume, err[i].min_deficit);
    EXPECT_TRUE(err[i].h_negative) << c.name;  // outward normals on a convex surface: H < 0
    // H² − K = (k1 − k2)²/4 >= 0 pointwise; the two expressions' relative round-off is ~1e-15
    // (measured min −6.6e-16 on the icosahedron, which has exactly umbilic spots).
    EXPECT_GT(err[i].min_deficit, -1e-12) << c.name;
    // Willmore inequality ∫H² dA >= 4π; the quadrature error is 100× below the excess.
    EXPECT_GT(err[i].willmore, 0) << c.name;
  }
  for (int i = 0; i + 1 < 4; ++i) {
    const double r[4] = {rate(err[i].umbilic, err[i + 1].umbilic), rate(err[i].willmore, err[i + 1].willmore),
                         rate(err[i].area, err[i + 1].area), rate(err[i].volume, err[i + 1].volume)};
    std::printf("[sphere %s] rates L=%d->%d: umbilic %.2f  W %.2f  area %.2f  volume %.2f\n", c.name,
                c.first_level + i, c.first_level + i + 1, r[0], r[1], r[2], r[3]);
    for (double p : r) EXPECT_GT(p, 0.5) << c.name << " L=" << c.first_level + i;  // falls at every step
    if (i == 2) {
      EXPECT_GT(r[0], c.umbilic_rate) << c.name;
      EXPECT_GT(r[1], c.umbilic_rate) << c.name;
      EXPECT_GT(r[2], 1.9) << c.name;  // O(h²) shrink
      EXPECT_GT(r[3], 1.9) << c.name;
    }
  }
  const SphereErrors& f = err[3];
  EXPECT_LT(f.umbilic, c.bound[0]) << c.name;
  EXPECT_LT(f.willmore, c.bound[1]) << c.name;
  EXPECT_LT(f.area, c.bound[2]) << c.name;
  EXPECT_LT(f.volume, c.bound[3]) << c.name;
  // A radial shrink by δ gives area 4π(1 − δ)² and volume (4π/3)(1 − δ)³: errors 2δ and 3δ.
  // Measured ratio 1.498 (cube), 1.500 (icosahedron), 1.499 (hybrid_sphere).
  EXPECT_NEAR(f.volume / f.area, 1.5, 0.05) << c.name;
}

// Measured (relative errors; L = refinement level):
//   L        umbilic   W−4π      area      volume
//   1        1.136e-2  1.084e-2  2.993e-1  4.140e-1
//   2        7.042e-3  6.985e-3  8.560e-2  1.260e-1
//   3        1.561e-3  1.545e-3  2.227e-2  3.327e-2
//   4        2.847e-4  2.816e-4  5.629e-3  8.435e-3
//   rates    0.69 2.17 2.45 | 0.63 2.18 2.46 | 1.81 1.94 1.98 | 1.72 1.92 1.98
// The umbilic deficit comes from the valence-3 extraordinary vertices: O(1) anisotropy of the
// curvature in O(h²) of area, so second order (a bit better here, still pre-asymptotic).
// Bounds: 1.5× the measured values at L = 4.
TEST(KnotGeometry, SphereFromCubeIsUmbilicWithUnitSphereMeasures) {
  check_sphere({"cube", 1, 1.8, {4.5e-4, 4.5e-4, 8.5e-3, 1.3e-2}});
}

//   1        4.778e-3  2.929e-3  1.656e-1  2.382e-1
//   2        1.888e-3  1.483e-3  4.454e-2  6.618e-2
//   3        4.364e-4  3.516e-4  1.136e-2  1.701e-2
//   4        9.192e-5  7.450e-5  2.856e-3  4.283e-3
//   rates    1.34 2.11 2.25 | 0.98 2.08 2.24 | 1.89 1.97 1.99 | 1.85 1.96 1.99
TEST(KnotGeometry, SphereFromIcosahedronIsUmbilicWithUnitSphereMeasures) {
  check_sphere({"icosahedron", 1, 1.8, {1.4e-4, 1.2e-4, 4.3e-3, 6.5e-3}});
}

//   0        1.508e-2  1.467e-2  1.820e-1  2.613e-1
//   1        4.833e-3  4.734e-3  4.928e-2  7.322e-2
//   2        1.398e-3  1.379e-3  1.260e-2  1.887e-2
//   3        4.949e-4  4.922e-4  3.171e-3  4.754e-3
//   rates    1.64 1.79 1.50 | 1.63 1.78 1.49 | 1.88 1.97 1.99 | 1.84 1.96 1.99
// (Further levels, not run here: umbilic 2.109e-4 at L = 4, 9.906e-5 at L = 5, rates 1.23, 1.09.)
// The hybrid umbilic deficit is only FIRST order: it sits in the strip of faces along the
// quad/triangle junctions, where H² − K stays ~1.5e-2 (|k1 − k2| ≈ 0.24 on the unit sphere) at
// every level while the strip's area halves. Stam & Loop's scheme is C1 but not C2 across a
// quad/triangle boundary (bounded, discontinuous curvature; Stam & Loop 2003 prove that no C2
// rule exists there, Schaefer & Warren 2005 fix it by "unzipping"). Area and volume keep
// second order. Bounds: rate > 1.2 at L = 2 -> 3, 1.5× the measured values at L = 3.
TEST(KnotGeometry, SphereFromHybridSphereIsUmbilicWithUnitSphereMeasures) {
  check_sphere({"hybrid_sphere", 0, 1.2, {7.5e-4, 7.5e-4, 4.8e-3, 7.2e-3}});
}

// --- 3. Gauss–Bonnet -------------------------------------------------------------------------
//
// ∫K dA = 2πχ holds exactly for the limit surface; what remains is the quadrature error of
// level k. Away from extraordinary vertices the integrand is a smooth rational function of the
// patch parameters and the degree-3 rules converge like h⁴ (×16 per level, see the perturbed
// torus); next to an extraordinary vertex of valence n it falls like λ_n^{2k} (ENGINE.md §4:
// ×6 per level at Catmull–Clark valence 3, ~×4.5 at Loop valence 5).

struct GaussBonnetCase {
  const char* name;
  double bound2, bound4;  // |∫K dA − 4π| at k = 2 and k = 4 (1.5× measured)
};

// Measured ∫K dA − 4π, k = 0 .. 4:
//   cube              −5.124e-1 −1.652e-2 −5.666e-3 −1.073e-3 −1.789e-4   (k 3->4: ×6.0)
//   icosahedron       −3.404e-1 −8.888e-2 −2.306e-2 −5.380e-3 −1.191e-3   (×3.9, ×4.3, ×4.5)
//   triangular_prism  −3.236e+0 −2.713e-2 −1.516e-3 +3.180e-5 −2.578e-5   (crosses zero)
//   hybrid_sphere     −8.297e-2 −8.242e-3 +5.756e-4 +4.345e-4 +1.276e-4   (crosses zero)
//   cube_split_faces  −6.037e-1 −4.122e-2 −1.143e-2 −2.230e-3 −4.164e-4   (×5.1, ×5.4)
// Bounds: |error| < 1 % of 4π at k = 1 (worst 0.71 %, icosahedron), 1.5× measured at k = 2 and
// k = 4, and |error| decreasing from k = 1 to 4 (the runs total 0.3 s).
TEST(KnotGeometry, GaussBonnetOnGenusZeroCorpusMeshes) {
  const GaussBonnetCase cases[] = {{"cube", 8.5e-3, 2.7e-4},
                                   {"icosahedron", 3.5e-2, 1.8e-3},
                                   {"triangular_prism", 2.3e-3, 4e-5},
                                   {"hybrid_sphere", 8.7e-4, 1.9e-4},
                                   {"cube_split_faces", 1.7e-2, 6.3e-4}};
  for (const GaussBonnetCase& c : cases) {
    const Surface s = surface_of(corpus::by_name(c.name));
    ASSERT_TRUE(is_closed(s.topology)) << c.name;
    double err[5];
    for (int k = 0; k <= 4; ++k) {
      const Evaluated e = evaluate(s, k);
      err[k] = e.metrics.total_gaussian_curvature - 4 * kPi;
      std::printf("[gauss-bonnet %s k=%d] ∫K dA - 4π = %+.3e\n", c.name, k, err[k]);
    }
    EXPECT_LT(std::abs(err[1]), 0.01 * 4 * kPi) << c.name;
    EXPECT_LT(std::abs(err[2]), c.bound2) << c.name;
    EXPECT_LT(std::abs(err[4]), c.bound4) << c.name;
    for (int k = 1; k < 4; ++k) EXPECT_LT(std::abs(err[k + 1]), std::abs(err[k])) << c.name << " k=" << k;
  }
}

/// Adds a deterministic offset in [−amp/2, amp/2) to every coordinate.
ControlMesh jittered(ControlMesh m, double amp) {
  std::uint32_t seed = 1;
  for (int v = 0; v < m.num_vertices(); ++v)
    for (int c = 0; c < 3; ++c) {
      seed = seed * 1103515245u + 12345u;
      m.positions(v, c) += amp * ((seed >> 8) / 16777216.0 - 0.5);
    }
  return m;
}

// Tori 16 × 8 (R = 1, r = 0.4), χ = 0. Measured ∫K dA, k = 0 .. 3 (∫|K| dA ≈ 25.1–25.4, 8π = 25.13):
//   quads              1.1e-13   3.3e-13   1.2e-12   5.0e-12   (symmetric: cancels to round-off)
//   quads, jittered   +1.232e-2 +7.780e-4 +4.817e-5 +3.007e-6  (×15.8, ×16.2, ×16.0: h⁴)
//   hybrid            +2.678e-3 −1.956e-4 −5.196e-5 −1.026e-5  (×3.8, ×5.1)
//   hybrid, jittered  +5.932e-3 +1.258e-4 −1.819e-5 −4.592e-6  (×6.9, ×4.0)
// The hybrid tori converge more slowly because the curvature jumps across the quad/triangle
// junctions (see the hybrid sphere). Bounds: |∫K dA| < 2e-5 at k = 3 (< 1e-6 of ∫|K| dA;
// worst measured 1.03e-5), decreasing from k = 1 on by ×2 per level at least, and ×12 per level
// (rate > 3.5) for the jittered quad torus, whose integrand is smooth.
TEST(KnotGeometry, GaussBonnetOnTori) {
  for (bool hybrid : {false, true})
    for (double amp : {0.0, 0.05}) {
      const Surface s = surface_of(jittered(torus(16, 8, 1.0, 0.4, hybrid), amp));
      ASSERT_TRUE(is_closed(s.topology));
      double err[4];
      for (int k = 0; k <= 3; ++k) {
        const Evaluated e = evaluate(s, k);
        err[k] = e.metrics.total_gaussian_curvature;
        double abs_k = 0;
        for (const KnotGeometry& G : e.knots) abs_k += std::abs(G.K) * G.dA;
        std::printf("[gauss-bonnet torus %s amp=%.2f k=%d] ∫K dA = %+.3e  (∫|K| dA = %.3f)\n",
                    hybrid ? "hybrid" : "quads", amp, k, err[k], abs_k);
      }
      const std::string what = std::string(hybrid ? "hybrid" : "quads") + " amp=" + std::to_string(amp);
      EXPECT_LT(std::abs(err[3]), 2e-5) << what;
      if (!hybrid && amp == 0) continue;  // at round-off already
      for (int k = 1; k < 3; ++k) EXPECT_LT(std::abs(err[k + 1]), std::abs(err[k]) / 2) << what << " k=" << k;
      if (!hybrid) {
        for (int k = 0; k < 3; ++k) EXPECT_GT(rate(std::abs(err[k]), std::abs(err[k + 1])), 3.5) << what << " k=" << k;
      }
    }
}

// --- 4. Planar sheets ------------------------------------------------------------------------

/// Twice the signed area of face f projected to the xy plane.
double signed_xy_area(const ControlMesh& m, const Face& f) {
  double a = 0;
  for (int i = 0; i < f.size(); ++i) {
    const int p = f[i], q = f[(i + 1) % f.size()];
    a += m.positions(p, 0) * m.positions(q, 1) - m.positions(q, 0) * m.positions(p, 1);
  }
  return a;
}

// Every open corpus mesh whose faces stay counter-clockwise when z is set to 0 (54 sheets: quad,
// triangle and hybrid grids and disks with extraordinary, mixed, crease, dart and corner
// vertices), at k = 0 and 1. Measured worst over all: |H| = |K| = 0 exactly (every z-component
// is a sum of zeros), |n − e_z| 8.9e-16 (the normalisation's rounding).
TEST(KnotGeometry, PlanarSheetsAreFlatWithUpwardNormal) {
  int tested = 0;
  double all_h = 0, all_k = 0, all_n = 0;
  for (auto [name, mesh] : corpus::all()) {
    mesh.positions.col(2).setZero();
    bool sheet = true;
    for (const Face& f : mesh.faces) sheet = sheet && signed_xy_area(mesh, f) > 0;
    if (!sheet) continue;  // closed meshes, or sheets folded by the projection
    const Surface s = surface_of(mesh);
    if (is_closed(s.topology)) continue;
    for (int k : {0, 1}) {
      const Evaluated e = evaluate(s, k);
      double worst_h = 0, worst_k = 0, worst_n = 0;
      for (const KnotGeometry& G : e.knots) {
        worst_h = std::max(worst_h, std::abs(G.H));
        worst_k = std::max(worst_k, std::abs(G.K));
        worst_n = std::max(worst_n, (G.n - Eigen::Vector3d::UnitZ()).norm());
      }
      // z = 0 in every control point: x_ss, x_st, x_tt lie in the plane, n = ±e_z exactly, so
      // b_ij = 0 and H = K = 0 up to round-off.
      EXPECT_LT(worst_h, 1e-12) << name << " k=" << k;
      EXPECT_LT(worst_k, 1e-12) << name << " k=" << k;
      // Counter-clockwise faces seen from +z: n = +e_z at every knot, also in the inverted
      // triangle cells (a point reflection keeps the orientation).
      EXPECT_LT(worst_n, 1e-12) << name << " k=" << k;
      all_h = std::max(all_h, worst_h), all_k = std::max(all_k, worst_k), all_n = std::max(all_n, worst_n);
    }
    ++tested;
  }
  std::printf("[planar] %d sheets tested: max |H| %.1e  |K| %.1e  |n - e_z| %.1e\n", tested, all_h, all_k, all_n);
  EXPECT_GE(tested, 20);
}

// --- 5. Orientation --------------------------------------------------------------------------

ControlMesh flipped(ControlMesh m) {
  for (Face& f : m.faces) std::reverse(f.v.begin(), f.v.begin() + f.size());
  return m;
}

// Reversing every face reverses x_s × x_t, so n and H change sign while the limit surface, its
// knots (both rules are symmetric under a reversal of the face's corners), H², K and dA do not.
// The two tables parametrise each face differently, so the agreement is up to round-off only.
// Measured worst differences over hybrid_sphere, cube_split_faces, hybrid_sheet_6x4_perturbed
// and a hybrid catenoid tube (k = 1; |H| <= 3.6, |K| <= 13): knot positions 5e-16, n 3e-14,
// H 4.7e-13, H² 1.1e-12 (the sheet), K 1.2e-12 (the catenoid: its cell-parameter tangents are ~h/16 = 0.03,
// so b_ij, differences of O(|X|) sums, lose ~3 digits more than x), dA 3e-14 relative.
// Bounds: 1e-12 for n, H, dA (relative) and the totals (relative), 1e-11 for H² and K.
TEST(KnotGeometry, FlippingOrientationFlipsNormalAndMeanCurvatureOnly) {
  const std::vector<ControlMesh> meshes = {corpus::by_name("hybrid_sphere"), corpus::by_name("cube_split_faces"),
                                           corpus::by_name("hybrid_sheet_6x4_perturbed"),
                                           corpus::catenoid_tube(12, 4, 1.0, 0.5, true)};
  for (std::size_t c = 0; c < meshes.size(); ++c) {
    const Surface a = surface_of(meshes[c]), b = surface_of(flipped(meshes[c]));
    const Evaluated ea = evaluate(a, 1), eb = evaluate(b, 1);
    ASSERT_EQ(ea.knots.size(), eb.knots.size());
    double worst_x = 0, worst_n = 0, worst_h = 0, worst_h2 = 0, worst_k = 0, worst_da = 0;
    for (const KnotGeometry& G : ea.knots) {
      // Same knots in another order: match by position, brute force (at most ~1000 knots).
      double best = 1e300;
      int match = -1;
      for (int j = 0; j < static_cast<int>(eb.knots.size()); ++j) {
        const double d = (eb.knots[j].x - G.x).norm();
        if (d < best) best = d, match = j;
      }
      const KnotGeometry& F = eb.knots[match];
      worst_x = std::max(worst_x, best);
      worst_n = std::max(worst_n, (F.n + G.n).norm());
      worst_h = std::max(worst_h, std::abs(F.H + G.H));
      worst_h2 = std::max(worst_h2, std::abs(F.H * F.H - G.H * G.H));
      worst_k = std::max(worst_k, std::abs(F.K - G.K));
      worst_da = std::max(worst_da, std::abs(F.dA - G.dA) / G.dA);
    }
    std::printf("[flip %zu] x %.1e  n %.1e  H %.1e  H^2 %.1e  K %.1e  dA %.1e  area %.1e\n", c, worst_x, worst_n,
                worst_h, worst_h2, worst_k, worst_da, std::abs(ea.metrics.area - eb.metrics.area));
    EXPECT_LT(worst_x, 1e-12) << c;
    EXPECT_LT(worst_n, 1e-12) << c;
    EXPECT_LT(worst_h, 1e-12) << c;
    EXPECT_LT(worst_h2, 1e-11) << c;
    EXPECT_LT(worst_k, 1e-11) << c;
    EXPECT_LT(worst_da, 1e-12) << c;
    EXPECT_NEAR(ea.metrics.area, eb.metrics.area, 1e-12 * ea.metrics.area) << c;
    EXPECT_NEAR(ea.metrics.willmore_energy, eb.metrics.willmore_energy, 1e-12 * ea.metrics.willmore_energy) << c;
    EXPECT_NEAR(ea.metrics.total_gaussian_curvature, eb.metrics.total_gaussian_curvature, 1e-11) << c;
    EXPECT_EQ(ea.metrics.volume.has_value(), eb.metrics.volume.has_value()) << c;
    if (ea.metrics.volume && eb.metrics.volume) {
      // (1/3)∫x·n dA changes sign with n: inward normals enclose a negative volume.
      EXPECT_NEAR(*ea.metrics.volume, -*eb.metrics.volume, 1e-12 * std::abs(*ea.metrics.volume)) << c;
    }
  }
}


/// Threads split the elements; each knot is computed by the same arithmetic, so the geometry is
/// bitwise the same, and a degenerate knot is reported as the serial loop would (the first).
TEST(KnotGeometry, ThreadsGiveTheSameGeometryAndTheSameFirstError) {
  const ControlMesh m = corpus::polar_disk(24, 6, 1.0);
  const Topology t = build_topology(m);
  const BasisTable table = build_basis_table(t, 1);
  std::vector<KnotGeometry> one, three;
  evaluate_knot_geometry(table, m.positions, one);
  evaluate_knot_geometry(table, m.positions, three, 3);
  ASSERT_EQ(one.size(), three.size());
  for (std::size_t q = 0; q < one.size(); ++q) {
    ASSERT_EQ(one[q].x, three[q].x) << q;
    ASSERT_EQ(one[q].n, three[q].n) << q;
    ASSERT_EQ(one[q].H, three[q].H) << q;
    ASSERT_EQ(one[q].dA, three[q].dA) << q;
  }
  // Collapse the outer three rings to a point: the elements there (late in the order) degenerate.
  Points X = m.positions;
  for (int v = m.num_vertices() - 3 * 24; v < m.num_vertices(); ++v) X.row(v).setZero();
  auto error = [&](int threads) {
    std::vector<KnotGeometry> g;
    try {
      evaluate_knot_geometry(table, X, g, threads);
    } catch (const NumericalError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string serial = error(1);
  EXPECT_NE(serial, "no error");
  EXPECT_EQ(error(2), serial);
  EXPECT_EQ(error(5), serial);
}

}  // namespace
}  // namespace subflow
