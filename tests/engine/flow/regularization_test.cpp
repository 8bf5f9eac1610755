// Tangential mesh regularisation (seed §4, ENGINE.md §7, §10 item 7).
#include "engine/flow/regularization.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <random>
#include <vector>

#include "engine/core/errors.h"
#include "engine/mesh/build_topology.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

using Vec3 = Eigen::Vector3d;

/// Deterministic uniform numbers in [lo, hi) (mt19937's sequence is fixed by the standard).
class Random {
 public:
  explicit Random(std::uint32_t seed) : gen_(seed) {}
  double uniform(double lo, double hi) { return lo + (hi - lo) * (static_cast<double>(gen_()) / 4294967296.0); }

 private:
  std::mt19937 gen_;
};

/// Moves every vertex flagged free by uniform offsets in [-d, d] in x and y.
void jitter_in_plane(Points& X, const std::vector<char>& fixed, double d, std::uint32_t seed) {
  Random rng(seed);
  for (int v = 0; v < X.rows(); ++v) {
    const double dx = rng.uniform(-d, d), dy = rng.uniform(-d, d);
    if (fixed[v]) continue;
    X(v, 0) += dx;
    X(v, 1) += dy;
  }
}

// The curved test surface z = f(x, y) = 0.3 sin(x) cos(y): its normal curvatures are bounded by
// the Hessian's spectral norm, 0.3 (|sin x cos y| + |cos x sin y|) ≤ 0.3.
constexpr double kAmplitude = 0.3;
double height(double x, double y) { return kAmplitude * std::sin(x) * std::cos(y); }

struct Sheet {
  ControlMesh mesh;
  Topology topology;
  std::vector<char> fixed;
  double h = 0;  // grid spacing
};

Sheet make_sheet(ControlMesh mesh, double h) {
  Sheet s{std::move(mesh), {}, {}, h};
  s.topology = build_topology(s.mesh);
  s.fixed = fixed_vertices(s.topology);
  return s;
}

/// Hybrid sheet on [0, 2π]², interior jittered in the plane by ±0.3 h, then lifted onto z = f.
Sheet curved_sheet(int n, std::uint32_t seed) {
  const double size = 2 * std::numbers::pi;
  Sheet s = make_sheet(corpus::hybrid_sheet(n, n, size), size / n);
  jitter_in_plane(s.mesh.positions, s.fixed, 0.3 * s.h, seed);
  for (int v = 0; v < s.mesh.num_vertices(); ++v) s.mesh.positions(v, 2) = height(s.mesh.positions(v, 0), s.mesh.positions(v, 1));
  return s;
}

/// E of the seed, computed here independently: ½ Σ_{i moving} Σ_{j ∈ N(i)} (l_ij − a)².
double seed_energy(const Topology& t, const Points& X, const std::vector<char>& fixed, double a) {
  double E = 0;
  for (int i = 0; i < t.num_vertices(); ++i) {
    if (fixed[i]) continue;
    t.for_each_edge(i, [&](int, int j) {
      const double d = (X.row(i) - X.row(j)).norm() - a;
      E += 0.5 * d * d;
    });
  }
  return E;
}

/// F = ½ Σ (l_e − a)² over the edges touching a moving vertex, each once: the functional the
/// split scheme decreases for every τ (Eyre's convex-concave splitting, see the header).
double edge_energy(const Topology& t, const Points& X, const std::vector<char>& fixed, double a) {
  double F = 0;
  for (int e = 0; e < t.num_edges(); ++e) {
    const auto [i, j] = t.edge_vertices(e);
    if (fixed[i] && fixed[j]) continue;
    const double d = (X.row(i) - X.row(j)).norm() - a;
    F += 0.5 * d * d;
  }
  return F;
}

/// l_min over the edges touching a moving vertex.
double min_length(const Topology& t, const Points& X, const std::vector<char>& fixed) {
  double lo = 1e300;
  for (int e = 0; e < t.num_edges(); ++e) {
    const auto [i, j] = t.edge_vertices(e);
    if (!(fixed[i] && fixed[j])) lo = std::min(lo, (X.row(i) - X.row(j)).norm());
  }
  return lo;
}

