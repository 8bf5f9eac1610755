#include "engine/solvers/block_matrix.h"

#include <stdexcept>
#include <string>

namespace subflow {

BlockMatrix BlockMatrix::from_scalar(const Scalar& a, std::vector<int>& source) {
  if (a.rows() != a.cols() || a.rows() % 3 != 0 || !a.isCompressed())
    throw std::invalid_argument("BlockMatrix: a compressed square matrix of 3x3 blocks is expected");
  const int* outer = a.outerIndexPtr();
  const int* inner = a.innerIndexPtr();
  BlockMatrix m;
  source.clear();
  std::vector<int> full_offsets;  // offsets within the scalar rows of this block row's full blocks
  std::vector<int> full_cols;
  const int n = static_cast<int>(a.rows() / 3);
  for (int b = 0; b < n; ++b) {
    const int r0 = outer[3 * b], length = outer[3 * b + 1] - r0;
    if (outer[3 * b + 2] - outer[3 * b + 1] != length || outer[3 * b + 3] - outer[3 * b + 2] != length)
      throw std::invalid_argument("BlockMatrix: the scalar rows of block row " + std::to_string(b) + " differ in length");
    m.begin_row();
    full_offsets.clear();
    full_cols.clear();
    for (int k = 0; k < length;) {
      const int c = inner[r0 + k] / 3;
      int count = 1;
      while (k + count < length && inner[r0 + k + count] / 3 == c) ++count;
      bool diagonal = count == 1, full = count == 3;
      for (int r = 0; r < 3; ++r) {
        const int* row = inner + outer[3 * b + r] + k;
        for (int j = 0; j < count; ++j) {
          diagonal = diagonal && row[j] == 3 * c + r;
          full = full && row[j] == 3 * c + j;
        }
      }
      if (diagonal) {
        m.add_scalar(c, 0.0);
        source.push_back(r0 + k);
      } else if (full) {
        full_offsets.push_back(k);
        full_cols.push_back(c);
      } else {
        throw std::invalid_argument("BlockMatrix: block (" + std::to_string(b) + ", " + std::to_string(c) +
                                    ") is neither diagonal nor full");
      }
      k += count;
    }
    m.start_full();
    static constexpr double kZeros[9] = {};
    for (std::size_t i = 0; i < full_cols.size(); ++i) {
      m.add_full(full_cols[i], kZeros);
      for (int r = 0; r < 3; ++r)
        for (int j = 0; j < 3; ++j) source.push_back(outer[3 * b + r] + full_offsets[i] + j);
    }
    m.end_row();
  }
  m.gather(a.valuePtr(), source);
  return m;
}

void BlockMatrix::gather(const double* scalar_values, const std::vector<int>& source) {
  for (std::size_t k = 0; k < values_.size(); ++k) values_[k] = scalar_values[source[k]];
}

void BlockMatrix::multiply(const double* x, double* y) const {
  for (int b = 0, n = size(); b < n; ++b) row_product(b, x, y + 3 * b);
}

void BlockMatrix::add_block(int b, int c, double* out) const {
  const double* v = row_values(b);
  for (int k = first_[b]; k < full_first_[b]; ++k, ++v)
    if (col_[k] == c) {
      out[0] += *v, out[4] += *v, out[8] += *v;
      return;
    }
  for (int k = full_first_[b]; k < first_[b + 1]; ++k, v += 9)
    if (col_[k] == c) {
      for (int i = 0; i < 9; ++i) out[i] += v[i];
      return;
    }
}

BlockMatrix::Scalar BlockMatrix::to_scalar() const {
  std::vector<Eigen::Triplet<double>> t;
  for (int b = 0; b < size(); ++b) {
    const double* v = row_values(b);
    for (int k = first_[b]; k < full_first_[b]; ++k, ++v)
      for (int r = 0; r < 3; ++r) t.emplace_back(3 * b + r, 3 * col_[k] + r, *v);
    for (int k = full_first_[b]; k < first_[b + 1]; ++k, v += 9)
      for (int r = 0; r < 3; ++r)
        for (int j = 0; j < 3; ++j) t.emplace_back(3 * b + r, 3 * col_[k] + j, v[3 * r + j]);
  }
  Scalar s(3 * size(), 3 * size());
  s.setFromTriplets(t.begin(), t.end());
  return s;
}

void BlockMatrix::append_rows(const BlockMatrix& other) {
  const int col_offset = static_cast<int>(col_.size());
  const std::size_t value_offset = values_.size();
  for (int b = 0; b < other.size(); ++b) {
    first_.push_back(col_offset + other.first_[b + 1]);
    full_first_.push_back(col_offset + other.full_first_[b]);
    value_first_.push_back(value_offset + other.value_first_[b]);
  }
  col_.insert(col_.end(), other.col_.begin(), other.col_.end());
  values_.insert(values_.end(), other.values_.begin(), other.values_.end());
}

void BlockMatrix::clear() {
  first_.assign(1, 0);
  full_first_.clear();
  col_.clear();
  value_first_.clear();
  values_.clear();
}

}  // namespace subflow
