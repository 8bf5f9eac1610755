#include "engine/flow/regularization.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "engine/core/errors.h"
#include "engine/core/sparse_rows.h"
#include "engine/mesh/vector_area.h"
#include "engine/subdivision/limit.h"

namespace subflow {
namespace {

using Vec3 = Eigen::Vector3d;

constexpr double kSolverTolerance = 1e-10;  // relative residual of every solve (ENGINE.md §9)
constexpr double kStallFraction = 1e-4;     // "stalled": E fell by less than this, relative

Vec3 row(const Points& X, int v) { return X.row(v).transpose(); }

std::string edge_name(int a, int b) {
  std::ostringstream s;
  s << "(" << a << ", " << b << ")";
  return s.str();
}

}  // namespace

double target_edge_length(const Topology& t, const Points& X) {
  double tri_area = 0, quad_area = 0;
  int tris = 0, quads = 0;
  for (int f = 0; f < t.num_faces(); ++f) {
    const double area = face_vector_area(t, X, f).norm();
    if (t.face(f).is_quad()) {
      quad_area += area;
      ++quads;
    } else {
      tri_area += area;
      ++tris;
    }
  }
  // An equilateral triangle of side s has area (√3/4) s², so s = 2·3^(−1/4)·√area (seed §4).
  const double tri_term = tris > 0 ? 2.0 * std::pow(3.0, -0.25) * std::sqrt(tri_area / tris) : 0.0;
  const double quad_term = quads > 0 ? std::sqrt(quad_area / quads) : 0.0;
  if (tris > 0 && quads > 0) return 0.5 * (tri_term + quad_term);
  return tri_term + quad_term;
}

std::vector<char> fixed_vertices(const Topology& t) {
  std::vector<char> fixed(t.num_vertices(), 0);
  for (int v = 0; v < t.num_vertices(); ++v) fixed[v] = t.kind(v) != VertexKind::Smooth ? 1 : 0;
  return fixed;
}

Regularizer::Regularizer(const Topology& t, std::vector<char> fixed) : topo_(t), fixed_(std::move(fixed)) {
  if (static_cast<int>(fixed_.size()) != t.num_vertices())
    throw std::invalid_argument("regularisation: " + std::to_string(fixed_.size()) + " fixed flags for " +
                                std::to_string(t.num_vertices()) + " vertices");
  unknown_.assign(t.num_vertices(), -1);
  for (int v = 0; v < t.num_vertices(); ++v)
    if (!fixed_[v]) {
      unknown_[v] = static_cast<int>(moving_.size());
      moving_.push_back(v);
    }
  const int n = num_moving();

  // Edge neighbours of the unknowns, and the edges that enter E and the spread.
  nb_first_.assign(1, 0);
  for (int u = 0; u < n; ++u) {
    t.for_each_edge(moving_[u], [&](int, int w) { nb_.push_back({w, -1}); });
    nb_first_.push_back(static_cast<int>(nb_.size()));
  }
  for (int e = 0; e < t.num_edges(); ++e) {
    const auto [a, b] = t.edge_vertices(e);
    const int movers = (fixed_[a] ? 0 : 1) + (fixed_[b] ? 0 : 1);
    if (movers == 0) continue;
    edges_.emplace_back(a, b);
    edge_weight_.push_back(0.5 * movers);  // E counts an edge once per moving endpoint
  }

  // Tangent masks of the moving vertices with a closed ring (one sector): rows of limit_masks.
  limit_normal_.assign(n, 0);
  if (n > 0) {
    const LimitMasks masks = limit_masks(t);
    SparseRowBuilder b1(n, t.num_vertices()), b2(n, t.num_vertices());
    for (int u = 0; u < n; ++u) {
      const int v = moving_[u];
      const auto out = t.outgoing(v);
      const bool closed_ring = (t.kind(v) == VertexKind::Smooth || t.kind(v) == VertexKind::Dart) && !out.empty();
      if (closed_ring) {
        const int s = masks.halfedge_sector[out.front()];
        if (s >= 0) {
          limit_normal_[u] = 1;
          for (SparseMatrix::InnerIterator it(masks.tangent1, s); it; ++it) b1.add(static_cast<int>(it.col()), it.value());
          for (SparseMatrix::InnerIterator it(masks.tangent2, s); it; ++it) b2.add(static_cast<int>(it.col()), it.value());
        }
      }
      b1.end_row();
      b2.end_row();
    }
    T1_ = b1.build();
    T2_ = b2.build();
  }
  build_pattern();
}

// Block row u holds full 3×3 blocks at block columns {u} ∪ {moving neighbours}, sorted, so
// the entry (3u + a, 3c + b) of the block at rank r sits at outer(3u + a) + 3r + b, and
// outer(3u + a) = outer(3u) + a · (3 · #blocks).
void Regularizer::build_pattern() {
  const int n = num_moving();
  self_slot_.assign(n, 0);
  row_stride_.assign(n, 0);
  std::vector<int> outer(3 * n + 1, 0), inner;
  std::vector<int> blocks;
  for (int u = 0; u < n; ++u) {
    blocks.assign(1, u);
    for (int k = nb_first_[u]; k < nb_first_[u + 1]; ++k)
      if (const int c = unknown_[nb_[k].vertex]; c >= 0) blocks.push_back(c);
    std::sort(blocks.begin(), blocks.end());
    const int width = 3 * static_cast<int>(blocks.size());
    const int start = static_cast<int>(inner.size());
    for (int a = 0; a < 3; ++a) {
      for (int c : blocks)
        for (int b = 0; b < 3; ++b) inner.push_back(3 * c + b);
      outer[3 * u + a + 1] = static_cast<int>(inner.size());
    }
    auto rank = [&](int c) { return static_cast<int>(std::lower_bound(blocks.begin(), blocks.end(), c) - blocks.begin()); };
    row_stride_[u] = width;
    self_slot_[u] = start + 3 * rank(u);
    for (int k = nb_first_[u]; k < nb_first_[u + 1]; ++k)
      if (const int c = unknown_[nb_[k].vertex]; c >= 0) nb_[k].slot = start + 3 * rank(c);
  }
  A_.resize(3 * n, 3 * n);
  A_.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), A_.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), A_.innerIndexPtr());
  std::fill(A_.valuePtr(), A_.valuePtr() + inner.size(), 0.0);
  rhs_.resize(3 * n);
  delta_.resize(3 * n);
  T1X_.resize(n, 3);
  T2X_.resize(n, 3);
  solver_.setTolerance(kSolverTolerance);
}

