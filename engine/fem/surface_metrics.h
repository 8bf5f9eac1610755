#pragma once
// Integral measures of the limit surface from the knots (ENGINE.md §8, seed Tables 3–5).

#include <optional>
#include <vector>

#include "engine/fem/knot_geometry.h"
#include "engine/mesh/topology.h"

namespace subflow {

struct SurfaceMetrics {
  double area = 0;                    // ∫ dA
  double willmore_energy = 0;         // ∫ H² dA (total squared mean curvature)
  double max_abs_mean_curvature = 0;  // max |H| over the knots
  double total_gaussian_curvature = 0;  // ∫ K dA (Gauss–Bonnet check)
  std::optional<double> volume;       // (1/3) ∫ x·n dA, closed surfaces only
  int quadrature_level = 0;           // k of the table these come from
};

/// True if the control mesh has no boundary (its limit surface is closed).
bool is_closed(const Topology& t);

SurfaceMetrics surface_metrics(const BasisTable& table, const std::vector<KnotGeometry>& geometry, bool closed);

}  // namespace subflow
