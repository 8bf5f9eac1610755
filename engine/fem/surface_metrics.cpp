#include "engine/fem/surface_metrics.h"

#include <algorithm>
#include <cmath>

namespace subflow {
namespace {

/// Running sums over knots, in knot order.
struct MetricSums {
  SurfaceMetrics m;
  double volume = 0;

  void add(const std::vector<KnotGeometry>& geometry) {
    for (const KnotGeometry& G : geometry) {
      m.area += G.dA;
      m.willmore_energy += G.H * G.H * G.dA;
      m.total_gaussian_curvature += G.K * G.dA;
      m.max_abs_mean_curvature = std::max(m.max_abs_mean_curvature, std::abs(G.H));
      volume += G.x.dot(G.n) * G.dA / 3;
    }
  }
  SurfaceMetrics result(int level, bool closed) const {
    SurfaceMetrics out = m;
    out.quadrature_level = level;
    if (closed) out.volume = volume;
    return out;
  }
};

}  // namespace

bool is_closed(const Topology& t) {
  for (int e = 0; e < t.num_edges(); ++e)
    if (t.edge_boundary(e)) return false;
  return true;
}

SurfaceMetrics surface_metrics(const BasisTable& table, const std::vector<KnotGeometry>& geometry, bool closed) {
  MetricSums sums;
  sums.add(geometry);
  return sums.result(table.level, closed);
}

SurfaceMetrics streamed_surface_metrics(const Topology& t, const Points& X, int k, bool closed, int threads,
                                        const Interruption& interruption) {
  BasisTableBuilder builder(t, k, interruption);
  // About 16k knots per batch (12 MB of values for bicubic supports): small beside the tables
  // a run keeps, large enough that starting the threads of a batch costs nothing.
  constexpr int kKnotsPerBatch = 1 << 14;
  const int per_batch = std::max(1, kKnotsPerBatch / builder.knots_per_element());
  MetricSums sums;
  BasisTable batch = builder.empty_table();
  std::vector<KnotGeometry> geometry;
  for (int first = 0; first < builder.num_elements(); first += per_batch) {
    interruption.check();
    // Emptied, not replaced: the batch's arrays keep their capacity (no page faults per batch).
    for (auto* v : {&batch.support_first, &batch.support, &batch.knot_first, &batch.knot_face}) v->clear();
    batch.weight.clear();
    batch.values.clear();
    batch.values_first.clear();
    batch.support_first.push_back(0);
    batch.knot_first.push_back(0);
    batch.num_elements = 0;
    for (int e = first; e < std::min(first + per_batch, builder.num_elements()); ++e) builder.append(e, batch);
    evaluate_knot_geometry(batch, X, geometry, threads);
    sums.add(geometry);
  }
  return sums.result(k, closed);
}

}  // namespace subflow
