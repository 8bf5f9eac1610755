#include "engine/patch/regular_patch.h"

namespace subflow {
namespace {

// 12 N_i(u, v) in monomials 1 u v u2 uv v2 u3 u2v uv2 v3 u4 u3v u2v2 uv3 v4 (ENGINE.md §3.1,
// Stam 1998), checked by the tests for partition of unity, linear precision and corner values.
constexpr int kBoxSpline[12][15] = {
    {1, -2, -4, 0, 6, 6, 2, 0, -6, -4, -1, -2, 0, 2, 1},
    {1, -4, -2, 6, 6, 0, -4, -6, 0, 2, 1, 2, 0, -2, -1},
    {1, 2, -2, 0, -6, 0, -4, 0, 6, 2, 2, 4, 0, -2, -1},
    {6, 0, 0, -12, -12, -12, 8, 12, 12, 8, -1, -2, 0, -2, -1},
    {1, -2, 2, 0, -6, 0, 2, 6, 0, -4, -1, -2, 0, 4, 2},
    {0, 0, 0, 0, 0, 0, 2, 0, 0, 0, -1, -2, 0, 0, 0},
    {1, 4, 2, 6, 6, 0, -4, -6, -12, -4, -1, -2, 0, 4, 2},
    {1, 2, 4, 0, 6, 6, -4, -12, -6, -4, 2, 4, 0, -2, -1},
    {0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 0, -2, -1},
    {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 2, 0, 0, 0},
    {0, 0, 0, 0, 0, 0, 2, 6, 6, 2, -1, -2, 0, -2, -1},
    {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 1},
};

// Exponents (a, b) of u^a v^b for the 15 monomials above.
constexpr int kExpU[15] = {0, 1, 0, 2, 1, 0, 3, 2, 1, 0, 4, 3, 2, 1, 0};
constexpr int kExpV[15] = {0, 0, 1, 0, 1, 2, 0, 1, 2, 3, 0, 1, 2, 3, 4};

}  // namespace

TriangleBasis eval_box_spline(double u, double v) {
  // Powers u^0..u^4, v^0..v^4, then each monomial and its derivatives.
  double pu[5] = {1, u, u * u, u * u * u, u * u * u * u};
  double pv[5] = {1, v, v * v, v * v * v, v * v * v * v};
  auto pw = [](const double* p, int k) { return k < 0 ? 0.0 : p[k]; };
  double m[15], mu[15], mv[15], muu[15], muv[15], mvv[15];
  for (int k = 0; k < 15; ++k) {
    const int a = kExpU[k], b = kExpV[k];
    m[k] = pu[a] * pv[b];
    mu[k] = a * pw(pu, a - 1) * pv[b];
    mv[k] = b * pu[a] * pw(pv, b - 1);
    muu[k] = a * (a - 1) * pw(pu, a - 2) * pv[b];
    muv[k] = a * b * pw(pu, a - 1) * pw(pv, b - 1);
    mvv[k] = b * (b - 1) * pu[a] * pw(pv, b - 2);
  }
  TriangleBasis basis;
  for (int i = 0; i < 12; ++i) {
    double s[6] = {0, 0, 0, 0, 0, 0};
    for (int k = 0; k < 15; ++k) {
      const double c = kBoxSpline[i][k];
      if (c == 0) continue;
      s[0] += c * m[k];
      s[1] += c * mu[k];
      s[2] += c * mv[k];
      s[3] += c * muu[k];
      s[4] += c * muv[k];
      s[5] += c * mvv[k];
    }
    basis.f[i] = s[0] / 12;
    basis.du[i] = s[1] / 12;
    basis.dv[i] = s[2] / 12;
    basis.duu[i] = s[3] / 12;
    basis.duv[i] = s[4] / 12;
    basis.dvv[i] = s[5] / 12;
  }
  return basis;
}

CubicBasis eval_cubic_bspline(double t) {
  const double s = 1 - t, t2 = t * t, t3 = t2 * t;
  return CubicBasis{{s * s * s / 6, (4 - 6 * t2 + 3 * t3) / 6, (1 + 3 * t + 3 * t2 - 3 * t3) / 6, t3 / 6},
                    {-s * s / 2, -2 * t + 1.5 * t2, 0.5 + t - 1.5 * t2, t2 / 2},
                    {s, -2 + 3 * t, 1 - 3 * t, t}};
}

QuadBasis eval_bspline(double u, double v) {
  const CubicBasis bu = eval_cubic_bspline(u), bv = eval_cubic_bspline(v);
  QuadBasis basis;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) {
      const int k = 4 * j + i;
      basis.f[k] = bu.f[i] * bv.f[j];
      basis.du[k] = bu.d1[i] * bv.f[j];
      basis.dv[k] = bu.f[i] * bv.d1[j];
      basis.duu[k] = bu.d2[i] * bv.f[j];
      basis.duv[k] = bu.d1[i] * bv.d1[j];
      basis.dvv[k] = bu.f[i] * bv.d2[j];
    }
  return basis;
}

}  // namespace subflow
