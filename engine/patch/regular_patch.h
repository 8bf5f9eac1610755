#pragma once
// Exact evaluation of regular patches (seed §3.3, ENGINE.md §3): the 12 quartic box-spline
// functions of a regular Loop triangle and the 16 bicubic B-spline functions of a regular
// Catmull–Clark quad, with first and second parametric derivatives.

#include <array>

namespace subflow {

/// Values and derivatives of the N basis functions of one patch at one parameter point.
template <int N>
struct PatchBasis {
  static constexpr int size = N;
  std::array<double, N> f{}, du{}, dv{}, duu{}, duv{}, dvv{};
};

using TriangleBasis = PatchBasis<12>;
using QuadBasis = PatchBasis<16>;

/// Loop box-spline basis at (u, v) of triangle (4, 7, 8) in the numbering of ENGINE.md §3.1
/// (index i-1 holds label i): (u, v) = (0, 0) at 4, (1, 0) at 7, (0, 1) at 8.
TriangleBasis eval_box_spline(double u, double v);

/// Bicubic B-spline basis at (u, v) of face 6-7-11-10 in the row-by-row numbering of
/// ENGINE.md §3.2 (index i-1 holds label i).
QuadBasis eval_bspline(double u, double v);

/// Uniform cubic B-spline basis N0..N3 and derivatives at t in [0, 1] (ENGINE.md §3.2).
struct CubicBasis {
  std::array<double, 4> f, d1, d2;
};
CubicBasis eval_cubic_bspline(double t);

}  // namespace subflow
