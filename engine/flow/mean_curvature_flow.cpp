#include "engine/flow/mean_curvature_flow.h"

#include <algorithm>
#include <cmath>

#include "engine/core/errors.h"
#include "engine/core/parallel.h"

namespace subflow {

std::vector<char> moving_vertices(const Topology& t) {
  std::vector<char> moving(t.num_vertices(), 0);
  for (int v = 0; v < t.num_vertices(); ++v) moving[v] = t.kind(v) == VertexKind::Smooth;  // boundary vertices are creases or corners
  return moving;
}

std::size_t McfPattern::bytes() const {
  return sizeof(*this) + sizeof(int) * (unknown.size() + scatter.size()) + sizeof(std::size_t) * scatter_first.size() +
         (sizeof(double) + sizeof(int)) * static_cast<std::size_t>(matrix.nonZeros()) + sizeof(int) * (matrix.cols() + 1);
}

McfPattern build_mcf_pattern(const Topology& t, const BasisTable& table) {
  McfPattern p;
  const std::vector<char> moving = moving_vertices(t);
  p.unknown.assign(t.num_vertices(), -1);
  for (int v = 0; v < t.num_vertices(); ++v)
    if (moving[v]) p.unknown[v] = p.num_unknowns++;

  // Pattern: unknown pairs sharing an element.
  std::vector<Eigen::Triplet<double>> pairs;
  for (int e = 0; e < table.num_elements; ++e) {
    const int n = table.support_size(e);
    const int* s = table.element_support(e);
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        if (p.unknown[s[a]] >= 0 && p.unknown[s[b]] >= 0) pairs.emplace_back(p.unknown[s[a]], p.unknown[s[b]], 0.0);
  }
  p.matrix.resize(p.num_unknowns, p.num_unknowns);
  p.matrix.setFromTriplets(pairs.begin(), pairs.end());
  p.matrix.makeCompressed();

  // Scatter: the value slot of every (a, b) of every element.
  p.scatter_first.push_back(0);
  for (int e = 0; e < table.num_elements; ++e) {
    const int n = table.support_size(e);
    const int* s = table.element_support(e);
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) {
        const int i = p.unknown[s[a]], j = p.unknown[s[b]];
        int slot = -1;
        if (i >= 0 && j >= 0) {
          const int* rows = p.matrix.innerIndexPtr();
          const int first = p.matrix.outerIndexPtr()[j], last = p.matrix.outerIndexPtr()[j + 1];
          slot = static_cast<int>(std::lower_bound(rows + first, rows + last, i) - rows);
        }
        p.scatter.push_back(slot);
      }
    p.scatter_first.push_back(p.scatter.size());
  }
  return p;
}

McfStepper::McfStepper(const BasisTable& table, const McfPattern& pattern)
    : table_(table), pattern_(pattern), A_(pattern.matrix), rhs_(pattern.num_unknowns, 3), solution_(pattern.num_unknowns, 3) {}

void McfStepper::set_threads(int threads) {
  bands_ = element_bands(table_, threads);
  buffers_.resize(bands_.band.size());
}

void McfStepper::assemble(const std::vector<KnotGeometry>& geometry, const Points& X, double tau) {
  if (buffers_.empty()) set_threads(1);
  std::fill(A_.valuePtr(), A_.valuePtr() + A_.nonZeros(), 0.0);
  rhs_.setZero();
  run_chunks(static_cast<int>(buffers_.size()),
             [&](int c) { assemble_elements(bands_.band[c], geometry, X, tau, buffers_[c]); });
  assemble_elements(bands_.straddling, geometry, X, tau, buffers_[0]);
}

