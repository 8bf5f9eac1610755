// Mean curvature at output vertices (ENGINE.md §8): exact at regular vertices, from the nearest
// regular cell elsewhere; checked against the analytic curvature of the surface the control
// points sample.
#include "engine/fem/vertex_curvature.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "engine/mesh/build_topology.h"
#include "tests/corpus/corpus.h"

namespace subflow {
namespace {

/// Mean curvature of the graph z = f(x, y) with upward normal.
double graph_h(double fx, double fy, double fxx, double fxy, double fyy) {
  const double w = 1 + fx * fx + fy * fy;
  return ((1 + fy * fy) * fxx - 2 * fx * fy * fxy + (1 + fx * fx) * fyy) / (2 * std::pow(w, 1.5));
}

TEST(VertexCurvature, MatchesTheSampledQuadraticGraph) {
  // z = 0.4 (x^2 + y^2) + 0.2 x y on [0,1]^2 sampled by the control points. Bicubic B-splines
  // and Loop box splines both reproduce quadratics up to a constant shift, so away from the
  // boundary strip (ENGINE.md §11) and from the quad/triangle junction H is exact. Across the
  // junction the Stam–Loop scheme is only C1: the curvature there misses the graph's by a
  // fixed fraction at every resolution (measured 4.5–4.8 % at n = 8, 16, 32), reported as such.
  auto f = [](double x, double y) { return 0.4 * (x * x + y * y) + 0.2 * x * y; };
  for (int n : {8, 16, 32}) {
    for (bool hybrid : {false, true}) {
      ControlMesh m = hybrid ? corpus::hybrid_sheet(n, n, 1.0) : corpus::quad_grid(n, n, 1.0);
      for (int v = 0; v < m.num_vertices(); ++v) m.positions(v, 2) = f(m.positions(v, 0), m.positions(v, 1));
      const Topology t = build_topology(m);
      const Tessellation tess = limit_tessellation_with_curvature(t, m.positions, 2);
      ASSERT_EQ(tess.mean_curvature.size(), tess.num_vertices());
      double away = 0, junction = 0;
      const double margin = 2.0 / n;
      for (int v = 0; v < tess.num_vertices(); ++v) {
        const double x = tess.positions(v, 0), y = tess.positions(v, 1);
        if (x < margin || y < margin || x > 1 - margin || y > 1 - margin) continue;
        const double exact = graph_h(0.8 * x + 0.2 * y, 0.8 * y + 0.2 * x, 0.8, 0.2, 0.8);
        const double error = std::abs(tess.mean_curvature(v) - exact) / exact;
        double& worst = hybrid && std::abs(x - 0.5) < margin ? junction : away;
        worst = std::max(worst, error);
      }
      std::cout << (hybrid ? "hybrid" : "quad") << " sheet " << n << "x" << n << ": worst relative H error " << away
                << (hybrid ? " away from the junction, " + std::to_string(junction) + " at it" : std::string()) << "\n";
      EXPECT_LT(away, 1e-9) << n;
      if (hybrid) {
        EXPECT_LT(junction, 0.06) << n;
      }
    }
  }
}

TEST(VertexCurvature, RegularVerticesUseTheExactPatchAndAreLevelIndependent) {
  // A regular vertex of level L is a regular vertex of level L+1 with the same limit point:
  // both evaluations are exact, so they agree to rounding.
  ControlMesh m = corpus::quad_grid(8, 8, 1.0);
  for (int v = 0; v < m.num_vertices(); ++v) m.positions(v, 2) = std::sin(3 * m.positions(v, 0)) * std::cos(2 * m.positions(v, 1));
  const Topology t = build_topology(m);
  const Tessellation a = limit_tessellation_with_curvature(t, m.positions, 1);
  const Tessellation b = limit_tessellation_with_curvature(t, m.positions, 2);
  int compared = 0;
  for (int v = 0; v < a.num_vertices(); ++v) {
    const int source = a.source_vertex[v];
    if (t.num_vertices() <= source) continue;
    const double x = a.positions(v, 0), y = a.positions(v, 1);
    if (x < 0.25 || y < 0.25 || x > 0.75 || y > 0.75) continue;
    for (int w = 0; w < b.num_vertices(); ++w)
      if (b.source_vertex[w] == source) {
        EXPECT_NEAR(a.mean_curvature(v), b.mean_curvature(w), 1e-10);
        ++compared;
      }
  }
  EXPECT_GT(compared, 10);
}

}  // namespace
}  // namespace subflow
