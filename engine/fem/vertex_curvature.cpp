#include "engine/fem/vertex_curvature.h"

#include <array>
#include <cmath>
#include <unordered_map>

#include "engine/fem/basis_table.h"
#include "engine/fem/knot_geometry.h"
#include "engine/fem/local_refinement.h"
#include "engine/patch/regular_cell.h"
#include "engine/patch/regular_patch.h"

namespace subflow {
namespace {

/// Patch parameters of corner i of a quad (first vertex at (0,0)) or triangle.
std::array<double, 2> corner_param(int size, int i) {
  if (size == 4) {
    constexpr double u[4] = {0, 1, 1, 0}, v[4] = {0, 0, 1, 1};
    return {u[i], v[i]};
  }
  constexpr double u[3] = {0, 1, 0}, v[3] = {0, 0, 1};
  return {u[i], v[i]};
}

template <class Basis, std::size_t N>
double patch_h(const Basis& b, const std::array<int, N>& points, const Points& X) {
  Eigen::Vector3d d[5] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                          Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  for (std::size_t l = 0; l < N; ++l) {
    const Eigen::Vector3d p = X.row(points[l]);
    d[0] += b.du[l] * p;
    d[1] += b.dv[l] * p;
    d[2] += b.duu[l] * p;
    d[3] += b.duv[l] * p;
    d[4] += b.dvv[l] * p;
  }
  return mean_curvature(d[0], d[1], d[2], d[3], d[4]);
}

/// H at corner i of face f if f is a regular patch, else NaN.
double regular_corner_h(const Topology& t, const Points& X, int f, int i) {
  const auto [u, v] = corner_param(t.face_size(f), i);
  if (t.face_size(f) == 4) {
    const auto p = quad_patch_points(t, f);
    return p ? patch_h(eval_bspline(u, v), *p, X) : std::nan("");
  }
  const auto p = triangle_patch_points(t, f);
  return p ? patch_h(eval_box_spline(u, v), *p, X) : std::nan("");
}

/// A point of face f near its corner i, inside a regular cell three levels down.
QuadraturePoint near_corner(int size, int i) {
  if (size == 4) {
    const double P[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    const int a = (i + 1) % 4, b = (i + 3) % 4;
    const double u = P[i][0] + 0.1875 * (P[a][0] - P[i][0]) + 0.1875 * (P[b][0] - P[i][0]);
    const double v = P[i][1] + 0.1875 * (P[a][1] - P[i][1]) + 0.1875 * (P[b][1] - P[i][1]);
    return {u, v, 1.0};
  }
  double w[3] = {1.0 / 6, 1.0 / 6, 1.0 / 6};
  w[i] = 2.0 / 3;
  return {w[1], w[2], 1.0};
}

}  // namespace

Eigen::VectorXd sector_mean_curvature(const LevelMesh& level, const LimitMasks& masks) {
  const Topology& t = level.topology;
  const Points& X = level.X;
  Eigen::VectorXd H = Eigen::VectorXd::Zero(masks.num_sectors());
  std::vector<double> sum(masks.num_sectors(), 0.0);
  std::vector<int> count(masks.num_sectors(), 0), fallback(masks.num_sectors(), -1);
  for (int h = 0; h < t.num_halfedges(); ++h) {
    const int s = masks.halfedge_sector[h];
    const int f = t.face_of(h), i = h - t.face_first(f);
    const double value = regular_corner_h(t, X, f, i);
    if (std::isfinite(value)) {
      sum[s] += value;
      ++count[s];
    } else if (fallback[s] < 0) {
      fallback[s] = h;
    }
  }
  NeighbourhoodBuilder builder(t);
  Neighbourhood nb;
  std::unordered_map<std::string, LocalKnots> cache;
  for (int s = 0; s < masks.num_sectors(); ++s) {
    if (count[s] > 0) {
      H(s) = sum[s] / count[s];
      continue;
    }
    const int h = fallback[s];
    const int f = t.face_of(h), i = h - t.face_first(f);
    builder.build(f, nb);
    nb.key += static_cast<char>('0' + i);
    auto it = cache.find(nb.key);
    if (it == cache.end()) {
      const QuadraturePoint point = near_corner(t.face_size(f), i);
      it = cache.emplace(nb.key, evaluate_local(nb, std::span(&point, 1))).first;
    }
    const LocalKnots& local = it->second;
    Eigen::Vector3d d[kNumDerivatives];
    for (auto& x : d) x.setZero();
    for (int j = 0; j < local.num_local; ++j)
      for (int k = 0; k < kNumDerivatives; ++k) d[k] += local.w[0][k * local.num_local + j] * X.row(nb.global[j]).transpose();
    H(s) = mean_curvature(d[kDs], d[kDt], d[kDss], d[kDst], d[kDtt]);
  }
  return H;
}

Tessellation limit_tessellation_with_curvature(const Topology& topology, const Points& X0, int level) {
  const LevelMesh m = refine_to_level(topology, X0, level);
  const LimitMasks masks = limit_masks(m.topology);
  Tessellation out = tessellate_level(m, masks);
  out.mean_curvature = sector_mean_curvature(m, masks);
  return out;
}

}  // namespace subflow
