#include "engine/solvers/umfpack_lu.h"

#include <suitesparse/umfpack.h>

#include <cstdio>
#include <mutex>
#include <string>

#include "engine/core/errors.h"

// OpenBLAS, when it is the BLAS UMFPACK links, starts a thread per core for each dense update;
// flows run one per worker thread already, so BLAS is kept to the calling thread. Weak: absent
// with other BLAS implementations.
extern "C" void openblas_set_num_threads(int) __attribute__((weak));

namespace subflow {
namespace {

void single_threaded_blas() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (openblas_set_num_threads) openblas_set_num_threads(1);
  });
}


std::string status_text(int status) {
  switch (status) {
    case UMFPACK_WARNING_singular_matrix: return "the matrix is singular";
    case UMFPACK_ERROR_out_of_memory: return "out of memory";
    case UMFPACK_ERROR_invalid_matrix: return "invalid matrix";
    default: return "UMFPACK status " + std::to_string(status);
  }
}

}  // namespace

UmfpackLu::UmfpackLu(double max_factor_bytes) : max_factor_bytes_(max_factor_bytes) {
  single_threaded_blas();
  umfpack_dl_defaults(control_);
  // No refinement inside UMFPACK: its refinement repeats a matrix-vector product and a solve
  // that the caller (StaleLuSolver) does anyway, against the current matrix rather than the
  // factored one.
  control_[UMFPACK_IRSTEP] = 0;
}

UmfpackLu::~UmfpackLu() {
  free_numeric();
  free_symbolic();
}

void UmfpackLu::free_numeric() {
  if (numeric_) umfpack_dl_free_numeric(&numeric_);
  numeric_ = nullptr;
}

void UmfpackLu::free_symbolic() {
  if (symbolic_) umfpack_dl_free_symbolic(&symbolic_);
  symbolic_ = nullptr;
}

void UmfpackLu::analyze(const Matrix& a) {
  free_numeric();
  free_symbolic();
  matrix_ = &a;
  rows_ = a.rows();
  nonzeros_ = a.nonZeros();
  const SuiteSparse_long n = a.rows();
  // The CSR arrays of A are the CSC arrays of Aᵀ; 64-bit copies of the pattern for UMFPACK's
  // long interface, whose workspace is not limited to 2^31 entries (a 43k-vertex sheet needs it).
  outer_.assign(a.outerIndexPtr(), a.outerIndexPtr() + a.outerSize() + 1);
  inner_.assign(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros());
  // Large systems: UMFPACK compares its orderings (AMD, METIS, nested dissection) by their fill
  // and keeps the best. On the Willmore system of a 43k-vertex sheet (255k unknowns) AMD's factors would need
  // ~55 GB, METIS's 13 GB; on small ones AMD is best and the comparison is not worth its time.
  control_[UMFPACK_ORDERING] = n > kCompareOrderingsAbove ? UMFPACK_ORDERING_BEST : UMFPACK_ORDERING_AMD;
  double info[UMFPACK_INFO];
  const int status = umfpack_dl_symbolic(n, n, outer_.data(), inner_.data(), a.valuePtr(), &symbolic_, control_, info);
  if (status != UMFPACK_OK) throw NumericalError("sparse LU analysis failed: " + status_text(status));
  const double estimate = info[UMFPACK_NUMERIC_SIZE_ESTIMATE] * info[UMFPACK_SIZE_OF_UNIT];
  if (estimate > max_factor_bytes_) {
    free_symbolic();
    char text[200];
    std::snprintf(text, sizeof text,
                  "the system (%ld unknowns) is too large for the direct solver: its LU factors are estimated at "
                  "%.3g GB, above the limit of %.3g GB",
                  static_cast<long>(n), estimate / 1e9, max_factor_bytes_ / 1e9);
    throw CapacityError(text);
  }
}

void UmfpackLu::factorize(const Matrix& a) {
  if (!symbolic_ || matrix_ != &a || rows_ != a.rows() || nonzeros_ != a.nonZeros()) analyze(a);
  free_numeric();
  double info[UMFPACK_INFO];
  const int status = umfpack_dl_numeric(outer_.data(), inner_.data(), a.valuePtr(), symbolic_, &numeric_, control_, info);
  if (status != UMFPACK_OK) {
    free_numeric();
    throw NumericalError("sparse LU factorisation failed: " + status_text(status));
  }
  // UMFPACK's reciprocal condition estimate (min/max |diag U|): below the threshold the solution
  // is dominated by rounding in a (numerically) singular direction.
  rcond_ = info[UMFPACK_RCOND];
  if (!(rcond_ > kSingularRcond)) {
    free_numeric();
    char text[120];
    std::snprintf(text, sizeof text, "the system is numerically singular (reciprocal condition estimate %.2g)", rcond_);
    throw NumericalError(text);
  }
  SuiteSparse_long lnz = 0, unz = 0, rows = 0, cols = 0, udiag = 0;
  umfpack_dl_get_lunz(&lnz, &unz, &rows, &cols, &udiag, numeric_);
  factor_nonzeros_ = static_cast<std::size_t>(lnz) + static_cast<std::size_t>(unz);
}

void UmfpackLu::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
  x.resize(b.size());
  solve(b.data(), x.data());
}

void UmfpackLu::solve(const double* b, double* x) const {
  if (!numeric_) throw NumericalError("sparse LU solve before factorisation");
  // The factored matrix is Aᵀ: solving (Aᵀ)ᵀ x = b is UMFPACK's transposed system.
  // Without refinement UMFPACK does not read the matrix: the caller may have reassembled it.
  const int status = umfpack_dl_solve(UMFPACK_At, nullptr, nullptr, nullptr, x, b, numeric_, control_, nullptr);
  if (status != UMFPACK_OK) throw NumericalError("sparse LU solve failed: " + status_text(status));
}

}  // namespace subflow
