#include "engine/fem/basis_table.h"

#include <algorithm>
#include <string>
#include <unordered_map>

#include "engine/core/errors.h"
#include "engine/fem/local_refinement.h"
#include "engine/fem/quadrature.h"
#include "engine/patch/regular_cell.h"
#include "engine/patch/regular_patch.h"
#include "engine/subdivision/subdivide.h"

namespace subflow {

std::size_t BasisTable::bytes() const {
  return sizeof(*this) + sizeof(int) * (support_first.size() + support.size() + knot_first.size() + knot_face.size()) +
         sizeof(double) * (weight.size() + values.size()) + sizeof(std::size_t) * values_first.size();
}

namespace {

/// A * B in blocks of rows of A, with a check between blocks: the product of the level-4 step
/// of 400 quads takes 0.4 s. Row i of the product depends on row i of A alone, so the result
/// is the one of A * B to the last bit.
SparseMatrix product_by_row_blocks(const SparseMatrix& A, const SparseMatrix& B, const Interruption& interruption) {
  constexpr Eigen::Index kRows = 1 << 15;
  if (A.rows() <= kRows) return SparseMatrix(A * B);
  std::vector<SparseMatrix> blocks;
  Eigen::Index nonzeros = 0;
  for (Eigen::Index first = 0; first < A.rows(); first += kRows) {
    interruption.check();
    blocks.emplace_back(A.middleRows(first, std::min(kRows, A.rows() - first)) * B);
    blocks.back().makeCompressed();
    nonzeros += blocks.back().nonZeros();
  }
  SparseMatrix out(A.rows(), B.cols());
  out.resizeNonZeros(nonzeros);
  Eigen::Index row = 0, at = 0;
  out.outerIndexPtr()[0] = 0;
  for (const SparseMatrix& b : blocks) {
    std::copy(b.innerIndexPtr(), b.innerIndexPtr() + b.nonZeros(), out.innerIndexPtr() + at);
    std::copy(b.valuePtr(), b.valuePtr() + b.nonZeros(), out.valuePtr() + at);
    for (Eigen::Index r = 0; r < b.rows(); ++r) out.outerIndexPtr()[row + r + 1] = static_cast<int>(at + b.outerIndexPtr()[r + 1]);
    row += b.rows();
    at += b.nonZeros();
  }
  return out;
}

}  // namespace

struct BasisTableBuilder::State {
  const Topology& t0;
  int k;
  Topology tk;
  SparseMatrix S;  // #V(k) x #V(0)
  std::unique_ptr<NeighbourhoodBuilder> builder;
  Neighbourhood nb;
  std::unordered_map<std::string, LocalKnots> cache;
  int faces_per_element, knots_per_element, block;
  // Per element: knot weights over M(0) accumulated through a slot table into `acc`, laid out
  // [support slot][knot][derivative] so that a new support vertex appends one block.
  std::vector<int> slot, element_support;
  std::vector<double> acc;

