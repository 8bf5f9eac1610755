#pragma once
// Differential geometry of the limit surface at the Gaussian knots (ENGINE.md §5), recomputed
// after every move of the control points. Parameters are each knot's cell parameters (s, t);
// every quantity used by the weak forms (dA, G^-1 gradients, n, H, K) is independent of that
// choice.

#include <Eigen/Core>
#include <vector>

#include "engine/fem/basis_table.h"
#include "engine/mesh/control_mesh.h"

namespace subflow {

struct KnotGeometry {
  Eigen::Vector3d x, xs, xt;  // position and tangents
  Eigen::Vector3d n;          // unit normal x_s × x_t / |x_s × x_t|
  Eigen::Vector3d ns, nt;     // its derivatives (Weingarten: ∂_i n = −b_ik g^kj x_j)
  double sqrt_g;              // area element in cell parameters
  double inv11, inv12, inv22; // inverse metric G^-1
  double H, K;                // mean curvature (k1 + k2)/2 and Gaussian curvature
  double dA;                  // quadrature weight × sqrt_g: this knot's share of the area
};

/// Mean curvature (k1 + k2)/2 from first and second derivatives in any parametrisation, with
/// the normal x_s × x_t (negative on a sphere whose parametrisation runs counter-clockwise
/// seen from outside). NaN where the metric is degenerate.
double mean_curvature(const Eigen::Vector3d& xs, const Eigen::Vector3d& xt, const Eigen::Vector3d& xss,
                      const Eigen::Vector3d& xst, const Eigen::Vector3d& xtt);

/// dA · G⁻¹ (φ_s, φ_t) of n basis functions at one knot, into gs and gt: with it the
/// stiffness entry ∫⟨∇φ_a, ∇φ_b⟩ dA at the knot is gs[a] φ_s[b] + gt[a] φ_t[b].
inline void scaled_metric_gradients(const KnotGeometry& G, const double* ps, const double* pt, int n, double* gs,
                                    double* gt) {
  for (int a = 0; a < n; ++a) {
    gs[a] = G.dA * (G.inv11 * ps[a] + G.inv12 * pt[a]);
    gt[a] = G.dA * (G.inv12 * ps[a] + G.inv22 * pt[a]);
  }
}

/// Geometry at every knot of `table` for control points X (#V(0) by 3). `out` is resized once
/// and reused across steps. Throws NumericalError if a knot's metric is degenerate or not
/// finite (a folded or collapsed surface). `threads` > 1 splits the elements among that many
/// threads (engine/core/parallel.h); the result is the same.
void evaluate_knot_geometry(const BasisTable& table, const Points& X, std::vector<KnotGeometry>& out, int threads = 1);

}  // namespace subflow
