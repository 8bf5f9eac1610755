#pragma once
// Row-by-row construction of a row-major sparse matrix, summing repeated columns within a row.
// Stencils are built this way instead of from triplets or sparse products: a row has a few
// dozen entries at most, merged through a column-slot table in O(1) per entry.

#include <Eigen/SparseCore>
#include <algorithm>
#include <vector>

namespace subflow {

class SparseRowBuilder {
 public:
  /// `rows` is a capacity hint: the matrix has as many rows as were closed.
  SparseRowBuilder(int rows, int cols, std::size_t expected_nonzeros = 0) : cols_(cols), slot_(cols, -1) {
    outer_.reserve(rows + 1);
    outer_.push_back(0);
    inner_.reserve(expected_nonzeros);
    values_.reserve(expected_nonzeros);
  }

  /// Adds w to entry (current row, col).
  void add(int col, double w) {
    int& slot = slot_[col];
    if (slot >= 0) {
      values_[slot] += w;
      return;
    }
    slot = static_cast<int>(inner_.size());
    inner_.push_back(col);
    values_.push_back(w);
  }

  /// Closes the current row (columns sorted) and starts the next one.
  void end_row() {
    const std::size_t s = row_start(), e = inner_.size();
    for (std::size_t i = s; i < e; ++i) slot_[inner_[i]] = -1;
    // Insertion sort by column: a row holds a few dozen distinct columns at most.
    for (std::size_t i = s + 1; i < e; ++i) {
      const int c = inner_[i];
      const double w = values_[i];
      std::size_t j = i;
      for (; j > s && inner_[j - 1] > c; --j) {
        inner_[j] = inner_[j - 1];
        values_[j] = values_[j - 1];
      }
      inner_[j] = c;
      values_[j] = w;
    }
    outer_.push_back(static_cast<int>(e));
  }

  int rows_done() const { return static_cast<int>(outer_.size()) - 1; }

  /// The finished matrix: one row per end_row() call.
  Eigen::SparseMatrix<double, Eigen::RowMajor> build() const {
    Eigen::SparseMatrix<double, Eigen::RowMajor> m(rows_done(), cols_);
    m.resizeNonZeros(static_cast<Eigen::Index>(inner_.size()));
    std::copy(outer_.begin(), outer_.end(), m.outerIndexPtr());
    std::copy(inner_.begin(), inner_.end(), m.innerIndexPtr());
    std::copy(values_.begin(), values_.end(), m.valuePtr());
    return m;
  }

 private:
  std::size_t row_start() const { return static_cast<std::size_t>(outer_.back()); }
  int cols_;
  std::vector<int> slot_;  // position of a column in the open row, or -1
  std::vector<int> outer_, inner_;
  std::vector<double> values_;
};

}  // namespace subflow
