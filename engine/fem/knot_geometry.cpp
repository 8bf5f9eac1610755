#include "engine/fem/knot_geometry.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/parallel.h"

namespace subflow {

double mean_curvature(const Eigen::Vector3d& xs, const Eigen::Vector3d& xt, const Eigen::Vector3d& xss,
                      const Eigen::Vector3d& xst, const Eigen::Vector3d& xtt) {
  const double g11 = xs.dot(xs), g12 = xs.dot(xt), g22 = xt.dot(xt);
  const double g = g11 * g22 - g12 * g12;
  if (!(g > 1e-300)) return std::numeric_limits<double>::quiet_NaN();
  const Eigen::Vector3d n = xs.cross(xt) / std::sqrt(g);
  return (g22 * xss.dot(n) - 2 * g12 * xst.dot(n) + g11 * xtt.dot(n)) / (2 * g);
}

namespace {

void evaluate_elements(const BasisTable& table, const Points& X, int first, int last, std::vector<KnotGeometry>& out) {
  // The element's control points, gathered once per element by coordinate (X is stored by
  // columns, so a row is three strided loads): each knot's six sums are then dot products of
  // contiguous arrays.
  std::vector<double> coordinates;
  for (int e = first; e < last; ++e) {
    const int n = table.support_size(e);
    const int* support = table.element_support(e);
    coordinates.resize(3 * static_cast<std::size_t>(n));
    for (int c = 0; c < 3; ++c)
      for (int a = 0; a < n; ++a) coordinates[static_cast<std::size_t>(c) * n + a] = X(support[a], c);
    const double *px = coordinates.data(), *py = px + n, *pz = py + n;
    for (int q = table.knot_first[e]; q < table.knot_first[e + 1]; ++q) {
      Eigen::Vector3d d[kNumDerivatives];
      for (int k = 0; k < kNumDerivatives; ++k) {
        const double* b = table.basis(q, e, k);
        double sx = 0, sy = 0, sz = 0;
        for (int a = 0; a < n; ++a) sx += b[a] * px[a], sy += b[a] * py[a], sz += b[a] * pz[a];
        d[k] = Eigen::Vector3d(sx, sy, sz);
      }
      KnotGeometry& G = out[q];
      G.x = d[kValue];
      G.xs = d[kDs];
      G.xt = d[kDt];
      const double g11 = G.xs.dot(G.xs), g12 = G.xs.dot(G.xt), g22 = G.xt.dot(G.xt);
      const double g = g11 * g22 - g12 * g12;
      if (!(g > 1e-300) || !std::isfinite(g))
        throw NumericalError("degenerate surface metric at knot " + std::to_string(q) + " (the surface has folded or collapsed)");
      G.sqrt_g = std::sqrt(g);
      G.n = G.xs.cross(G.xt) / G.sqrt_g;
      G.inv11 = g22 / g;
      G.inv12 = -g12 / g;
      G.inv22 = g11 / g;
      const double b11 = d[kDss].dot(G.n), b12 = d[kDst].dot(G.n), b22 = d[kDtt].dot(G.n);
      G.H = (g22 * b11 - 2 * g12 * b12 + g11 * b22) / (2 * g);
      G.K = (b11 * b22 - b12 * b12) / g;
      G.ns = -(b11 * G.inv11 + b12 * G.inv12) * G.xs - (b11 * G.inv12 + b12 * G.inv22) * G.xt;
      G.nt = -(b12 * G.inv11 + b22 * G.inv12) * G.xs - (b12 * G.inv12 + b22 * G.inv22) * G.xt;
      G.dA = table.weight[q] * G.sqrt_g;
    }
  }
}

}  // namespace

void evaluate_knot_geometry(const BasisTable& table, const Points& X, std::vector<KnotGeometry>& out, int threads) {
  out.resize(table.num_knots());
  if (threads <= 1) {
    evaluate_elements(table, X, 0, table.num_elements, out);
    return;
  }
  // Equal numbers of elements: every element has the same knots, and supports differ little.
  const long elements = table.num_elements;
  run_chunks(threads, [&](int c) {
    evaluate_elements(table, X, static_cast<int>(elements * c / threads), static_cast<int>(elements * (c + 1) / threads), out);
  });
}

}  // namespace subflow
