// Catenoid test case: two coaxial circles as boundary curves (issue: finite elements).
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "engine/patch/regular_patch.h"
#include "tests/corpus/corpus.h"

namespace subflow::corpus {

double bspline_mean_radius(int n) {
  const double a = 2 * std::numbers::pi / n;
  const int samples = 2000;
  double sum = 0;
  for (int i = 0; i < samples; ++i) {
    const CubicBasis b = eval_cubic_bspline((i + 0.5) / samples);
    double x = 0, y = 0;
    for (int l = 0; l < 4; ++l) {
      x += b.f[l] * std::cos((l - 1) * a);
      y += b.f[l] * std::sin((l - 1) * a);
    }
    sum += std::hypot(x, y);
  }
  return sum / samples;
}

ControlMesh catenoid_tube(int around, int along, double R, double h, bool hybrid) {
  ControlMesh m;
  m.positions.resize(around * (along + 1), 3);
  const double boundary_scale = 1 / bspline_mean_radius(around);
  for (int j = 0; j <= along; ++j)
    for (int i = 0; i < around; ++i) {
      const double a = 2 * std::numbers::pi * i / around;
      const double r = (j == 0 || j == along) ? R * boundary_scale : R;
      m.positions.row(j * around + i) << r * std::cos(a), r * std::sin(a), -h + 2 * h * j / along;
    }
  for (int j = 0; j < along; ++j)
    for (int i = 0; i < around; ++i) {
      const int a = j * around + i, b = j * around + (i + 1) % around;
      const int c = b + around, d = a + around;
      if (hybrid && 2 * i >= around) {
        m.faces.push_back(Face::tri(a, b, c));
        m.faces.push_back(Face::tri(a, c, d));
      } else {
        m.faces.push_back(Face::quad(a, b, c, d));
      }
    }
  return m;
}

ControlMesh polar_disk(int around, int rings, double rho) {
  ControlMesh m;
  m.positions.resize(1 + around * rings, 3);
  m.positions.row(0).setZero();
  const double boundary_scale = 1 / bspline_mean_radius(around);
  for (int j = 1; j <= rings; ++j)
    for (int i = 0; i < around; ++i) {
      const double a = 2 * std::numbers::pi * (i + 0.5 * (j % 2)) / around;  // stagger rings
      const double r = rho * j / rings * (j == rings ? boundary_scale : 1.0);
      m.positions.row(1 + (j - 1) * around + i) << r * std::cos(a), r * std::sin(a), 0;
    }
  auto v = [&](int j, int i) { return 1 + (j - 1) * around + ((i % around) + around) % around; };
  for (int i = 0; i < around; ++i) m.faces.push_back(Face::tri(0, v(1, i), v(1, i + 1)));
  for (int j = 1; j < rings; ++j)
    for (int i = 0; i < around; ++i) m.faces.push_back(Face::quad(v(j, i), v(j + 1, i), v(j + 1, i + 1), v(j, i + 1)));
  return m;
}

double catenoid_parameter(double R, double h) {
  // f(c) = c cosh(h/c) - R; on the stable branch c lies between the minimiser of f and R.
  double lo = 0, hi = R;
  for (int i = 0; i < 200; ++i) {  // minimiser of c cosh(h/c): tanh(h/c) = c/h
    const double c = (lo + hi) / 2;
    (std::tanh(h / c) > c / h ? lo : hi) = c;
  }
  lo = (lo + hi) / 2;
  hi = R;
  if (lo * std::cosh(h / lo) > R) throw std::invalid_argument("no catenoid spans these circles (h/R too large)");
  for (int i = 0; i < 200; ++i) {
    const double c = (lo + hi) / 2;
    (c * std::cosh(h / c) < R ? lo : hi) = c;
  }
  return (lo + hi) / 2;
}

double catenoid_area(double R, double h) {
  const double c = catenoid_parameter(R, h);
  return std::numbers::pi * c * (2 * h + c * std::sinh(2 * h / c));
}

}  // namespace subflow::corpus
