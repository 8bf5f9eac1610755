#pragma once
// Finite-element basis functions at the Gaussian knots (seed §3.1, §3.5; ENGINE.md §4).
//
// The basis function of control vertex i is the limit function of the hybrid scheme for the
// data e_i. At every Gaussian knot of every face of M(k) it is evaluated exactly: three more
// subdivisions put the knot in a regular cell strictly inside its face (seed Lemma 1), where the
// limit surface is a box-spline or bicubic patch of the cell's control points. Only the 1-ring
// of faces around each face of M(k) is refined locally; M(0) -> M(k) is global (stencil S_0k).
// The local result depends on the configuration of that neighbourhood alone and is cached per
// configuration signature, so regular regions cost one lookup per face.
//
// Knots are grouped by the M(0) face (the element) that holds them; all knots of an element
// share one support list of M(0) vertices, so per-element dense blocks can be assembled and
// scattered through a precomputed map. Built from topology alone.

#include <cstddef>
#include <memory>
#include <vector>

#include "engine/core/interruption.h"
#include "engine/mesh/topology.h"

namespace subflow {

/// Index of each derivative in a knot's value block.
enum BasisDerivative : int { kValue = 0, kDs = 1, kDt = 2, kDss = 3, kDst = 4, kDtt = 5, kNumDerivatives = 6 };

struct BasisTable {
  int level = 1;         // quadrature level k
  int num_control = 0;   // #V(0)
  int num_elements = 0;  // #F(0)
  std::vector<int> support_first;  // #elements + 1
  std::vector<int> support;        // the M(0) vertices of each element's knots
  std::vector<int> knot_first;     // #elements + 1
  /// Per knot: quadrature weight such that ∫ f dA ≈ Σ weight · f · √g, with g the metric in the
  /// knot's cell parameters (s, t) (the cell-to-face Jacobian 1/64 and the reference area
  /// are folded in).
  std::vector<double> weight;
  /// Per knot: offset of its block in `values`: kNumDerivatives rows of (support size) values,
  /// value, d/ds, d/dt, d2/ds2, d2/dsdt, d2/dt2 of each support vertex's basis function.
  std::vector<std::size_t> values_first;
  std::vector<double> values;
  std::vector<int> knot_face;  // per knot: its face of M(k)

  int num_knots() const { return static_cast<int>(weight.size()); }
  int support_size(int element) const { return support_first[element + 1] - support_first[element]; }
  const int* element_support(int element) const { return support.data() + support_first[element]; }
  /// Derivative d of the support's basis functions at knot q (support_size values).
  const double* basis(int q, int element, int d) const {
    return values.data() + values_first[q] + static_cast<std::size_t>(d) * support_size(element);
  }
  std::size_t bytes() const;
};

/// Builds basis tables element by element: the global refinement M(0) -> M(k) once, then each
/// element's knots on request, appended to a table. build_basis_table() appends them all; a
/// single pass over the knots (the final figures one level finer, ENGINE.md §8) can instead
/// stream the elements in batches and never hold the whole table, four times the flow's own.
class BasisTableBuilder {
 public:
  /// \throws InterruptedError if `interruption` fires during the global refinement (checked
  ///         between its levels).
  BasisTableBuilder(const Topology& t0, int k, const Interruption& interruption = {});
  ~BasisTableBuilder();
  BasisTableBuilder(const BasisTableBuilder&) = delete;
  BasisTableBuilder& operator=(const BasisTableBuilder&) = delete;

  int level() const;
  int num_elements() const;
  /// Knots per element (every face of M(k) has four).
  int knots_per_element() const;
  /// A table of this level without elements, to append() to.
  BasisTable empty_table() const;
  /// Appends element e of t0 (its support, knots, weights and values) to `table`.
  /// \throws NumericalError if a knot's cell is not regular (it cannot happen for valid topology).
  void append(int e, BasisTable& table);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// \brief Builds the basis table of the quadrature level k (>= 0) of `t0`.
/// \throws NumericalError if a knot's cell is not regular (it cannot happen for valid topology).
/// \throws InterruptedError if `interruption` fires (checked per element): nothing is returned.
BasisTable build_basis_table(const Topology& t0, int k, const Interruption& interruption = {});

}  // namespace subflow
