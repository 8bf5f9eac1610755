#pragma once
// A sparse matrix of 3x3 blocks in which every block is either a multiple of I3 or full, the
// shape of the Willmore block system: its mass and stiffness blocks are M_ij I3 and ½ L_ij I3,
// its curvature coupling τ (C − B − D)_ij is full. Storing one value for the first kind instead
// of three (with three column indices) makes a product read half the bytes of the scalar CSR
// matrix, and the multigrid levels built from it (block_multigrid.h) keep the same shape.
//
// Row b holds its scalar blocks first, then its full blocks (row-major, nine values each).

#include <Eigen/SparseCore>
#include <cstddef>
#include <vector>

namespace subflow {

class BlockMatrix {
 public:
  using Scalar = Eigen::SparseMatrix<double, Eigen::RowMajor>;

  /// The block structure of a scalar CSR matrix whose 3x3 blocks are diagonal (scalar blocks,
  /// whose three diagonal entries are equal: the first one is taken) or full, with the three
  /// scalar rows of a block row of equal length, as WillmorePattern builds them; `source`
  /// receives, for each stored value, the index of the scalar value it is read from.
  /// \throws std::invalid_argument if a block is neither.
  static BlockMatrix from_scalar(const Scalar& a, std::vector<int>& source);

  /// Rows and columns (in blocks).
  int size() const { return static_cast<int>(first_.size()) - 1; }
  std::size_t num_blocks() const { return col_.size(); }

  /// Refills the values from scalar values of the pattern from_scalar() saw.
  void gather(const double* scalar_values, const std::vector<int>& source);

  /// y = A x (3 size() entries each, not overlapping).
  void multiply(const double* x, double* y) const;
  /// (A x) restricted to block row b.
  void row_product(int b, const double* x, double out[3]) const {
    const double* v = values_.data() + value_first_[b];
    double s0 = 0, s1 = 0, s2 = 0;
    for (int k = first_[b]; k < full_first_[b]; ++k, ++v) {
      const double* xc = x + 3 * col_[k];
      s0 += *v * xc[0];
      s1 += *v * xc[1];
      s2 += *v * xc[2];
    }
    for (int k = full_first_[b]; k < first_[b + 1]; ++k, v += 9) {
      const double* xc = x + 3 * col_[k];
      s0 += v[0] * xc[0] + v[1] * xc[1] + v[2] * xc[2];
      s1 += v[3] * xc[0] + v[4] * xc[1] + v[5] * xc[2];
      s2 += v[6] * xc[0] + v[7] * xc[1] + v[8] * xc[2];
    }
    out[0] = s0, out[1] = s1, out[2] = s2;
  }

  /// The same, reading the row from its end: a sweep over rows in descending order then reads
  /// memory in one descending stream, which the hardware prefetchers follow (rows read forward
  /// in descending order are 4x slower on the Fig. 7 system).
  void row_product_descending(int b, const double* x, double out[3]) const {
    const double* v = values_.data() + (b + 1 < size() ? value_first_[b + 1] : values_.size());
    double s0 = 0, s1 = 0, s2 = 0;
    for (int k = first_[b + 1] - 1; k >= full_first_[b]; --k) {
      v -= 9;
      const double* xc = x + 3 * col_[k];
      s0 += v[0] * xc[0] + v[1] * xc[1] + v[2] * xc[2];
      s1 += v[3] * xc[0] + v[4] * xc[1] + v[5] * xc[2];
      s2 += v[6] * xc[0] + v[7] * xc[1] + v[8] * xc[2];
    }
    for (int k = full_first_[b] - 1; k >= first_[b]; --k) {
      --v;
      const double* xc = x + 3 * col_[k];
      s0 += *v * xc[0];
      s1 += *v * xc[1];
      s2 += *v * xc[2];
    }
    out[0] = s0, out[1] = s1, out[2] = s2;
  }

  /// The 3x3 block (b, c) added into out (row-major); nothing if it is not stored.
  void add_block(int b, int c, double* out) const;
  /// The scalar CSR matrix (scalar blocks as three diagonal entries), for a direct solver.
  Scalar to_scalar() const;

  // Building row by row: begin_row(), then the scalar blocks, then the full ones.
  void clear();
  void begin_row() { full_first_.push_back(static_cast<int>(col_.size())); value_first_.push_back(values_.size()); }
  void add_scalar(int c, double v) { col_.push_back(c), values_.push_back(v); }
  void start_full() { full_first_.back() = static_cast<int>(col_.size()); }
  void add_full(int c, const double* v) { col_.push_back(c), values_.insert(values_.end(), v, v + 9); }
  void end_row() { first_.push_back(static_cast<int>(col_.size())); }
  /// Appends the rows of `other` (built the same way) below these.
  void append_rows(const BlockMatrix& other);

  // Raw structure, for the multigrid's Galerkin products.
  int row_first(int b) const { return first_[b]; }
  int row_full_first(int b) const { return full_first_[b]; }
  int row_end(int b) const { return first_[b + 1]; }
  int col(int k) const { return col_[k]; }
  const double* row_values(int b) const { return values_.data() + value_first_[b]; }

 private:
  std::vector<int> first_{0};   // size() + 1: row b's blocks are col_[first_[b] .. first_[b + 1])
  std::vector<int> full_first_;  // size(): its full blocks start here
  std::vector<int> col_;
  std::vector<std::size_t> value_first_;  // size(): row b's values start here
  std::vector<double> values_;
};

}  // namespace subflow
