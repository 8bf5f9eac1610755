#include "engine/fem/surface_metrics.h"

#include <cmath>

namespace subflow {

bool is_closed(const Topology& t) {
  for (int e = 0; e < t.num_edges(); ++e)
    if (t.edge_boundary(e)) return false;
  return true;
}

SurfaceMetrics surface_metrics(const BasisTable& table, const std::vector<KnotGeometry>& geometry, bool closed) {
  SurfaceMetrics m;
  m.quadrature_level = table.level;
  double volume = 0;
  for (const KnotGeometry& G : geometry) {
    m.area += G.dA;
    m.willmore_energy += G.H * G.H * G.dA;
    m.total_gaussian_curvature += G.K * G.dA;
    m.max_abs_mean_curvature = std::max(m.max_abs_mean_curvature, std::abs(G.H));
    volume += G.x.dot(G.n) * G.dA / 3;
  }
  if (closed) m.volume = volume;
  return m;
}

}  // namespace subflow
