#include "engine/flow/willmore_element.h"

#include <algorithm>
#include <cstdint>

namespace subflow {
namespace {

/// The scalars of one knot that the kernel needs.
struct KnotScalars {
  double dA, curvature;  // area weight, 2(H² − K)
  double n[3];           // unit normal
  double nn[6];          // n nᵀ: xx, xy, xz, yy, yz, zz
};

/// Row a, b ≥ a, of the packed matrices. Separate restrict-qualified outputs and a unit-stride
/// loop, so that it vectorises.
inline void symmetric_row(int count, const double* __restrict phi, const double* __restrict ps,
                          const double* __restrict pt, double ma, double ga, double ha, const KnotScalars& k,
                          double* __restrict mass, double* __restrict stiff, double* __restrict c0,
                          double* __restrict c1, double* __restrict c2, double* __restrict c3,
                          double* __restrict c4, double* __restrict c5) {
  const double curvature = k.curvature, nn0 = k.nn[0], nn1 = k.nn[1], nn2 = k.nn[2], nn3 = k.nn[3], nn4 = k.nn[4],
               nn5 = k.nn[5];
  for (int j = 0; j < count; ++j) {
    const double m = ma * phi[j], l = ga * ps[j] + ha * pt[j], c = curvature * m - l;
    mass[j] += m;
    stiff[j] += l;
    c0[j] += c * nn0;
    c1[j] += c * nn1;
    c2[j] += c * nn2;
    c3[j] += c * nn3;
    c4[j] += c * nn4;
    c5[j] += c * nn5;
  }
}

/// Row a of the nine transport blocks: (r, c) gains φ_a n_c w_r[b].
inline void transport_row(int count, const double* __restrict w0, const double* __restrict w1,
                          const double* __restrict w2, double f0, double f1, double f2, double* __restrict d0,
                          double* __restrict d1, double* __restrict d2, double* __restrict d3,
                          double* __restrict d4, double* __restrict d5, double* __restrict d6,
                          double* __restrict d7, double* __restrict d8) {
  for (int b = 0; b < count; ++b) {
    d0[b] += f0 * w0[b];
    d1[b] += f1 * w0[b];
    d2[b] += f2 * w0[b];
    d3[b] += f0 * w1[b];
    d4[b] += f1 * w1[b];
    d5[b] += f2 * w1[b];
    d6[b] += f0 * w2[b];
    d7[b] += f1 * w2[b];
    d8[b] += f2 * w2[b];
  }
}

/// One knot's share: gs, gt are dA G⁻¹(φ_s, φ_t), w the three rows n_s gs + n_t gt.
__attribute__((target_clones("arch=x86-64-v3", "default")))
void knot_kernel(int n, const double* phi, const double* ps, const double* pt, const double* gs, const double* gt,
                 const double* w, const KnotScalars& k, std::size_t packed, double* upper, std::size_t full,
                 double* transport) {
  std::size_t row = 0;
  for (int a = 0; a < n; ++a) {
    double* r = upper + row;
    symmetric_row(n - a, phi + a, ps + a, pt + a, k.dA * phi[a], gs[a], gt[a], k, r, r + packed, r + 2 * packed,
                  r + 3 * packed, r + 4 * packed, r + 5 * packed, r + 6 * packed, r + 7 * packed);
    row += static_cast<std::size_t>(n - a);
  }
  for (int a = 0; a < n; ++a) {
    double* d = transport + static_cast<std::size_t>(a) * n;
    transport_row(n, w, w + n, w + 2 * n, phi[a] * k.n[0], phi[a] * k.n[1], phi[a] * k.n[2], d, d + full,
                  d + 2 * full, d + 3 * full, d + 4 * full, d + 5 * full, d + 6 * full, d + 7 * full, d + 8 * full);
  }
}

}  // namespace

void WillmoreElementMatrices::reset(int n) {
  n_ = n;
  packed_ = static_cast<std::size_t>(n) * (n + 1) / 2;
  // The nine transport blocks are written in one loop; with n² entries apart (2 KB for n = 16)
  // every other stream would sit a multiple of 4 KB from another, and the CPU would take loads
  // and stores of different streams for the same address (4K aliasing). A cache line between
  // them avoids it; so does one between the buffers below.
  full_ = static_cast<std::size_t>(n) * n + 8;
  constexpr std::size_t kLine = 8;  // doubles per cache line
  auto lines = [](std::size_t count) { return (count + kLine - 1) / kLine * kLine + kLine; };
  const std::size_t upper = lines(8 * packed_), transport = lines(9 * full_), gradient = lines(n);
  storage_.resize(upper + transport + 2 * gradient + lines(3 * static_cast<std::size_t>(n)) + kLine);
  double* base = storage_.data();
  base += (kLine - (reinterpret_cast<std::uintptr_t>(base) / sizeof(double)) % kLine) % kLine;
  upper_ = base;
  transport_ = upper_ + upper;
  gs_ = transport_ + transport;
  gt_ = gs_ + gradient;
  w_ = gt_ + gradient;
  std::fill(upper_, upper_ + 8 * packed_, 0.0);
  std::fill(transport_, transport_ + 9 * full_, 0.0);
}

void WillmoreElementMatrices::add_knot(const KnotGeometry& G, const double* phi, const double* ps, const double* pt) {
  scaled_metric_gradients(G, ps, pt, n_, gs_, gt_);
  for (int r = 0; r < 3; ++r)
    for (int b = 0; b < n_; ++b) w_[r * n_ + b] = G.ns[r] * gs_[b] + G.nt[r] * gt_[b];
  const Eigen::Vector3d& n = G.n;
  const KnotScalars k{G.dA,
                      2 * (G.H * G.H - G.K),
                      {n.x(), n.y(), n.z()},
                      {n.x() * n.x(), n.x() * n.y(), n.x() * n.z(), n.y() * n.y(), n.y() * n.z(), n.z() * n.z()}};
  knot_kernel(n_, phi, ps, pt, gs_, gt_, w_, k, packed_, upper_, full_, transport_);
}

}  // namespace subflow