double Regularizer::energy(const Points& X, double a) const {
  double E = 0;
  for (std::size_t e = 0; e < edges_.size(); ++e) {
    const double d = (X.row(edges_[e].first) - X.row(edges_[e].second)).norm() - a;
    E += edge_weight_[e] * d * d;
  }
  return E;
}

void Regularizer::edge_range(const Points& X, double& l_min, double& l_max) const {
  l_min = std::numeric_limits<double>::infinity();
  l_max = 0;
  for (const auto& [a, b] : edges_) {
    const double l = (X.row(a) - X.row(b)).norm();
    l_min = std::min(l_min, l);
    l_max = std::max(l_max, l);
  }
}

Vec3 Regularizer::normal(const Points& X, int u) const {
  if (limit_normal_[u]) {
    const Vec3 n = Vec3(T1X_.row(u)).cross(Vec3(T2X_.row(u)));
    const double len = n.norm();
    if (len > 0 && std::isfinite(len)) return n / len;
  }
  const Vec3 n = vertex_vector_area(topo_, X, moving_[u]);  // area-weighted control normal
  const double len = n.norm();
  if (!(len > 0) || !std::isfinite(len))
    throw NumericalError("regularisation: no tangent plane at vertex " + std::to_string(moving_[u]) +
                         " (degenerate limit and control normals)");
  return n / len;
}

