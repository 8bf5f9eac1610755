#pragma once
// A split of a basis table's elements for assembling on several threads without locks or
// copies of the matrix. The control vertices are cut into `threads` bands of a breadth-first
// order (over "in one element's support", from a far vertex of each component, so that bands
// are slabs with short boundaries). An element whose support lies within one band adds only to
// rows and columns of that band's vertices: the bands' elements can be assembled at once, each
// band on its own thread, and the few elements straddling two bands after them. Depends on the
// topology alone.

#include <vector>

#include "engine/fem/basis_table.h"

namespace subflow {

struct ElementBands {
  std::vector<std::vector<int>> band;  // per thread: the elements within its band
  std::vector<int> straddling;         // elements whose support meets two bands
};

/// One band of every element for threads ≤ 1.
ElementBands element_bands(const BasisTable& table, int threads);

}  // namespace subflow