/// l_max − l_min over the edges touching a moving vertex.
double spread(const Topology& t, const Points& X, const std::vector<char>& fixed) {
  double lo = 1e300, hi = 0;
  for (int e = 0; e < t.num_edges(); ++e) {
    const auto [i, j] = t.edge_vertices(e);
    if (fixed[i] && fixed[j]) continue;
    const double l = (X.row(i) - X.row(j)).norm();
    lo = std::min(lo, l);
    hi = std::max(hi, l);
  }
  return hi - lo;
}

RegularizationOptions options(double tau, int iterations) {
  RegularizationOptions o;
  o.enabled = true;
  o.time_step = tau;
  o.max_iterations = iterations;
  return o;
}

/// Positions after k iterations from X0, for k = 0..K (each run from a fresh copy, so every run
/// uses the same target a; the runs are deterministic, so they trace one trajectory).
std::vector<Points> trajectory(const Sheet& s, double tau, int K) {
  std::vector<Points> out{s.mesh.positions};
  for (int k = 1; k <= K; ++k) {
    Points X = s.mesh.positions;
    regularize(s.topology, X, s.fixed, options(tau, k));
    out.push_back(X);
  }
  return out;
}

bool bitwise_equal(const Points& a, const Points& b) {
  return a.rows() == b.rows() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

// --- Target edge length --------------------------------------------------------------------

TEST(RegularizationTarget, QuadGridGivesItsEdgeLength) {
  const Sheet s = make_sheet(corpus::quad_grid(5, 5, 2.0), 0.4);
  EXPECT_NEAR(target_edge_length(s.topology, s.mesh.positions), 0.4, 1e-15);
  // Moved rigidly in space: the same.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  Points Y = (s.mesh.positions * R.transpose()).rowwise() + Eigen::RowVector3d(5, -3, 2);
  EXPECT_NEAR(target_edge_length(s.topology, Y), 0.4, 1e-14);
  // Stretched to 2h by h: the side of the square of equal area, √2 h (quad area formula).
  Y = s.mesh.positions;
  Y.col(0) *= 2.0;
  EXPECT_NEAR(target_edge_length(s.topology, Y), std::sqrt(2.0) * 0.4, 1e-15);
}

TEST(RegularizationTarget, EquilateralTriangleLatticeGivesItsEdgeLength) {
  // tri_grid is the valence-6 lattice on a square grid; the shear (x − y/2, √3/2 y) makes every
  // edge (including the rising diagonals) of length h.
  Sheet s = make_sheet(corpus::tri_grid(6, 6, 1.2), 0.2);
  Points& X = s.mesh.positions;
  X.col(0) -= 0.5 * X.col(1);
  X.col(1) *= std::sqrt(3.0) / 2;
  for (int e = 0; e < s.topology.num_edges(); ++e) {
    const auto [i, j] = s.topology.edge_vertices(e);
    ASSERT_NEAR((X.row(i) - X.row(j)).norm(), 0.2, 1e-15);
  }
  EXPECT_NEAR(target_edge_length(s.topology, X), 0.2, 1e-15);
}

TEST(RegularizationTarget, HybridSheetAveragesTheTwoTerms) {
  const double h = 0.2;
  const Sheet s = make_sheet(corpus::hybrid_sheet(6, 6, 1.2), h);
  // Squares of side h (term h) and right triangles of area h²/2 (term 2·3^(−1/4)·√(h²/2)).
  const double quad_term = h, tri_term = 2 * std::pow(3.0, -0.25) * std::sqrt(h * h / 2);
  const double a = target_edge_length(s.topology, s.mesh.positions);
  EXPECT_NEAR(a, 0.5 * (quad_term + tri_term), 1e-15);
  EXPECT_GT(tri_term - quad_term, 0.01);  // the two terms differ, so the average is a real check
}

// --- Planar sheet --------------------------------------------------------------------------

TEST(RegularizationPlanar, JitteredSheetStaysPlanarEvensOutAndLowersEnergy) {
  const int n = 12;
  Sheet s = make_sheet(corpus::hybrid_sheet(n, n, 1.0), 1.0 / n);
  jitter_in_plane(s.mesh.positions, s.fixed, 0.3 * s.h, 7);
  const double a = target_edge_length(s.topology, s.mesh.positions);
  const std::vector<Points> X = trajectory(s, 0.2, 10);

  Points Y = s.mesh.positions;
  const RegularizationResult r = regularize(s.topology, Y, s.fixed, options(0.2, 10));
  EXPECT_TRUE(bitwise_equal(Y, X.back()));  // the trajectory is the same run
  EXPECT_GT(r.iterations, 0);
  EXPECT_NEAR(r.energy_before, seed_energy(s.topology, X.front(), s.fixed, a), 1e-12);
  EXPECT_NEAR(r.energy_after, seed_energy(s.topology, X.back(), s.fixed, a), 1e-12);
  EXPECT_NEAR(r.spread_before, spread(s.topology, X.front(), s.fixed), 1e-15);
  EXPECT_NEAR(r.spread_after, spread(s.topology, X.back(), s.fixed), 1e-15);
  EXPECT_LE(r.solver_residual, 1e-10);
  std::printf("[ planar   ] spread %.4f -> %.4f (h = %.4f), E %.3e -> %.3e, %d iterations (%s), last solve %d its, res %.1e\n",
              r.spread_before, r.spread_after, s.h, r.energy_before, r.energy_after, r.iterations, r.stop.c_str(),
              r.solver_iterations, r.solver_residual);

  double max_z = 0;
  for (const Points& Xk : X) max_z = std::max(max_z, Xk.col(2).cwiseAbs().maxCoeff());
  EXPECT_LT(max_z, 1e-12);
  EXPECT_LT(r.spread_after, 0.75 * r.spread_before);
  for (int k = 1; k < static_cast<int>(X.size()); ++k) {
    const double E0 = seed_energy(s.topology, X[k - 1], s.fixed, a), E1 = seed_energy(s.topology, X[k], s.fixed, a);
    if (k <= r.iterations) {
      EXPECT_LT(E1, E0) << "iteration " << k;
    } else {
      EXPECT_EQ(E1, E0) << "after the stop, iteration " << k;
    }
  }
}

// --- Stop rule -----------------------------------------------------------------------------

TEST(RegularizationStop, RegularMeshesAreLeftAloneBitForBit) {
  std::vector<Sheet> sheets;
  sheets.push_back(make_sheet(corpus::quad_grid(6, 6, 1.0), 1.0 / 6));
  sheets.push_back(make_sheet(corpus::tri_grid(6, 6, 1.0), 1.0 / 6));  // edges h and √2 h
  sheets.push_back(make_sheet(corpus::hybrid_sheet(6, 6, 1.0), 1.0 / 6));
  for (Sheet& s : sheets) {
    // Curved, so that an iteration would move the vertices if it were run.
    for (int v = 0; v < s.mesh.num_vertices(); ++v) s.mesh.positions(v, 2) = 0.05 * std::sin(3 * s.mesh.positions(v, 0));
    ASSERT_LT(spread(s.topology, s.mesh.positions, s.fixed), 0.5 * 0.99 * s.h);
    Points X = s.mesh.positions;
    const RegularizationResult r = regularize(s.topology, X, s.fixed, options(0.5, 10));
    EXPECT_EQ(r.stop, "regular");
    EXPECT_EQ(r.iterations, 0);
    EXPECT_EQ(r.energy_before, r.energy_after);
    EXPECT_TRUE(bitwise_equal(X, s.mesh.positions));
  }
}

TEST(RegularizationStop, RunStopsAsRegularOnceTheSeedRuleHolds) {
  // Mild jitter of a quad grid: irregular at first, regular after a few iterations.
  Sheet s = make_sheet(corpus::quad_grid(8, 8, 1.0), 1.0 / 8);
  jitter_in_plane(s.mesh.positions, s.fixed, 0.2 * s.h, 3);
  ASSERT_GE(spread(s.topology, s.mesh.positions, s.fixed), 0.5 * 0.5 * s.h);
  Points X = s.mesh.positions;
  const RegularizationResult r = regularize(s.topology, X, s.fixed, options(0.5, 50));
  EXPECT_EQ(r.stop, "regular");
  EXPECT_GT(r.iterations, 0);
  EXPECT_LT(r.spread_after, 0.5 * min_length(s.topology, X, s.fixed));
  // One iteration fewer and the rule did not hold yet.
  Points Z = s.mesh.positions;
  regularize(s.topology, Z, s.fixed, options(0.5, r.iterations - 1));
  EXPECT_GE(spread(s.topology, Z, s.fixed), 0.5 * min_length(s.topology, Z, s.fixed));
}

TEST(RegularizationStop, MaxIterationsAndStalled) {
  Sheet s = make_sheet(corpus::hybrid_sheet(10, 10, 1.0), 0.1);
  jitter_in_plane(s.mesh.positions, s.fixed, 0.3 * s.h, 11);
  Points X = s.mesh.positions;
  const RegularizationResult few = regularize(s.topology, X, s.fixed, options(0.05, 2));
  EXPECT_EQ(few.stop, "max_iterations");
  EXPECT_EQ(few.iterations, 2);
  // The right-triangle half cannot be made regular by the seed's rule: E levels off.
  X = s.mesh.positions;
  const RegularizationResult many = regularize(s.topology, X, s.fixed, options(1.0, 500));
  EXPECT_EQ(many.stop, "stalled");
  EXPECT_LT(many.iterations, 500);
  X = s.mesh.positions;
  const RegularizationResult none = regularize(s.topology, X, s.fixed, options(1.0, 0));
  EXPECT_EQ(none.stop, "max_iterations");
  EXPECT_TRUE(bitwise_equal(X, s.mesh.positions));
}

// --- Fixed vertices ------------------------------------------------------------------------

TEST(RegularizationFixed, SharpCurveDartAndFlaggedVerticesNeverMove) {
  // Boundary, an inner crease from the boundary ending in a dart, extra jitter inside.
  Sheet s = make_sheet(corpus::by_name("hybrid_sheet_6x4_dart"), 1.0 / 6);
  int darts = 0, non_smooth = 0;
  for (int v = 0; v < s.topology.num_vertices(); ++v) {
    const bool smooth = s.topology.kind(v) == VertexKind::Smooth;
    darts += s.topology.kind(v) == VertexKind::Dart;
    non_smooth += !smooth;
    EXPECT_EQ(s.fixed[v] != 0, !smooth) << "vertex " << v;
  }
  ASSERT_EQ(darts, 1);
  jitter_in_plane(s.mesh.positions, s.fixed, 0.25 * s.h, 5);
  // Also fix two smooth vertices by flag alone.
  std::vector<char> fixed = s.fixed;
  int flagged = 0;
  for (int v = 0; v < s.topology.num_vertices() && flagged < 2; ++v)
    if (!fixed[v] && v % 3 == 0) {
      fixed[v] = 1;
      ++flagged;
    }
  ASSERT_EQ(flagged, 2);

  Points X = s.mesh.positions;
  const RegularizationResult r = regularize(s.topology, X, fixed, options(0.5, 10));
  ASSERT_GT(r.iterations, 0);
  int moved = 0;
  for (int v = 0; v < s.topology.num_vertices(); ++v) {
    const bool same = std::memcmp(&X(v, 0), &s.mesh.positions(v, 0), sizeof(double)) == 0 &&
                      std::memcmp(&X(v, 1), &s.mesh.positions(v, 1), sizeof(double)) == 0 &&
                      std::memcmp(&X(v, 2), &s.mesh.positions(v, 2), sizeof(double)) == 0;
    if (fixed[v]) {
      EXPECT_TRUE(same) << "fixed vertex " << v << " moved";
    }
    moved += !same;
  }
  EXPECT_EQ(moved, s.topology.num_vertices() - non_smooth - flagged);  // every free vertex moved
}

// --- Stability and tangency on a curved sheet ----------------------------------------------

TEST(RegularizationStability, CurvedSheetForEveryTimeStep) {
  const Sheet s = curved_sheet(16, 21);
  const double a = target_edge_length(s.topology, s.mesh.positions);
  // Distance bound κ h² / 2 (= 0.023 = 6% of h here): a point moved by d within the plane
  // tangent to a surface of normal curvature ≤ κ leaves it by ≈ κ d² / 2, and the moves stay
  // below one edge length h (the jitter is 0.3 h). A normal error of angle θ adds θ d, and the
  // limit normal of a net sampled from the surface is O(κ h) off the true one, so that part is
  // O(κ h²) as well. A move that is not tangential (no projection) would leave the surface by a
  // fraction of the umbrella vector's normal part, also O(κ h²) but per iteration and
  // accumulating. Measured: 0.005 (τ = 0.05) to 0.010 (τ = 5), printed below.
  const double kappa = kAmplitude, bound = 0.5 * kappa * s.h * s.h;
  for (double tau : {0.05, 0.2, 0.5, 1.0, 2.0, 5.0}) {
    SCOPED_TRACE("tau = " + std::to_string(tau));
    const std::vector<Points> X = trajectory(s, tau, 10);
    double worst_rise_E = 0, worst_rise_F = 0, max_dist = 0;
    for (std::size_t k = 0; k < X.size(); ++k) {
      ASSERT_TRUE(X[k].allFinite());
      for (int v = 0; v < X[k].rows(); ++v) {
        if (s.fixed[v]) continue;
        max_dist = std::max(max_dist, std::abs(X[k](v, 2) - height(X[k](v, 0), X[k](v, 1))));
      }
      if (k == 0) continue;
      const double E0 = seed_energy(s.topology, X[k - 1], s.fixed, a), E1 = seed_energy(s.topology, X[k], s.fixed, a);
      const double F0 = edge_energy(s.topology, X[k - 1], s.fixed, a), F1 = edge_energy(s.topology, X[k], s.fixed, a);
      worst_rise_E = std::max(worst_rise_E, (E1 - E0) / E0);
      worst_rise_F = std::max(worst_rise_F, (F1 - F0) / F0);
    }
    Points Y = s.mesh.positions;
    const RegularizationResult r = regularize(s.topology, Y, s.fixed, options(tau, 10));
    std::printf("[ curved   ] tau %-4g: spread %.4f -> %.4f (h = %.4f), E %.4e -> %.4e, %2d its (%s), solve %d its res %.1e, "
                "max E rise %.1e, max F rise %.1e, max |z - f| %.2e (bound %.2e)\n",
                tau, r.spread_before, r.spread_after, s.h, r.energy_before, r.energy_after, r.iterations, r.stop.c_str(),
                r.solver_iterations, r.solver_residual, worst_rise_E, worst_rise_F, max_dist, bound);
    EXPECT_LE(worst_rise_F, 1e-12);  // F never rises: the splitting is unconditionally stable
    EXPECT_LE(worst_rise_E, 1e-12);  // E (edges to fixed vertices weighed half) in practice too
    EXPECT_LT(r.energy_after, 0.8 * r.energy_before);
    EXPECT_LT(r.spread_after, r.spread_before);
    EXPECT_LT(max_dist, bound);
  }
}

TEST(RegularizationTangential, MovesAreTangentialToFirstOrder) {
  // A coarse half cylinder (h/R = π/8) with a small jitter. Each edge pulls along x_i − x_j,
  // which on a cylinder leans towards the axis by ~h/(2R), so the unprojected gradient has a
  // normal part O(h/R) of its tangential one (measured 0.18-0.20 with P = I: this test then
  // fails). The projected move lies in the frozen limit tangent plane; measured against the
  // exact cylinder normal at x0, its normal part is the angle between the limit normal and the
  // radial direction at x0, from the jitter only, O(0.1 h/R), whatever τ is (measured 0.02).
  const int n = 8;
  const double R = 1.0, pi = std::numbers::pi;
  Sheet s = make_sheet(corpus::hybrid_sheet(n, n, pi * R), pi * R / n);
  jitter_in_plane(s.mesh.positions, s.fixed, 0.1 * s.h, 23);
  for (int v = 0; v < s.mesh.num_vertices(); ++v) {
    const double theta = s.mesh.positions(v, 0) / R - pi / 2, y = s.mesh.positions(v, 1);
    s.mesh.positions.row(v) << R * std::sin(theta), y, R * std::cos(theta);
  }
  for (double tau : {0.01, 0.05}) {
    Points X = s.mesh.positions;
    regularize(s.topology, X, s.fixed, options(tau, 1));
    double normal = 0, tangential = 0, max_normal = 0, max_tangential = 0;
    for (int v = 0; v < X.rows(); ++v) {
      if (s.fixed[v]) continue;
      const Vec3 x0 = s.mesh.positions.row(v).transpose(), d = X.row(v).transpose() - x0;
      const Vec3 nv = Vec3(x0.x(), 0, x0.z()).normalized();
      const double dn = std::abs(d.dot(nv)), dt = (d - d.dot(nv) * nv).norm();
      normal += dn;
      tangential += dt;
      max_normal = std::max(max_normal, dn);
      max_tangential = std::max(max_tangential, dt);
    }
    std::printf("[ tangency ] tau %g: sum |d.n| / sum |d_t| = %.2e, max |d.n| = %.2e, max |d_t| = %.2e (h = %.3f)\n", tau,
                normal / tangential, max_normal, max_tangential, s.h);
    EXPECT_GT(max_tangential, 0.01 * tau * s.h);  // the vertices did move
    EXPECT_LT(normal, 0.1 * tangential);
    EXPECT_LT(max_normal, 0.1 * max_tangential);
  }
}

// --- Invariances and errors ----------------------------------------------------------------

TEST(RegularizationInvariance, TauIsDimensionlessAndPositionFree) {
  const Sheet s = curved_sheet(10, 31);
  Points X = s.mesh.positions;
  const RegularizationResult r = regularize(s.topology, X, s.fixed, options(0.5, 3));
  const double scale = 37.0;
  const Eigen::RowVector3d offset(1000, -500, 250);
  Points Y = (s.mesh.positions * scale).rowwise() + offset;
  const RegularizationResult q = regularize(s.topology, Y, s.fixed, options(0.5, 3));
  EXPECT_EQ(q.iterations, r.iterations);
  EXPECT_NEAR(q.energy_after / (scale * scale), r.energy_after, 1e-9 * r.energy_after);
  const Points back = (Y.rowwise() - offset) / scale;
  EXPECT_LT((back - X).cwiseAbs().maxCoeff(), 1e-9 * s.h);
}

TEST(RegularizationErrors, BadInputThrowsTypedErrors) {
  Sheet s = make_sheet(corpus::hybrid_sheet(6, 6, 1.0), 1.0 / 6);
  jitter_in_plane(s.mesh.positions, s.fixed, 0.3 * s.h, 41);
  Points X = s.mesh.positions;
  EXPECT_THROW(regularize(s.topology, X, s.fixed, options(0.0, 1)), InvalidInputError);
  EXPECT_THROW(regularize(s.topology, X, s.fixed, options(-1.0, 1)), InvalidInputError);
  EXPECT_THROW(regularize(s.topology, X, s.fixed, options(0.2, -1)), InvalidInputError);
  EXPECT_THROW(regularize(s.topology, X, std::vector<char>(3, 0), options(0.2, 1)), std::invalid_argument);
  // An absurd step overflows the Krylov solver: reported, X untouched.
  EXPECT_THROW(regularize(s.topology, X, s.fixed, options(1e300, 1)), NumericalError);
  EXPECT_TRUE(bitwise_equal(X, s.mesh.positions));
  // A moving vertex on top of its neighbour.
  int v = 0;
  while (s.fixed[v]) ++v;
  int w = -1;
  s.topology.for_each_edge(v, [&](int, int j) { w = j; });
  X.row(v) = X.row(w);
  EXPECT_THROW(regularize(s.topology, X, s.fixed, options(0.2, 1)), NumericalError);
  X = s.mesh.positions;
  X(v, 0) = std::nan("");
  EXPECT_THROW(regularize(s.topology, X, s.fixed, options(0.2, 1)), NumericalError);
}

}  // namespace
}  // namespace subflow