// One step of the split scheme, in displacement form (see the header):
//   δ_i + τ P_i Σ_{j moving} (δ_i − δ_j) = −τ P_i Σ_j (l_ij − a)(x_i − x_j)/l_ij.
void Regularizer::iterate(Points& X, double a, double tau, RegularizationResult& r) {
  const int n = num_moving();
  T1X_.noalias() = T1_ * X;
  T2X_.noalias() = T2_ * X;
  double* values = A_.valuePtr();
  for (int u = 0; u < n; ++u) {
    const int i = moving_[u];
    const Vec3 nu = normal(X, u);
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - nu * nu.transpose();
    const Vec3 xi = row(X, i);
    Vec3 g = Vec3::Zero();
    for (int k = nb_first_[u]; k < nb_first_[u + 1]; ++k) {
      const Vec3 d = xi - row(X, nb_[k].vertex);
      const double l = d.norm();
      if (!(l > 0))
        throw NumericalError("regularisation: zero-length edge " + edge_name(i, nb_[k].vertex) + " at a moving vertex");
      g += (1.0 - a / l) * d;
    }
    rhs_.segment<3>(3 * u) = -tau * (P * g);
    const int stride = row_stride_[u];
    const double degree = nb_first_[u + 1] - nb_first_[u];
    const Eigen::Matrix3d S = Eigen::Matrix3d::Identity() + (tau * degree) * P;
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) values[self_slot_[u] + p * stride + q] = S(p, q);
    for (int k = nb_first_[u]; k < nb_first_[u + 1]; ++k) {
      const int slot = nb_[k].slot;
      if (slot < 0) continue;  // fixed neighbour: its x_j^{k+1} = x_j^k is data
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q) values[slot + p * stride + q] = -tau * P(p, q);
    }
  }

  if (rhs_.isZero(0.0)) {  // at rest (Eigen would report its iteration cap for a zero rhs)
    r.solver_iterations = 0;
    r.solver_residual = 0;
    return;
  }
  solver_.compute(A_);
  delta_ = solver_.solve(rhs_);  // zero guess for δ = warm start at x^k
  r.solver_iterations = static_cast<int>(solver_.iterations());
  r.solver_residual = solver_.error();
  if (solver_.info() != Eigen::Success || !std::isfinite(r.solver_residual) || r.solver_residual > kSolverTolerance) {
    std::ostringstream s;
    s << "regularisation: BiCGSTAB did not converge (" << r.solver_iterations << " iterations, relative residual "
      << r.solver_residual << ", tolerance " << kSolverTolerance << ", tau " << tau << ")";
    throw NumericalError(s.str());
  }
  if (!delta_.allFinite()) throw NumericalError("regularisation: the solve produced non-finite displacements");
  for (int u = 0; u < n; ++u) X.row(moving_[u]) += delta_.segment<3>(3 * u).transpose();
}

RegularizationResult Regularizer::run(Points& X, const RegularizationOptions& options) {
  const std::string p = "/flow/regularization";
  if (!(options.time_step > 0) || !std::isfinite(options.time_step))
    throw InvalidInputError(p + "/time_step", "regularisation time step must be positive and finite");
  if (options.max_iterations < 0) throw InvalidInputError(p + "/max_iterations", "must be >= 0");
  if (X.rows() != topo_.num_vertices())
    throw std::invalid_argument("regularisation: " + std::to_string(X.rows()) + " positions for " +
                                std::to_string(topo_.num_vertices()) + " vertices");
  if (!X.allFinite()) throw NumericalError("regularisation: non-finite control point positions");

  const double a = target_edge_length(topo_, X);
  RegularizationResult r;
  auto is_regular = [&](double& spread) {
    double l_min = 0, l_max = 0;
    edge_range(X, l_min, l_max);
    if (edges_.empty()) {
      spread = 0;
      return true;
    }
    spread = l_max - l_min;
    return spread < 0.5 * l_min;  // seed §4
  };

  r.energy_before = r.energy_after = energy(X, a);
  const bool regular = is_regular(r.spread_before);
  r.spread_after = r.spread_before;
  if (regular) {
    r.stop = "regular";
    return r;
  }
  r.stop = "max_iterations";
  double E = r.energy_before;
  for (int it = 0; it < options.max_iterations; ++it) {
    iterate(X, a, options.time_step, r);
    ++r.iterations;
    const double E_new = energy(X, a);
    r.energy_after = E_new;
    if (is_regular(r.spread_after)) {
      r.stop = "regular";
      break;
    }
    if (E - E_new < kStallFraction * E) {
      r.stop = "stalled";
      break;
    }
    E = E_new;
  }
  return r;
}

RegularizationResult regularize(const Topology& t, Points& X, const std::vector<char>& fixed, const RegularizationOptions& options) {
  Regularizer reg(t, fixed);
  return reg.run(X, options);
}

}  // namespace subflow
