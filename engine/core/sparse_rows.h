#pragma once
// Row-by-row construction of a row-major sparse matrix, merging repeated columns within a row.
// Stencils are built this way instead of from triplets or sparse products: each row has a few
// dozen entries at most, so a linear merge is faster than any general sparse machinery.

#include <Eigen/SparseCore>
#include <algorithm>
#include <vector>

namespace subflow {

class SparseRowBuilder {
 public:
  /// `rows` is a capacity hint: the matrix has as many rows as were closed.
  SparseRowBuilder(int rows, int cols, std::size_t expected_nonzeros = 0) : cols_(cols) {
    outer_.reserve(rows + 1);
    outer_.push_back(0);
    inner_.reserve(expected_nonzeros);
    values_.reserve(expected_nonzeros);
  }

  /// Adds w to entry (current row, col).
  void add(int col, double w) {
    for (std::size_t k = row_start(); k < inner_.size(); ++k)
      if (inner_[k] == col) { values_[k] += w; return; }
    inner_.push_back(col);
    values_.push_back(w);
  }

  /// Closes the current row (columns sorted) and starts the next one.
  void end_row() {
    const std::size_t s = row_start(), e = inner_.size();
    // Insertion sort of the row by column: rows are short.
    for (std::size_t i = s + 1; i < e; ++i)
      for (std::size_t j = i; j > s && inner_[j - 1] > inner_[j]; --j) {
        std::swap(inner_[j - 1], inner_[j]);
        std::swap(values_[j - 1], values_[j]);
      }
    outer_.push_back(static_cast<int>(e));
  }

  int rows_done() const { return static_cast<int>(outer_.size()) - 1; }

  /// The finished matrix: one row per end_row() call.
  Eigen::SparseMatrix<double, Eigen::RowMajor> build() const {
    const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::RowMajor>> view(
        rows_done(), cols_, static_cast<Eigen::Index>(inner_.size()), outer_.data(), inner_.data(), values_.data());
    return view;
  }

 private:
  std::size_t row_start() const { return static_cast<std::size_t>(outer_.back()); }
  int cols_;
  std::vector<int> outer_, inner_;
  std::vector<double> values_;
};

}  // namespace subflow
