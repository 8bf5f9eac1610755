#pragma once
// A sparse matrix of 3x3 blocks in which every block is either a multiple of I3 or full, the
// shape of the Willmore block system: its mass and stiffness blocks are M_ij I3 and ½ L_ij I3,
// its curvature coupling τ (C − B − D)_ij is full. Storing one value for the first kind instead
// of three (with three column indices) makes a product read half the bytes of the scalar CSR
// matrix, and the multigrid levels built from it (block_multigrid.h) keep the same shape.
//
// Row b holds its scalar blocks first, then its full blocks (column by column, nine values).
// A product loads each column as four lanes, the fourth the next stored value, which it never
// sums into the result: padding the columns to four would cost a quarter more bytes in the
// sweeps and products, which are bound by memory (on the 43k-vertex sheet of twice Fig. 7's
// patches, 80 instead of 100 MB of float values per sweep).
// Values are double for the system itself, float for the multigrid's levels (a preconditioner
// needs no more, and its sweeps read half the bytes).

#include <Eigen/SparseCore>
#include <cstddef>
#include <cstring>
#include <type_traits>
#include <vector>

namespace subflow {

// The row products work on four lanes of doubles (GCC/Clang vector extensions), compiled for
// the baseline and for AVX2 by the callers' target clones. GCC notes that such values are
// passed differently with and without AVX; they never cross a call here (all inline).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"

template <class T>
class BasicBlockMatrix {
 public:
  using Scalar = Eigen::SparseMatrix<double, Eigen::RowMajor>;
  typedef double Lanes __attribute__((vector_size(32)));
  /// Values of a full block: its three columns, column j's rows at 3 j .. 3 j + 2.
  static constexpr int kFullValues = 9;

  /// The block structure of a scalar CSR matrix whose 3x3 blocks are diagonal (scalar blocks,
  /// whose three diagonal entries are equal: the first one is taken) or full, with the three
  /// scalar rows of a block row of equal length, as WillmorePattern builds them; `source`
  /// receives, for each stored value, the index of the scalar value it is read from.
  /// \throws std::invalid_argument if a block is neither.
  static BasicBlockMatrix from_scalar(const Scalar& a, std::vector<int>& source);

  /// Rows and columns (in blocks).
  int size() const { return static_cast<int>(first_.size()) - 1; }
  std::size_t num_blocks() const { return col_.size(); }

  /// Refills the values from scalar values of the pattern from_scalar() saw (with parts > 1,
  /// share `part` of them, for splitting the copy over threads).
  void gather(const double* scalar_values, const std::vector<int>& source, int part = 0, int parts = 1);
  /// The inverse: writes the values into `a`, of the pattern from_scalar() built this matrix
  /// and `source` from (a scalar block into its three diagonal entries).
  void scatter(const std::vector<int>& source, Scalar& a) const;

  /// The stored values, for filling them in place: block (b, c) starts at value_index(b, c)
  /// (one value, or kFullValues in the full layout).
  T* values() { return values_.data(); }
  std::size_t num_values() const { return values_.size(); }
  /// Where block (b, c)'s values start, or −1 if it is not stored.
  std::ptrdiff_t value_index(int b, int c) const;
  /// This matrix with the structure and the values (rounded) of `other`.
  template <class U>
  void assign(const BasicBlockMatrix<U>& other) {
    first_ = other.first_, full_first_ = other.full_first_, col_ = other.col_, value_first_ = other.value_first_;
    copy_values(other);
  }
  /// The values of `other`, of this matrix's structure, rounded; with parts > 1 only those of
  /// share `part` (for splitting the copy over threads; the values must be sized already).
  template <class U>
  void copy_values(const BasicBlockMatrix<U>& other, int part = 0, int parts = 1) {
    if (parts == 1) values_.resize(other.values_.size());
    const std::size_t n = values_.size(), begin = n * part / parts, end = n * (part + 1) / parts;
    for (std::size_t k = begin; k < end; ++k) values_[k] = static_cast<T>(other.values_[k]);
  }

  /// y = A x (3 size() entries each, not overlapping).
  void multiply(const double* x, double* y) const { multiply_rows(0, size(), x, y); }
  /// The same for block rows begin .. end − 1 (y holds all rows).
  void multiply_rows(int begin, int end, const double* x, double* y) const;
  /// out = b − A x on block rows begin .. end − 1.
  void residual_rows(int begin, int end, const double* b, const double* x, double* out) const;
  /// (A x) restricted to block row b: four lanes at a time (x, y, z and a spare one), the
  /// scalar blocks scaling the column block's three entries, the full ones summing their
  /// columns; two sets of sums (even and odd blocks) halve the chain of dependent additions.
  [[gnu::always_inline]] void row_product(int b, const double* x, double out[3]) const {
    const T* v = values_.data() + value_first_[b];
    Lanes s[2] = {};
    const int n3 = 3 * size();
    int k = first_[b];
    const int full = full_first_[b], end = first_[b + 1];
    for (; k + 1 < full; k += 2, v += 2) {
      s[0] += static_cast<double>(v[0]) * load_x(x, 3 * col_[k], n3);
      s[1] += static_cast<double>(v[1]) * load_x(x, 3 * col_[k + 1], n3);
    }
    if (k < full) s[0] += static_cast<double>(*v++) * load_x(x, 3 * col_[k++], n3);
    for (; k + 1 < end; k += 2, v += 2 * kFullValues) {
      s[0] += full_times(v, x + 3 * col_[k]);
      s[1] += full_times(v + kFullValues, x + 3 * col_[k + 1]);
    }
    if (k < end) s[0] += full_times(v, x + 3 * col_[k]);
    const Lanes sum = s[0] + s[1];
    out[0] = sum[0], out[1] = sum[1], out[2] = sum[2];
  }

