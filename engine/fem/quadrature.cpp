#include "engine/fem/quadrature.h"

#include <cmath>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/subdivision/subdivide.h"

namespace subflow {
namespace {

double longest_edge(const Topology& t, const Points& X) {
  double h = 0;
  for (int e = 0; e < t.num_edges(); ++e) {
    auto [a, b] = t.edge_vertices(e);
    h = std::max(h, (X.row(a) - X.row(b)).norm());
  }
  return h;
}

}  // namespace

const std::array<QuadraturePoint, 4>& quad_rule() {
  static const std::array<QuadraturePoint, 4> rule = [] {
    const double a = (1 - 1 / std::sqrt(3.0)) / 2, b = (1 + 1 / std::sqrt(3.0)) / 2;
    return std::array<QuadraturePoint, 4>{{{a, a, 0.25}, {b, a, 0.25}, {a, b, 0.25}, {b, b, 0.25}}};
  }();
  return rule;
}

const std::array<QuadraturePoint, 4>& triangle_rule() {
  static const std::array<QuadraturePoint, 4> rule{{{1.0 / 3, 1.0 / 3, -27.0 / 96},
                                                    {0.2, 0.2, 25.0 / 96},
                                                    {0.6, 0.2, 25.0 / 96},
                                                    {0.2, 0.6, 25.0 / 96}}};
  return rule;
}

const std::array<std::array<double, 2>, 4>& line_rule() {
  static const std::array<std::array<double, 2>, 4> rule = [] {
    const double x1 = std::sqrt(3.0 / 7 - 2.0 / 7 * std::sqrt(6.0 / 5)), x2 = std::sqrt(3.0 / 7 + 2.0 / 7 * std::sqrt(6.0 / 5));
    const double w1 = (18 + std::sqrt(30.0)) / 36, w2 = (18 - std::sqrt(30.0)) / 36;
    return std::array<std::array<double, 2>, 4>{
        {{(1 - x2) / 2, w2 / 2}, {(1 - x1) / 2, w1 / 2}, {(1 + x1) / 2, w1 / 2}, {(1 + x2) / 2, w2 / 2}}};
  }();
  return rule;
}

int quadrature_level_for(const Topology& topology, const Points& X0, double epsilon, int min_level) {
  Topology t = topology;
  Points X = X0;
  double h = longest_edge(t, X);
  for (int k = 0; k <= kMaxQuadratureLevel; ++k) {
    if (k >= min_level && std::pow(h, 4) < epsilon) return k;
    if (k == kMaxQuadratureLevel) break;
    SubdivisionStep step = subdivide(t);
    X = step.stencil * X;
    t = std::move(step.child);
    h = longest_edge(t, X);
  }
  std::ostringstream msg;
  msg << "no quadrature level up to " << kMaxQuadratureLevel << " satisfies h_k^4 < " << epsilon << " (h_"
      << kMaxQuadratureLevel << " = " << h << "); the rule is not scale-invariant: raise quadrature_epsilon "
      << "or give quadrature_level";
  throw InvalidInputError("/flow/quadrature_epsilon", msg.str());
}

}  // namespace subflow
