// Regular patch functions (ENGINE.md §3): partition of unity, linear precision, the Loop and
// Catmull–Clark limit masks at the corners, derivatives against finite differences.
#include "engine/patch/regular_patch.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

namespace subflow {
namespace {

// Lattice positions of the 12 box-spline labels (ENGINE.md §3.1), as (i, j).
constexpr int kLabelI[12] = {-1, 0, -1, 0, 1, -1, 0, 1, 2, 0, 1, 2};
constexpr int kLabelJ[12] = {2, 2, 1, 1, 1, 0, 0, 0, 0, -1, -1, -1};

double sum(const auto& a) { return std::accumulate(a.begin(), a.end(), 0.0); }

const double kPoints[][2] = {{0, 0}, {1, 0}, {0, 1}, {0.25, 0.25}, {0.1, 0.7}, {1.0 / 3, 1.0 / 3}, {0.6, 0.05}};

TEST(BoxSpline, PartitionOfUnityAndDerivativesSumToZero) {
  for (auto [u, v] : kPoints) {
    const TriangleBasis b = eval_box_spline(u, v);
    EXPECT_NEAR(sum(b.f), 1.0, 1e-14);
    EXPECT_NEAR(sum(b.du), 0.0, 1e-13);
    EXPECT_NEAR(sum(b.dv), 0.0, 1e-13);
    EXPECT_NEAR(sum(b.duu), 0.0, 1e-12);
    EXPECT_NEAR(sum(b.duv), 0.0, 1e-12);
    EXPECT_NEAR(sum(b.dvv), 0.0, 1e-12);
    for (double f : b.f) EXPECT_GE(f, -1e-15);  // box splines are non-negative
  }
}

TEST(BoxSpline, LinearPrecisionOnTheLattice) {
  // Patch (4, 7, 8): 4 = (0,1), 7 = (0,0), 8 = (1,0) in lattice coordinates, so the point with
  // barycentrics (w, u, v) has lattice coordinates (v, w).
  for (auto [u, v] : kPoints) {
    const TriangleBasis b = eval_box_spline(u, v);
    double i = 0, j = 0, di_du = 0, dj_du = 0, di_dv = 0, dj_dv = 0;
    for (int k = 0; k < 12; ++k) {
      i += b.f[k] * kLabelI[k];
      j += b.f[k] * kLabelJ[k];
      di_du += b.du[k] * kLabelI[k];
      dj_du += b.du[k] * kLabelJ[k];
      di_dv += b.dv[k] * kLabelI[k];
      dj_dv += b.dv[k] * kLabelJ[k];
    }
    const double w = 1 - u - v;
    EXPECT_NEAR(i, v, 1e-14);
    EXPECT_NEAR(j, w, 1e-14);
    EXPECT_NEAR(di_du, 0, 1e-13);
    EXPECT_NEAR(dj_du, -1, 1e-13);
    EXPECT_NEAR(di_dv, 1, 1e-13);
    EXPECT_NEAR(dj_dv, -1, 1e-13);
  }
}

TEST(BoxSpline, CornerValuesAreTheLoopLimitMask) {
  const TriangleBasis b = eval_box_spline(0, 0);  // corner 4
  for (int k = 0; k < 12; ++k) {
    const int label = k + 1;
    const bool neighbour = label == 1 || label == 2 || label == 3 || label == 5 || label == 7 || label == 8;
    EXPECT_NEAR(b.f[k], label == 4 ? 0.5 : neighbour ? 1.0 / 12 : 0.0, 1e-15) << "label " << label;
  }
}

TEST(BoxSpline, DerivativesMatchFiniteDifferences) {
  const double h = 1e-5;
  for (auto [u, v] : kPoints) {
    const TriangleBasis b = eval_box_spline(u, v);
    const TriangleBasis bu = eval_box_spline(u + h, v), bd = eval_box_spline(u - h, v);
    const TriangleBasis bvp = eval_box_spline(u, v + h), bvm = eval_box_spline(u, v - h);
    for (int k = 0; k < 12; ++k) {
      EXPECT_NEAR(b.du[k], (bu.f[k] - bd.f[k]) / (2 * h), 1e-9);
      EXPECT_NEAR(b.dv[k], (bvp.f[k] - bvm.f[k]) / (2 * h), 1e-9);
      EXPECT_NEAR(b.duu[k], (bu.du[k] - bd.du[k]) / (2 * h), 1e-8);
      EXPECT_NEAR(b.duv[k], (bvp.du[k] - bvm.du[k]) / (2 * h), 1e-8);
      EXPECT_NEAR(b.dvv[k], (bvp.dv[k] - bvm.dv[k]) / (2 * h), 1e-8);
    }
  }
}

// A box-spline function on the whole lattice, from samples f(i, j): evaluated on one chosen
// lattice triangle, in lattice parameters (s, t), with derivatives d/ds, d/dt, d2/ds2, d2/dsdt,
// d2/dt2. Up triangles (a,b),(a+1,b),(a,b+1) use the patch directly (v = s - a, w = t - b);
// down triangles are the point reflection of an up triangle, which maps the lattice and the
// box spline onto themselves.
struct Jet { double f, s, t, ss, st, tt; };
Jet lattice_spline(double (*field)(int, int), double s, double t, int a, int b, bool up) {
  const int c = up ? a : a + 1, d = up ? b : b + 1, sign = up ? 1 : -1;
  const double v = sign * (s - c), w = sign * (t - d);
  const TriangleBasis B = eval_box_spline(1 - v - w, v);
  Jet j{0, 0, 0, 0, 0, 0};
  for (int k = 0; k < 12; ++k) {
    const double x = field(c + sign * kLabelI[k], d + sign * kLabelJ[k]);
    j.f += B.f[k] * x;
    j.s += sign * (B.dv[k] - B.du[k]) * x;
    j.t += sign * (-B.du[k]) * x;
    j.ss += (B.dvv[k] - 2 * B.duv[k] + B.duu[k]) * x;
    j.st += (B.duu[k] - B.duv[k]) * x;
    j.tt += B.duu[k] * x;
  }
  return j;
}

double random_field(int i, int j) {  // deterministic, irregular
  return std::sin(1.3 * i + 0.7 * j * j) + 0.37 * std::cos(2.1 * j - 0.4 * i * j);
}

void expect_c2(const Jet& x, const Jet& y) {
  EXPECT_NEAR(x.f, y.f, 1e-13);
  EXPECT_NEAR(x.s, y.s, 1e-12);
  EXPECT_NEAR(x.t, y.t, 1e-12);
  EXPECT_NEAR(x.ss, y.ss, 1e-11);
  EXPECT_NEAR(x.st, y.st, 1e-11);
  EXPECT_NEAR(x.tt, y.tt, 1e-11);
}

TEST(BoxSpline, C2AcrossAllThreeEdgeDirections) {
  for (double r : {0.2, 0.5, 0.85}) {
    // Diagonal edge of up triangle (0,0): shared with the down triangle (0,0).
    expect_c2(lattice_spline(random_field, r, 1 - r, 0, 0, true), lattice_spline(random_field, r, 1 - r, 0, 0, false));
    // Horizontal edge t = 0: shared with the down triangle (0,-1).
    expect_c2(lattice_spline(random_field, r, 0, 0, 0, true), lattice_spline(random_field, r, 0, 0, -1, false));
    // Edge s = 0: shared with the down triangle (-1,0).
    expect_c2(lattice_spline(random_field, 0, r, 0, 0, true), lattice_spline(random_field, 0, r, -1, 0, false));
  }
}

TEST(BSplinePatch, PartitionOfUnityAndCornerMask) {
  for (auto [u, v] : kPoints) {
    const QuadBasis b = eval_bspline(u, v);
    EXPECT_NEAR(sum(b.f), 1.0, 1e-14);
    EXPECT_NEAR(sum(b.du), 0.0, 1e-13);
    EXPECT_NEAR(sum(b.dvv), 0.0, 1e-12);
  }
  const QuadBasis c = eval_bspline(0, 0);  // corner 6 (grid position (0,0))
  for (int k = 0; k < 16; ++k) {
    const int di = std::abs(k % 4 - 1), dj = std::abs(k / 4 - 1);
    const double expect = (di > 1 || dj > 1) ? 0.0 : (di + dj == 0 ? 16.0 : di + dj == 1 ? 4.0 : 1.0) / 36;
    EXPECT_NEAR(c.f[k], expect, 1e-15) << "label " << k + 1;
  }
}

TEST(BSplinePatch, LinearPrecision) {
  for (auto [u, v] : kPoints) {
    const QuadBasis b = eval_bspline(u, v);
    double x = 0, y = 0, xu = 0, yv = 0;
    for (int k = 0; k < 16; ++k) {
      x += b.f[k] * (k % 4 - 1);
      y += b.f[k] * (k / 4 - 1);
      xu += b.du[k] * (k % 4 - 1);
      yv += b.dv[k] * (k / 4 - 1);
    }
    EXPECT_NEAR(x, u, 1e-14);
    EXPECT_NEAR(y, v, 1e-14);
    EXPECT_NEAR(xu, 1, 1e-13);
    EXPECT_NEAR(yv, 1, 1e-13);
  }
}

}  // namespace
}  // namespace subflow
