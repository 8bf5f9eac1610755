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

BasisTable build_basis_table(const Topology& t0, int k) {
  // M(0) -> M(k), globally.
  Topology tk = t0;
  SparseMatrix S;  // #V(k) x #V(0)
  for (int l = 0; l < k; ++l) {
    SubdivisionStep step = subdivide(tk);
    S = l == 0 ? step.stencil : SparseMatrix(step.stencil * S);
    tk = std::move(step.child);
  }
  const int V0 = t0.num_vertices();
  BasisTable table;
  table.level = k;
  table.num_control = V0;
  table.num_elements = t0.num_faces();
  table.support_first.push_back(0);
  table.knot_first.push_back(0);

  NeighbourhoodBuilder builder(tk);
  Neighbourhood nb;
  std::unordered_map<std::string, LocalKnots> cache;
  const int faces_per_element = 1 << (2 * k);
  const int knots_per_element = 4 * faces_per_element;
  const int block = knots_per_element * kNumDerivatives;  // one support vertex's values
  // Per element: knot weights over M(0) accumulated through a slot table into `acc`, laid out
  // [support slot][knot][derivative] so that a new support vertex appends one block.
  std::vector<int> slot(V0, -1), element_support;
  std::vector<double> acc;
  for (int e = 0; e < t0.num_faces(); ++e) {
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
      builder.build(f, nb);
      auto it = cache.find(nb.key);
      if (it == cache.end()) it = cache.emplace(nb.key, evaluate_local(nb, face_rule(tk.face_size(f)))).first;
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
    for (int q = 0; q < knots_per_element; ++q) {
      table.values_first.push_back(table.values.size());
      for (int d = 0; d < kNumDerivatives; ++d)
        for (int a = 0; a < ns; ++a) table.values.push_back(acc[static_cast<std::size_t>(a) * block + q * kNumDerivatives + d]);
    }
    for (int v : element_support) slot[v] = -1;
    table.support.insert(table.support.end(), element_support.begin(), element_support.end());
    table.support_first.push_back(static_cast<int>(table.support.size()));
    table.knot_first.push_back(static_cast<int>(table.weight.size()));
  }
  return table;
}

}  // namespace subflow