void McfStepper::assemble_elements(const std::vector<int>& elements, const std::vector<KnotGeometry>& geometry,
                                   const Points& X, double tau, ElementBuffers& buffers) {
  std::vector<double>& mass = buffers.mass, &stiffness = buffers.stiffness, &gs = buffers.gs, &gt = buffers.gt;
  InterruptionTicker ticker(interruption_, kElementsPerCheck);
  for (const int e : elements) {
    ticker.tick();
    const int n = table_.support_size(e);
    const int* s = table_.element_support(e);
    mass.assign(static_cast<std::size_t>(n) * n, 0.0);
    stiffness.assign(static_cast<std::size_t>(n) * n, 0.0);
    gs.resize(n);
    gt.resize(n);
    for (int q = table_.knot_first[e]; q < table_.knot_first[e + 1]; ++q) {
      const KnotGeometry& G = geometry[q];
      const double* phi = table_.basis(q, e, kValue);
      const double* ps = table_.basis(q, e, kDs);
      const double* pt = table_.basis(q, e, kDt);
      scaled_metric_gradients(G, ps, pt, n, gs.data(), gt.data());
      for (int a = 0; a < n; ++a) {  // upper triangle: both matrices are symmetric
        const double ma = G.dA * phi[a];
        double* mrow = mass.data() + static_cast<std::size_t>(a) * n;
        double* lrow = stiffness.data() + static_cast<std::size_t>(a) * n;
        for (int b = a; b < n; ++b) {
          mrow[b] += ma * phi[b];
          lrow[b] += gs[a] * ps[b] + gt[a] * pt[b];
        }
      }
    }
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < a; ++b) {
        mass[static_cast<std::size_t>(a) * n + b] = mass[static_cast<std::size_t>(b) * n + a];
        stiffness[static_cast<std::size_t>(a) * n + b] = stiffness[static_cast<std::size_t>(b) * n + a];
      }
    const int* slot = pattern_.scatter.data() + pattern_.scatter_first[e];
    for (int a = 0; a < n; ++a) {
      const int i = pattern_.unknown[s[a]];
      if (i < 0) continue;
      for (int b = 0; b < n; ++b) {
        const double m = mass[static_cast<std::size_t>(a) * n + b], l = stiffness[static_cast<std::size_t>(a) * n + b];
        if (pattern_.unknown[s[b]] >= 0) {
          A_.valuePtr()[slot[a * n + b]] += m + tau * l;
          rhs_.row(i) += m * X.row(s[b]);
        } else {
          rhs_.row(i) -= tau * l * X.row(s[b]);
        }
      }
    }
  }
}

SolveReport McfStepper::solve(Points& X) {
  if (pattern_.num_unknowns == 0) return {};
  SolveReport report;
  for (int v = 0; v < static_cast<int>(pattern_.unknown.size()); ++v)  // warm start: X^k
    if (pattern_.unknown[v] >= 0) solution_.row(pattern_.unknown[v]) = X.row(v);
  cg_.setTolerance(1e-10);
  cg_.setMaxIterations(std::max(200, pattern_.num_unknowns / 4));
  cg_.compute(A_);
  bool converged = true;
  for (int c = 0; c < 3 && converged; ++c) {
    interruption_.check();
    solution_.col(c) = cg_.solveWithGuess(rhs_.col(c), solution_.col(c));
    report.iterations = std::max(report.iterations, static_cast<int>(cg_.iterations()));
    converged = cg_.info() == Eigen::Success;
  }
  if (!converged) {  // fall back to a direct factorisation
    interruption_.check();
    if (!analysed_) {
      direct_.analyzePattern(A_);
      analysed_ = true;
    }
    direct_.factorize(A_);
    if (direct_.info() != Eigen::Success) throw NumericalError("the mean curvature flow system is not positive definite");
    solution_ = direct_.solve(rhs_);
    report.iterations = 1;
  }
  if (!solution_.allFinite()) throw NumericalError("the mean curvature flow step produced non-finite positions");
  for (int c = 0; c < 3; ++c) {
    const double b = rhs_.col(c).norm();
    if (b > 0) report.residual = std::max(report.residual, (A_ * solution_.col(c) - rhs_.col(c)).norm() / b);
  }
  for (int v = 0; v < static_cast<int>(pattern_.unknown.size()); ++v)
    if (pattern_.unknown[v] >= 0) X.row(v) = solution_.row(pattern_.unknown[v]);
  return report;
}

}  // namespace subflow