  State(const Topology& t, int level) : t0(t), k(level), tk(t) {}
};

BasisTableBuilder::BasisTableBuilder(const Topology& t0, int k, const Interruption& interruption)
    : state_(std::make_unique<State>(t0, k)) {
  State& st = *state_;
  // M(0) -> M(k), globally.
  for (int l = 0; l < k; ++l) {
    interruption.check();
    SubdivisionStep step = subdivide(st.tk, interruption);
    st.S = l == 0 ? step.stencil : product_by_row_blocks(step.stencil, st.S, interruption);
    st.tk = std::move(step.child);
  }
  interruption.check();
  st.builder = std::make_unique<NeighbourhoodBuilder>(st.tk);
  st.faces_per_element = 1 << (2 * k);
  st.knots_per_element = 4 * st.faces_per_element;
  st.block = st.knots_per_element * kNumDerivatives;  // one support vertex's values
  st.slot.assign(t0.num_vertices(), -1);
}

BasisTableBuilder::~BasisTableBuilder() = default;

int BasisTableBuilder::level() const { return state_->k; }
int BasisTableBuilder::num_elements() const { return state_->t0.num_faces(); }
int BasisTableBuilder::knots_per_element() const { return state_->knots_per_element; }

BasisTable BasisTableBuilder::empty_table() const {
  BasisTable table;
  table.level = state_->k;
  table.num_control = state_->t0.num_vertices();
  table.support_first.push_back(0);
  table.knot_first.push_back(0);
  return table;
}

void BasisTableBuilder::append(int e, BasisTable& table) {
  State& st = *state_;
  const int k = st.k, block = st.block, faces_per_element = st.faces_per_element;
  std::vector<int>& slot = st.slot;
  std::vector<int>& element_support = st.element_support;
  std::vector<double>& acc = st.acc;
  const SparseMatrix& S = st.S;
  Neighbourhood& nb = st.nb;
  element_support.clear();
  acc.clear();
  auto slot_of = [&](int i) {
    if (slot[i] < 0) {
      slot[i] = static_cast<int>(element_support.size());
      element_support.push_back(i);
      acc.resize(acc.size() + block, 0.0);
    }
    return slot[i];
  };
  for (int sub = 0; sub < faces_per_element; ++sub) {
    const int f = e * faces_per_element + sub;
    st.builder->build(f, nb);
    auto it = st.cache.find(nb.key);
    if (it == st.cache.end()) it = st.cache.emplace(nb.key, evaluate_local(nb, face_rule(st.tk.face_size(f)))).first;
    const LocalKnots& local = it->second;
    const int nq = static_cast<int>(local.w.size()), n = local.num_local;
    for (int j = 0; j < n; ++j) {
      double wj[4][kNumDerivatives];  // this local vertex's weights at the face's knots
      bool any = false;
      for (int q = 0; q < nq; ++q)
        for (int d = 0; d < kNumDerivatives; ++d) any |= (wj[q][d] = local.w[q][d * n + j]) != 0;
      if (!any) continue;
      auto scatter = [&](int i, double x) {
        const std::size_t a = static_cast<std::size_t>(slot_of(i));  // may grow acc: before data()
        double* out = acc.data() + a * block + (sub * 4) * kNumDerivatives;
        for (int q = 0; q < nq; ++q)
          for (int d = 0; d < kNumDerivatives; ++d) out[q * kNumDerivatives + d] += x * wj[q][d];
      };
      if (k == 0) scatter(nb.global[j], 1.0);
      else
        for (SparseMatrix::InnerIterator s(S, nb.global[j]); s; ++s) scatter(static_cast<int>(s.col()), s.value());
    }
    for (int q = 0; q < nq; ++q) {
      table.weight.push_back(local.weight[q]);
      table.knot_face.push_back(f);
    }
  }
  // Dense blocks per knot: kNumDerivatives rows of support values.
  const int ns = static_cast<int>(element_support.size());
  for (int q = 0; q < st.knots_per_element; ++q) {
    table.values_first.push_back(table.values.size());
    for (int d = 0; d < kNumDerivatives; ++d)
      for (int a = 0; a < ns; ++a) table.values.push_back(acc[static_cast<std::size_t>(a) * block + q * kNumDerivatives + d]);
  }
  for (int v : element_support) slot[v] = -1;
  table.support.insert(table.support.end(), element_support.begin(), element_support.end());
  table.support_first.push_back(static_cast<int>(table.support.size()));
  table.knot_first.push_back(static_cast<int>(table.weight.size()));
  ++table.num_elements;
}

BasisTable build_basis_table(const Topology& t0, int k, const Interruption& interruption) {
  BasisTableBuilder builder(t0, k, interruption);
  BasisTable table = builder.empty_table();
  const int E = builder.num_elements();
  const std::size_t knots = static_cast<std::size_t>(E) * builder.knots_per_element();
  table.weight.reserve(knots);
  table.knot_face.reserve(knots);
  table.values_first.reserve(knots);
  table.support_first.reserve(E + 1);
  table.knot_first.reserve(E + 1);
  for (int e = 0; e < E; ++e) {
    interruption.check();
    // The values' final size is known only at the end (supports differ); growing by doubling
    // would hold the old and the new array at once, up to twice the table. Reserve instead
    // for the remaining elements at the mean so far, plus 5 %.
    if (e > 0 && table.values.capacity() - table.values.size() < table.values.size() / e * 2) {
      const std::size_t mean = table.values.size() / e;
      table.values.reserve(table.values.size() + static_cast<std::size_t>((E - e + 1) * 1.05 * mean));
      table.support.reserve(table.support.size() + static_cast<std::size_t>((E - e + 1) * 1.05 * table.support.size() / e));
    }
    builder.append(e, table);
  }
  return table;
}

}  // namespace subflow
