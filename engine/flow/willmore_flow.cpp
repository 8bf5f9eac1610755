#include "engine/flow/willmore_flow.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "engine/core/errors.h"

namespace subflow {

WillmorePattern build_willmore_pattern(const Topology& t, const BasisTable& table, Pieces pieces,
                                       std::vector<ConormalSide> sides) {
  WillmorePattern p;
  p.pieces = std::move(pieces);
  p.sides = std::move(sides);
  const std::vector<char> moving = moving_vertices(t);
  const int V = t.num_vertices();
  p.x_block.assign(V, -1);
  p.y_block_interior.assign(V, -1);
  for (int v = 0; v < V; ++v)
    if (moving[v]) {
      p.x_block[v] = p.num_blocks++;
      p.y_block_interior[v] = p.num_blocks++;
    }
  std::map<std::pair<int, int>, int> side_of;
  for (const ConormalSide& s : p.sides) {
    p.side_block.push_back(p.num_blocks);
    side_of[{s.vertex, s.piece}] = p.num_blocks++;
  }
  auto y_block = [&](int v, int piece) {
    if (p.y_block_interior[v] >= 0) return p.y_block_interior[v];
    auto it = side_of.find({v, piece});
    return it == side_of.end() ? -1 : it->second;
  };
  // Visits every (a, b) of every element with the blocks of a's and b's unknowns (or -1).
  auto for_each_pair = [&](auto&& fn) {
    for (int e = 0; e < table.num_elements; ++e) {
      const int n = table.support_size(e), piece = p.pieces.face_piece[e];
      const int* s = table.element_support(e);
      for (int a = 0; a < n; ++a) {
        const int xa = p.x_block[s[a]], ya = y_block(s[a], piece);
        for (int b = 0; b < n; ++b) fn(e, xa, ya, p.x_block[s[b]], y_block(s[b], piece));
      }
    }
  };
  // Block pattern.
  std::vector<std::vector<int>> row(p.num_blocks);
  for_each_pair([&](int, int xa, int ya, int xb, int yb) {
    if (xa >= 0 && xb >= 0) row[xa].push_back(xb);
    if (xa >= 0 && yb >= 0) row[xa].push_back(yb);
    if (ya >= 0 && xb >= 0) row[ya].push_back(xb);
    if (ya >= 0 && yb >= 0) row[ya].push_back(yb);
  });
  for (auto& r : row) {
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
  }
  // Scalar CSR with full 3x3 blocks: row 3R + r holds 3 columns per block of block row R.
  const int N = 3 * p.num_blocks;
  std::vector<int> outer(N + 1, 0), inner;
  for (int R = 0; R < p.num_blocks; ++R)
    for (int r = 0; r < 3; ++r) {
      for (int C : row[R])
        for (int c = 0; c < 3; ++c) inner.push_back(3 * C + c);
      outer[3 * R + r + 1] = static_cast<int>(inner.size());
    }
  p.matrix.resize(N, N);
  p.matrix.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), p.matrix.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), p.matrix.innerIndexPtr());
  std::fill(p.matrix.valuePtr(), p.matrix.valuePtr() + inner.size(), 0.0);
  // Scatter: position of each block within its block row.
  auto position = [&](int R, int C) {
    if (R < 0 || C < 0) return -1;
    return static_cast<int>(std::lower_bound(row[R].begin(), row[R].end(), C) - row[R].begin());
  };
  p.scatter_first.push_back(0);
  int current = 0;
  for_each_pair([&](int e, int xa, int ya, int xb, int yb) {
    for (; current < e; ++current) p.scatter_first.push_back(p.scatter.size());
    p.scatter.push_back(position(xa, xb));
    p.scatter.push_back(position(xa, yb));
    p.scatter.push_back(position(ya, xb));
    p.scatter.push_back(position(ya, yb));
  });
  for (; current < table.num_elements; ++current) p.scatter_first.push_back(p.scatter.size());
  p.y_of_support.resize(table.support.size());
  for (int e = 0; e < table.num_elements; ++e)
    for (int a = table.support_first[e]; a < table.support_first[e + 1]; ++a)
      p.y_of_support[a] = y_block(table.support[a], p.pieces.face_piece[e]);
  return p;
}

WillmoreStepper::WillmoreStepper(const BasisTable& table, const WillmorePattern& pattern)
    : table_(table), pattern_(pattern), A_(pattern.matrix), rhs_(3 * pattern.num_blocks) {}

