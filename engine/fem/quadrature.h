#pragma once
// Gaussian quadrature on the faces of M(k) and on boundary-curve segments (seed §3.4,
// Tables 1–2; ENGINE.md §4), and the choice of the quadrature level k.

#include <array>

#include "engine/mesh/control_mesh.h"
#include "engine/mesh/topology.h"

namespace subflow {

struct QuadraturePoint {
  double u, v;    // face parameters: quads (0,0)-(1,1), triangles barycentric (1-u-v, u, v)
  double weight;  // includes the reference area (1 for the unit square, 1/2 for the triangle)
};

/// 2x2 Gauss–Legendre on the unit square, degree 3.
const std::array<QuadraturePoint, 4>& quad_rule();
/// The degree-3 four-point rule on the unit triangle: centroid −27/48 and (3/5, 1/5, 1/5)
/// with its permutations at 25/48, times the area 1/2. (The seed's Table 2 prints
/// (11/15, 2/15, 2/15); with a centroid those cannot be of degree 3: a misprint.)
const std::array<QuadraturePoint, 4>& triangle_rule();
/// 4-point Gauss–Legendre on [0, 1]: (node, weight) pairs for boundary-curve segments.
const std::array<std::array<double, 2>, 4>& line_rule();

/// Largest quadrature level accepted (memory grows like 4^k).
inline constexpr int kMaxQuadratureLevel = 4;

/// \brief The seed's rule (eq. (7)): the smallest k >= min_level with h_k^4 < epsilon, h_k the
/// longest edge of M(k). Not scale-invariant: epsilon is in units of length^4.
/// \throws InvalidInputError (pointer /flow/quadrature_epsilon) when no k <= kMaxQuadratureLevel
/// satisfies it.
int quadrature_level_for(const Topology& topology, const Points& X0, double epsilon, int min_level);

}  // namespace subflow