  /// The same, reading the row from its end: a sweep over rows in descending order then reads
  /// memory in one descending stream, which the hardware prefetchers follow (rows read forward
  /// in descending order were 4x slower on the 43k-vertex benchmark sheet).
  [[gnu::always_inline]] void row_product_descending(int b, const double* x, double out[3]) const {
    const T* v = values_.data() + (b + 1 < size() ? value_first_[b + 1] : values_.size());
    Lanes s[2] = {};
    const int n3 = 3 * size();
    int k = first_[b + 1] - 1;
    const int full = full_first_[b], begin = first_[b];
    for (; k - 1 >= full; k -= 2) {
      v -= 2 * kFullValues;
      s[0] += full_times(v + kFullValues, x + 3 * col_[k]);
      s[1] += full_times(v, x + 3 * col_[k - 1]);
    }
    if (k >= full) v -= kFullValues, s[0] += full_times(v, x + 3 * col_[k--]);
    for (; k - 1 >= begin; k -= 2) {
      v -= 2;
      s[0] += static_cast<double>(v[1]) * load_x(x, 3 * col_[k], n3);
      s[1] += static_cast<double>(v[0]) * load_x(x, 3 * col_[k - 1], n3);
    }
    if (k >= begin) s[0] += static_cast<double>(*--v) * load_x(x, 3 * col_[k], n3);
    const Lanes sum = s[0] + s[1];
    out[0] = sum[0], out[1] = sum[1], out[2] = sum[2];
  }

  /// The 3x3 block (b, c) added into out (row-major); nothing if it is not stored.
  void add_block(int b, int c, double* out) const;
  /// The scalar CSR matrix (scalar blocks as three diagonal entries), for a direct solver.
  Scalar to_scalar() const;

  // Building row by row: begin_row(), then the scalar blocks, then the full ones.
  void clear();
  void begin_row() { full_first_.push_back(static_cast<int>(col_.size())); value_first_.push_back(values_.size()); }
  void add_scalar(int c, double v) { col_.push_back(c), values_.push_back(static_cast<T>(v)); }
  void start_full() { full_first_.back() = static_cast<int>(col_.size()); }
  /// `v`: the block in the stored layout (kFullValues, column by column).
  void add_full(int c, const double* v) {
    col_.push_back(c);
    for (int i = 0; i < kFullValues; ++i) values_.push_back(static_cast<T>(v[i]));
  }
  void end_row() { first_.push_back(static_cast<int>(col_.size())); }
  /// Appends the rows of `other` (built the same way) below these.
  void append_rows(const BasicBlockMatrix& other);

  // Raw structure, for the multigrid's Galerkin products.
  int row_first(int b) const { return first_[b]; }
  int row_full_first(int b) const { return full_first_[b]; }
  int row_end(int b) const { return first_[b + 1]; }
  int col(int k) const { return col_[k]; }
  const T* row_values(int b) const { return values_.data() + value_first_[b]; }

 private:
  template <class U>
  friend class BasicBlockMatrix;
  /// x[i .. i + 2] in lanes 0–2 (lane 3 is the next entry, or 0 past the end).
  [[gnu::always_inline]] static Lanes load_x(const double* x, int i, int n3) {
    Lanes l;
    if (i + 4 <= n3) {
      std::memcpy(&l, x + i, sizeof l);
    } else {
      l = Lanes{x[i], x[i + 1], x[i + 2], 0.0};
    }
    return l;
  }
  /// A full block times x[0 .. 2] in lanes 0–2 (lane 3 holds a sum of other values). The
  /// last column is loaded from one value earlier and shifted, so as not to read past the
  /// block (and the array).
  [[gnu::always_inline]] static Lanes full_times(const T* v, const double* x) {
    const Lanes last = column(v + 5);
    return column(v) * x[0] + column(v + 3) * x[1] + __builtin_shufflevector(last, last, 1, 2, 3, 3) * x[2];
  }
  [[gnu::always_inline]] static Lanes column(const T* v) {
    if constexpr (std::is_same_v<T, double>) {
      Lanes l;
      std::memcpy(&l, v, sizeof l);
      return l;
    } else {
      typedef float FloatLanes __attribute__((vector_size(16)));
      FloatLanes f;
      std::memcpy(&f, v, sizeof f);
      return __builtin_convertvector(f, Lanes);
    }
  }
  std::vector<int> first_{0};   // size() + 1: row b's blocks are col_[first_[b] .. first_[b + 1])
  std::vector<int> full_first_;  // size(): its full blocks start here
  std::vector<int> col_;
  std::vector<std::size_t> value_first_;  // size(): row b's values start here
  std::vector<T> values_;
};

#pragma GCC diagnostic pop

using BlockMatrix = BasicBlockMatrix<double>;
using FloatBlockMatrix = BasicBlockMatrix<float>;

}  // namespace subflow