void WillmoreStepper::assemble(const std::vector<KnotGeometry>& geometry, const Points& X, double tau) {
  std::fill(A_.valuePtr(), A_.valuePtr() + A_.nonZeros(), 0.0);
  rhs_.setZero();
  const WillmorePattern& p = pattern_;
  // Boundary integrals: ½ b on the rows of the sides' 𝐇 blocks.
  for (std::size_t i = 0; i < p.sides.size(); ++i) rhs_.segment<3>(3 * p.side_block[i]) += 0.5 * p.sides[i].integral;

  for (int e = 0; e < table_.num_elements; ++e) {
    const int n = table_.support_size(e);
    const int* s = table_.element_support(e);
    const int* y_of = p.y_of_support.data() + table_.support_first[e];
    // The element matrices are symmetric in (a, b) and n nᵀ is symmetric: accumulate the upper
    // triangle a ≤ b only, row by row (packed), and the six distinct entries of each coupling.
    const std::size_t packed = static_cast<std::size_t>(n) * (n + 1) / 2;
    mass_.assign(packed, 0.0);
    stiff_.assign(packed, 0.0);
    for (auto& c : coupling_) c.assign(packed, 0.0);
    const std::size_t full = static_cast<std::size_t>(n) * n;
    for (auto& d : normal_transport_) d.assign(full, 0.0);
    gs_.resize(n);
    gt_.resize(n);
    w_.resize(n);
    for (int q = table_.knot_first[e]; q < table_.knot_first[e + 1]; ++q) {
      const KnotGeometry& G = geometry[q];
      const double* phi = table_.basis(q, e, kValue);
      const double* ps = table_.basis(q, e, kDs);
      const double* pt = table_.basis(q, e, kDt);
      const double curvature = 2 * (G.H * G.H - G.K);
      const double nn[6] = {G.n.x() * G.n.x(), G.n.x() * G.n.y(), G.n.x() * G.n.z(),
                            G.n.y() * G.n.y(), G.n.y() * G.n.z(), G.n.z() * G.n.z()};
      scaled_metric_gradients(G, ps, pt, n, gs_.data(), gt_.data());
      std::size_t row = 0;
      for (int a = 0; a < n; ++a) {
        const double ma = G.dA * phi[a], ga = gs_[a], ha = gt_[a];
        double* mass = mass_.data() + row - a;  // indexed by b ≥ a
        double* stiff = stiff_.data() + row - a;
        double* c0 = coupling_[0].data() + row - a;
        double* c1 = coupling_[1].data() + row - a;
        double* c2 = coupling_[2].data() + row - a;
        double* c3 = coupling_[3].data() + row - a;
        double* c4 = coupling_[4].data() + row - a;
        double* c5 = coupling_[5].data() + row - a;
        for (int b = a; b < n; ++b) {
          const double m = ma * phi[b], l = ga * ps[b] + ha * pt[b], w = curvature * m - l;
          mass[b] += m;
          stiff[b] += l;
          c0[b] += w * nn[0];
          c1[b] += w * nn[1];
          c2[b] += w * nn[2];
          c3[b] += w * nn[3];
          c4[b] += w * nn[4];
          c5[b] += w * nn[5];
        }
        row += n - a;
      }
      // ∫ φ_a ⟨∇n, ∇φ_b⟩ nᵀ: φ_a w_b nᵀ per knot, w_b = n_s gs_b + n_t gt_b.
      for (int b = 0; b < n; ++b) w_[b] = G.ns * gs_[b] + G.nt * gt_[b];
      const double n0 = G.n.x(), n1 = G.n.y(), n2 = G.n.z();
      for (int a = 0; a < n; ++a) {
        const double fa = phi[a];
        const std::size_t at = static_cast<std::size_t>(a) * n;
        double* d0 = normal_transport_[0].data() + at;
        double* d1 = normal_transport_[1].data() + at;
        double* d2 = normal_transport_[2].data() + at;
        double* d3 = normal_transport_[3].data() + at;
        double* d4 = normal_transport_[4].data() + at;
        double* d5 = normal_transport_[5].data() + at;
        double* d6 = normal_transport_[6].data() + at;
        double* d7 = normal_transport_[7].data() + at;
        double* d8 = normal_transport_[8].data() + at;
        for (int b = 0; b < n; ++b) {
          const double v0 = fa * w_[b].x(), v1 = fa * w_[b].y(), v2 = fa * w_[b].z();
          d0[b] += v0 * n0, d1[b] += v0 * n1, d2[b] += v0 * n2;
          d3[b] += v1 * n0, d4[b] += v1 * n1, d5[b] += v1 * n2;
          d6[b] += v2 * n0, d7[b] += v2 * n1, d8[b] += v2 * n2;
        }
      }
    }
    const int* k = p.scatter.data() + p.scatter_first[e];
    for (int a = 0; a < n; ++a) {
      const int xa = p.x_block[s[a]], ya = y_of[a];
      for (int b = 0; b < n; ++b) {
        const std::size_t ab = static_cast<std::size_t>(a) * n + b;
        const int lo = std::min(a, b), hi = std::max(a, b);
        const std::size_t sym = static_cast<std::size_t>(lo) * n - static_cast<std::size_t>(lo) * (lo - 1) / 2 + (hi - lo);
        const int* kab = k + 4 * ab;
        const double m = mass_[sym], l = stiff_[sym];
        const bool b_moves = p.x_block[s[b]] >= 0;
        if (xa >= 0) {
          if (kab[0] >= 0)
            for (int r = 0; r < 3; ++r) A_.valuePtr()[slot(xa, kab[0], r, r)] += m;
          if (kab[1] >= 0) {
            const double c[6] = {coupling_[0][sym], coupling_[1][sym], coupling_[2][sym],
                                 coupling_[3][sym], coupling_[4][sym], coupling_[5][sym]};
            static constexpr int kIndex[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
            for (int r = 0; r < 3; ++r)
              for (int cc = 0; cc < 3; ++cc) {
                const double d = normal_transport_[3 * r + cc][ab];
                A_.valuePtr()[slot(xa, kab[1], r, cc)] += tau * (c[kIndex[r][cc]] - d);
              }
          }
          if (b_moves) rhs_.segment<3>(3 * xa) += m * X.row(s[b]).transpose();
        }
        if (ya >= 0) {
          if (kab[2] >= 0)
            for (int r = 0; r < 3; ++r) A_.valuePtr()[slot(ya, kab[2], r, r)] += 0.5 * l;
          if (kab[3] >= 0)
            for (int r = 0; r < 3; ++r) A_.valuePtr()[slot(ya, kab[3], r, r)] += m;
          if (!b_moves) rhs_.segment<3>(3 * ya) -= 0.5 * l * X.row(s[b]).transpose();
        }
      }
    }
  }
  if (shifted_) add_diagonal_shift();
}

void WillmoreStepper::add_diagonal_shift() {
  if (diagonal_.empty()) {
    for (int i = 0; i < A_.outerSize(); ++i)
      for (int k = A_.outerIndexPtr()[i]; k < A_.outerIndexPtr()[i + 1]; ++k)
        if (A_.innerIndexPtr()[k] == i) diagonal_.push_back(k);
    double largest = 0;
    for (const int k : diagonal_) largest = std::max(largest, std::abs(A_.valuePtr()[k]));
    shift_ = kSingularShift * largest;
  }
  for (const int k : diagonal_) A_.valuePtr()[k] += shift_;
}

SolveReport WillmoreStepper::solve(Points& X) {
  SolveReport report;
  if (pattern_.num_blocks == 0) return report;
  StaleLuReport lu;
  try {
    lu = solver_.solve(A_, rhs_, solution_);
  } catch (const NumericalError&) {
    if (shifted_) throw;
    // Some control meshes have linearly dependent limit bases (the cube: the alternating sign
    // pattern on its eight valence-3 vertices subdivides to zero), so every Galerkin matrix
    // shares that null space and the system is singular though consistent. The dependent
    // combinations do not move the surface; a tiny diagonal shift picks the solution without
    // them. Kept for the rest of the run (assemble() adds it again).
    shifted_ = true;
    add_diagonal_shift();
    lu = solver_.solve(A_, rhs_, solution_);
  }
  report.iterations = lu.iterations;
  report.residual = lu.residual;
  if (!solution_.allFinite()) throw NumericalError("the Willmore step produced non-finite values");
  for (int v = 0; v < static_cast<int>(pattern_.x_block.size()); ++v)
    if (pattern_.x_block[v] >= 0) X.row(v) = solution_.segment<3>(3 * pattern_.x_block[v]).transpose();
  return report;
}

}  // namespace subflow
