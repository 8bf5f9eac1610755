#pragma once
// The element matrices of the Willmore block system (willmore_flow.h) over one element's
// support of n basis functions and its knots:
//   mass       ∫ φ_a φ_b dA                      (symmetric: upper triangle, packed by rows)
//   stiffness  ∫ ⟨∇φ_a, ∇φ_b⟩ dA                 (packed)
//   coupling   ∫ (2(H² − K) φ_a φ_b − ⟨∇φ_a, ∇φ_b⟩) n nᵀ dA, its six distinct entries (packed)
//   transport  ∫ φ_a ⟨∇n, ∇φ_b⟩ nᵀ dA, nine full n×n blocks (not symmetric)
// This is most of the work of a Willmore step. add_knot() only records each knot's values;
// finish() sums over the knots with the sums of four entries at a time held in registers, so
// that the seventeen matrices are written once instead of read and written at every knot.
// That kernel is built twice, for x86-64-v3 (AVX2 + FMA) and the baseline, and picked at load
// time for the CPU that runs it.

#include <cstddef>
#include <vector>

#include "engine/fem/knot_geometry.h"

namespace subflow {

/// Per knot of an element: area weight, 2(H² − K), the normal and n nᵀ (xx, xy, xz, yy, yz, zz).
struct WillmoreKnotScalars {
  double dA, curvature, n[3], nn[6];
};

class WillmoreElementMatrices {
 public:
  /// Starts the matrices of a support of n functions (no knots yet).
  void reset(int n);
  /// Adds one knot; phi, ps, pt: the support's values and derivatives there.
  void add_knot(const KnotGeometry& G, const double* phi, const double* ps, const double* pt);
  /// Sums the knots added since reset() into the matrices (read them only after this).
  void finish();

  /// Index of (a, b) in the packed upper triangles (either order).
  std::size_t packed_index(int a, int b) const {
    const std::size_t lo = static_cast<std::size_t>(a < b ? a : b), hi = static_cast<std::size_t>(a < b ? b : a);
    return lo * n_ - lo * (lo - 1) / 2 + (hi - lo);
  }
  /// The matrices as raw arrays, for the scatter loop (which, holding them in locals, need not
  /// reload them after each store into the matrix). Upper triangles, `packed_size()` entries
  /// each at packed_index(a, b), in the order mass, stiffness, then the coupling's six entries
  /// (xx, xy, xz, yy, yz, zz); the transport block (r, c) starts (3r + c)·`transport_stride()`
  /// on, with entry (a, b) at a·n + b.
  const double* upper_data() const { return upper_; }
  const double* transport_data() const { return transport_; }
  std::size_t packed_size() const { return packed_; }
  std::size_t transport_stride() const { return full_; }  // entries from one transport block to the next

 private:
  int n_ = 0, width_ = 0;  // support size; rows padded with zeros to a multiple of 4
  std::size_t packed_ = 0, full_ = 0;
  std::vector<double> upper_storage_, transport_storage_;
  double *upper_ = nullptr, *transport_ = nullptr;
  std::vector<WillmoreKnotScalars> knots_;
  std::vector<double> rows_;  // per knot: rows φ, φ_s, φ_t, gs, gt, w0, w1, w2 of width_ (add_knot)
};

}  // namespace subflow
