#pragma once
// Integral measures of the limit surface from the knots (ENGINE.md §8, seed Tables 3–5).

#include <optional>
#include <vector>

#include "engine/core/interruption.h"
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

/// \brief The same figures at quadrature level k for control points X, without keeping the
/// level's basis table or geometry: the elements are built, evaluated and summed in batches
/// of a few thousand knots (in the order of surface_metrics(), so the sums are the same to the
/// last bit). For the final figures one level finer than the flow's (ENGINE.md §8), whose table
/// is four times the flow's own: 1.3 GB for 400 quads at k = 5 (issue 14).
/// \throws NumericalError if a knot's metric is degenerate (as evaluate_knot_geometry()).
/// \throws InterruptedError if `interruption` fires (checked per batch).
SurfaceMetrics streamed_surface_metrics(const Topology& t, const Points& X, int k, bool closed, int threads = 1,
                                        const Interruption& interruption = {});

}  // namespace subflow
