#include "engine/solvers/block_matrix.h"

#include <stdexcept>
#include <type_traits>
#include <string>

// The row products' vector values never cross a call (block_matrix.h); GCC's note about their
// ABI without AVX comes at the end of this file, where the templates are instantiated.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace subflow {

template <class T>
BasicBlockMatrix<T> BasicBlockMatrix<T>::from_scalar(const Scalar& a, std::vector<int>& source) {
  if (a.rows() != a.cols() || a.rows() % 3 != 0 || !a.isCompressed())
    throw std::invalid_argument("BlockMatrix: a compressed square matrix of 3x3 blocks is expected");
  const int* outer = a.outerIndexPtr();
  const int* inner = a.innerIndexPtr();
  BasicBlockMatrix m;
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
    static constexpr double kZeros[kFullValues] = {};
    for (std::size_t i = 0; i < full_cols.size(); ++i) {
      m.add_full(full_cols[i], kZeros);
      for (int j = 0; j < 3; ++j)  // column j: rows 0–2
        for (int r = 0; r < 3; ++r) source.push_back(outer[3 * b + r] + full_offsets[i] + j);
    }
    m.end_row();
  }
  m.gather(a.valuePtr(), source);
  return m;
}

template <class T>
void BasicBlockMatrix<T>::gather(const double* scalar_values, const std::vector<int>& source, int part, int parts) {
  const std::size_t n = values_.size(), begin = n * part / parts, end = n * (part + 1) / parts;
  for (std::size_t k = begin; k < end; ++k) values_[k] = static_cast<T>(scalar_values[source[k]]);
}

template <class T>
void BasicBlockMatrix<T>::scatter(const std::vector<int>& source, Scalar& a) const {
  double* out = a.valuePtr();
  const int* outer = a.outerIndexPtr();
  for (int b = 0; b < size(); ++b) {
    std::size_t k = value_first_[b];
    for (int e = first_[b]; e < full_first_[b]; ++e, ++k) {
      const int offset = source[k] - outer[3 * b];  // within the block's three scalar rows
      for (int r = 0; r < 3; ++r) out[outer[3 * b + r] + offset] = static_cast<double>(values_[k]);
    }
    for (int e = full_first_[b]; e < first_[b + 1]; ++e)
      for (int i = 0; i < kFullValues; ++i, ++k) out[source[k]] = static_cast<double>(values_[k]);
  }
}

template <class T>
std::ptrdiff_t BasicBlockMatrix<T>::value_index(int b, int c) const {
  std::size_t k = value_first_[b];
  for (int e = first_[b]; e < full_first_[b]; ++e, ++k)
    if (col_[e] == c) return static_cast<std::ptrdiff_t>(k);
  for (int e = full_first_[b]; e < first_[b + 1]; ++e, k += kFullValues)
    if (col_[e] == c) return static_cast<std::ptrdiff_t>(k);
  return -1;
}

namespace {

// The products of a range of rows, compiled for AVX2 (four lanes in one register, fused
// multiply-adds) and for the baseline, chosen at load time.
template <class T>
[[gnu::always_inline]] inline void product_rows(const BasicBlockMatrix<T>& a, int begin, int end, const double* b,
                                                const double* x, double* out) {
  for (int k = begin; k < end; ++k) {
    double ax[3];
    a.row_product(k, x, ax);
    for (int c = 0; c < 3; ++c) out[3 * k + c] = b ? b[3 * k + c] - ax[c] : ax[c];
  }
}

__attribute__((target_clones("arch=x86-64-v3", "default")))
void product_rows_double(const BasicBlockMatrix<double>& a, int begin, int end, const double* b, const double* x, double* out) {
  product_rows(a, begin, end, b, x, out);
}

__attribute__((target_clones("arch=x86-64-v3", "default")))
void product_rows_float(const BasicBlockMatrix<float>& a, int begin, int end, const double* b, const double* x, double* out) {
  product_rows(a, begin, end, b, x, out);
}

template <class T>
void product_rows_cloned(const BasicBlockMatrix<T>& a, int begin, int end, const double* b, const double* x, double* out) {
  if constexpr (std::is_same_v<T, double>) product_rows_double(a, begin, end, b, x, out);
  else product_rows_float(a, begin, end, b, x, out);
}

}  // namespace

template <class T>
void BasicBlockMatrix<T>::multiply_rows(int begin, int end, const double* x, double* y) const {
  product_rows_cloned(*this, begin, end, nullptr, x, y);
}

template <class T>
void BasicBlockMatrix<T>::residual_rows(int begin, int end, const double* b, const double* x, double* out) const {
  product_rows_cloned(*this, begin, end, b, x, out);
}

template <class T>
void BasicBlockMatrix<T>::add_block(int b, int c, double* out) const {
  const T* v = row_values(b);
  for (int k = first_[b]; k < full_first_[b]; ++k, ++v)
    if (col_[k] == c) {
      out[0] += *v, out[4] += *v, out[8] += *v;
      return;
    }
  for (int k = full_first_[b]; k < first_[b + 1]; ++k, v += kFullValues)
    if (col_[k] == c) {
      for (int r = 0; r < 3; ++r)
        for (int j = 0; j < 3; ++j) out[3 * r + j] += v[3 * j + r];
      return;
    }
}

template <class T>
typename BasicBlockMatrix<T>::Scalar BasicBlockMatrix<T>::to_scalar() const {
  std::vector<Eigen::Triplet<double>> t;
  for (int b = 0; b < size(); ++b) {
    const T* v = row_values(b);
    for (int k = first_[b]; k < full_first_[b]; ++k, ++v)
      for (int r = 0; r < 3; ++r) t.emplace_back(3 * b + r, 3 * col_[k] + r, *v);
    for (int k = full_first_[b]; k < first_[b + 1]; ++k, v += kFullValues)
      for (int r = 0; r < 3; ++r)
        for (int j = 0; j < 3; ++j) t.emplace_back(3 * b + r, 3 * col_[k] + j, v[3 * j + r]);
  }
  Scalar s(3 * size(), 3 * size());
  s.setFromTriplets(t.begin(), t.end());
  return s;
}

template <class T>
void BasicBlockMatrix<T>::append_rows(const BasicBlockMatrix& other) {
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

template <class T>
void BasicBlockMatrix<T>::clear() {
  first_.assign(1, 0);
  full_first_.clear();
  col_.clear();
  value_first_.clear();
  values_.clear();
}

template class BasicBlockMatrix<double>;
template class BasicBlockMatrix<float>;

}  // namespace subflow
