// The Willmore element matrices (engine/flow/willmore_element.h) against the integrals written
// out term by term, on random supports and knots: sizes with and without a multiple of the
// vector width, several knots, every matrix and every entry.
#include "engine/flow/willmore_element.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

namespace subflow {
namespace {

struct RandomKnot {
  KnotGeometry G;
  std::vector<double> phi, ps, pt;
};

RandomKnot random_knot(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  RandomKnot k;
  k.G.n = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
  k.G.ns = Eigen::Vector3d(u(rng), u(rng), u(rng));
  k.G.nt = Eigen::Vector3d(u(rng), u(rng), u(rng));
  const double g11 = 1.5 + u(rng), g22 = 1.5 + u(rng), g12 = 0.3 * u(rng), g = g11 * g22 - g12 * g12;
  k.G.inv11 = g22 / g;
  k.G.inv12 = -g12 / g;
  k.G.inv22 = g11 / g;
  k.G.H = u(rng);
  k.G.K = u(rng);
  k.G.dA = 0.5 + 0.5 * u(rng);
  for (int a = 0; a < n; ++a) {
    k.phi.push_back(u(rng));
    k.ps.push_back(u(rng));
    k.pt.push_back(u(rng));
  }
  return k;
}

TEST(WillmoreElementMatrices, MatchTheIntegralsTermByTerm) {
  std::mt19937 rng(11);
  WillmoreElementMatrices element;
  for (int n : {12, 16, 23, 5}) {  // the same object reused across sizes, as in assembly
    std::vector<RandomKnot> knots;
    for (int q = 0; q < 16; ++q) knots.push_back(random_knot(n, rng));
    element.reset(n);
    for (const RandomKnot& k : knots) element.add_knot(k.G, k.phi.data(), k.ps.data(), k.pt.data());
    element.finish();
    const double* upper = element.upper_data();
    const double* transport = element.transport_data();
    const std::size_t packed = element.packed_size(), stride = element.transport_stride();
    double worst = 0;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) {
        double mass = 0, stiffness = 0, coupling[6] = {}, moving[9] = {};
        for (const RandomKnot& k : knots) {
          const KnotGeometry& G = k.G;
          auto gs = [&](int i) { return G.dA * (G.inv11 * k.ps[i] + G.inv12 * k.pt[i]); };
          auto gt = [&](int i) { return G.dA * (G.inv12 * k.ps[i] + G.inv22 * k.pt[i]); };
          const double m = G.dA * k.phi[a] * k.phi[b], l = gs(a) * k.ps[b] + gt(a) * k.pt[b];
          mass += m;
          stiffness += l;
          const Eigen::Matrix3d nn = G.n * G.n.transpose();
          const double nn6[6] = {nn(0, 0), nn(0, 1), nn(0, 2), nn(1, 1), nn(1, 2), nn(2, 2)};
          for (int c = 0; c < 6; ++c) coupling[c] += (2 * (G.H * G.H - G.K) * m - l) * nn6[c];
          const Eigen::Vector3d w = G.ns * gs(b) + G.nt * gt(b);  // ⟨∇n, ∇φ_b⟩ dA
          for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) moving[3 * r + c] += k.phi[a] * G.n[c] * w[r];
        }
        const std::size_t ab = element.packed_index(a, b);
        worst = std::max(worst, std::abs(upper[ab] - mass));
        worst = std::max(worst, std::abs(upper[packed + ab] - stiffness));
        for (int c = 0; c < 6; ++c) worst = std::max(worst, std::abs(upper[(2 + c) * packed + ab] - coupling[c]));
        for (int rc = 0; rc < 9; ++rc)
          worst = std::max(worst, std::abs(transport[rc * stride + static_cast<std::size_t>(a) * n + b] - moving[rc]));
      }
    EXPECT_LT(worst, 1e-12) << "n = " << n;
  }
}

}  // namespace
}  // namespace subflow
