#include "engine/flow/willmore_element.h"

#include <algorithm>
#include <cstdint>
#include <cstring>

namespace subflow {
namespace {

// Four doubles (GCC/Clang vector extension): one AVX register on x86-64-v3, two SSE2 ones on
// the baseline. GCC warns that such values are passed differently with and without AVX; here
// they never cross a call (the helpers are lambdas inlined into each clone).
#pragma GCC diagnostic ignored "-Wpsabi"
typedef double Lanes __attribute__((vector_size(32)));

/// The rows add_knot() records per knot, each `width` long.
enum KnotRow : int { kPhi, kPhiS, kPhiT, kGradS, kGradT, kW0, kW1, kW2, kKnotRows };

/// A cache-line-aligned pointer into `storage`, with room for `count` doubles after it.
double* aligned(std::vector<double>& storage, std::size_t count) {
  constexpr std::size_t kLine = 8;
  if (storage.size() < count + kLine) storage.resize(count + kLine);
  double* base = storage.data();
  return base + (kLine - (reinterpret_cast<std::uintptr_t>(base) / sizeof(double)) % kLine) % kLine;
}

/// The sums over the knots. Row a against four columns b at a time: the symmetric matrices for
/// b ≥ a (packed rows), then the nine transport blocks for every b.
__attribute__((target_clones("arch=x86-64-v3", "default")))
void sum_knots(int n, int width, int knots, const double* rows, const WillmoreKnotScalars* scalars, std::size_t packed,
               double* upper, std::size_t stride, double* transport) {
  // Lambdas, so that they are compiled for each clone's target (and pass Lanes in registers).
  auto load = [](const double* p) {
    Lanes v;
    std::memcpy(&v, p, sizeof v);
    return v;
  };
  auto splat = [](double x) { return Lanes{x, x, x, x}; };
  const std::size_t per_knot = static_cast<std::size_t>(kKnotRows) * width;
  auto row = [&](const double* r, KnotRow which) { return r + static_cast<std::size_t>(which) * width; };
  std::size_t row_start = 0;  // packed index of (a, a)
  for (int a = 0; a < n; ++a) {
    for (int j = a / 4 * 4; j < n; j += 4) {
      Lanes mass = {}, stiffness = {}, c0 = {}, c1 = {}, c2 = {}, c3 = {}, c4 = {}, c5 = {};
      for (int q = 0; q < knots; ++q) {
        const double* r = rows + q * per_knot;
        const WillmoreKnotScalars& k = scalars[q];
        const Lanes m = splat(k.dA * r[a]) * load(r + j);
        const Lanes l = splat(row(r, kGradS)[a]) * load(row(r, kPhiS) + j) + splat(row(r, kGradT)[a]) * load(row(r, kPhiT) + j);
        const Lanes c = splat(k.curvature) * m - l;
        mass += m;
        stiffness += l;
        c0 += splat(k.nn[0]) * c;
        c1 += splat(k.nn[1]) * c;
        c2 += splat(k.nn[2]) * c;
        c3 += splat(k.nn[3]) * c;
        c4 += splat(k.nn[4]) * c;
        c5 += splat(k.nn[5]) * c;
      }
      const Lanes* sums[8] = {&mass, &stiffness, &c0, &c1, &c2, &c3, &c4, &c5};
      if (j >= a && j + 4 <= n) {  // all four lanes in this row: one store per matrix
        const std::size_t ab = row_start + static_cast<std::size_t>(j - a);
        for (int s = 0; s < 8; ++s) std::memcpy(upper + s * packed + ab, sums[s], sizeof(Lanes));
      } else {
        for (int t = 0; t < 4; ++t) {
          const int b = j + t;
          if (b < a || b >= n) continue;
          const std::size_t ab = row_start + static_cast<std::size_t>(b - a);
          for (int s = 0; s < 8; ++s) upper[s * packed + ab] = (*sums[s])[t];
        }
      }
    }
    row_start += static_cast<std::size_t>(n - a);
    for (int j = 0; j < n; j += 4) {
      Lanes d[9] = {};
      for (int q = 0; q < knots; ++q) {
        const double* r = rows + q * per_knot;
        const WillmoreKnotScalars& k = scalars[q];
        const double phi = r[a];
        const Lanes f0 = splat(phi * k.n[0]), f1 = splat(phi * k.n[1]), f2 = splat(phi * k.n[2]);
        const Lanes w0 = load(row(r, kW0) + j), w1 = load(row(r, kW1) + j), w2 = load(row(r, kW2) + j);
        d[0] += f0 * w0;
        d[1] += f1 * w0;
        d[2] += f2 * w0;
        d[3] += f0 * w1;
        d[4] += f1 * w1;
        d[5] += f2 * w1;
        d[6] += f0 * w2;
        d[7] += f1 * w2;
        d[8] += f2 * w2;
      }
      // Four lanes at once: past the row's end they land on the next row's first entries,
      // written after this one, or on the padding after the last row (reset()).
      for (int rc = 0; rc < 9; ++rc)
        std::memcpy(transport + rc * stride + static_cast<std::size_t>(a) * n + j, &d[rc], sizeof(Lanes));
    }
  }
}

}  // namespace

void WillmoreElementMatrices::reset(int n) {
  n_ = n;
  width_ = (n + 3) / 4 * 4;
  packed_ = static_cast<std::size_t>(n) * (n + 1) / 2;
  // The nine transport blocks n² entries apart (2 KB for n = 16) would put every other one a
  // multiple of 4 KB from another, which the CPU's store forwarding takes for the same address
  // (4K aliasing); a cache line between them avoids it.
  full_ = static_cast<std::size_t>(n) * n + 8;
  upper_ = aligned(upper_storage_, 8 * packed_);
  transport_ = aligned(transport_storage_, 9 * full_);
  knots_.clear();
}

void WillmoreElementMatrices::add_knot(const KnotGeometry& G, const double* phi, const double* ps, const double* pt) {
  const std::size_t width = static_cast<std::size_t>(width_), per_knot = kKnotRows * width;
  const std::size_t first = knots_.size() * per_knot;
  if (rows_.size() < first + per_knot) rows_.resize(first + per_knot);
  double* r = rows_.data() + first;
  // One pass fills all eight rows (a loop that only copied would become a memmove call per row,
  // costly at these lengths): gs, gt = dA G⁻¹(φ_s, φ_t) and w_c = ⟨∇n_c, ∇φ⟩ dA.
  const double s11 = G.dA * G.inv11, s12 = G.dA * G.inv12, s22 = G.dA * G.inv22;
  double *value = r + kPhi * width, *ds = r + kPhiS * width, *dt = r + kPhiT * width, *grad_s = r + kGradS * width,
         *grad_t = r + kGradT * width, *w0 = r + kW0 * width, *w1 = r + kW1 * width, *w2 = r + kW2 * width;
  for (int b = 0; b < n_; ++b) {
    const double gs = s11 * ps[b] + s12 * pt[b], gt = s12 * ps[b] + s22 * pt[b];
    value[b] = phi[b];
    ds[b] = ps[b];
    dt[b] = pt[b];
    grad_s[b] = gs;
    grad_t[b] = gt;
    w0[b] = G.ns[0] * gs + G.nt[0] * gt;
    w1[b] = G.ns[1] * gs + G.nt[1] * gt;
    w2[b] = G.ns[2] * gs + G.nt[2] * gt;
  }
  for (int k = 0; k < kKnotRows; ++k)  // the padding lanes, read by the last group of four
    for (std::size_t b = static_cast<std::size_t>(n_); b < width; ++b) r[k * width + b] = 0.0;
  const Eigen::Vector3d& n = G.n;
  knots_.push_back({G.dA,
                    2 * (G.H * G.H - G.K),
                    {n.x(), n.y(), n.z()},
                    {n.x() * n.x(), n.x() * n.y(), n.x() * n.z(), n.y() * n.y(), n.y() * n.z(), n.z() * n.z()}});
}

void WillmoreElementMatrices::finish() {
  sum_knots(n_, width_, static_cast<int>(knots_.size()), rows_.data(), knots_.data(), packed_, upper_, full_, transport_);
}

}  // namespace subflow
