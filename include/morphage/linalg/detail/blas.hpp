/// \file blas.hpp
/// Optional BLAS/LAPACK backend for the few dense kernels that dominate large builds (the PCA
/// Gram matrix, its eigen-decomposition and the basis product). Enabled when the consumer
/// defines MORPHAGE_USE_BLAS and links CBLAS and LAPACKE (the `morphage::blas` CMake target does
/// both); otherwise `blasAvailable<S>` is false and callers use Eigen. Column-major throughout.
#pragma once

#include <algorithm>
#include <type_traits>
#include <vector>

#if defined(MORPHAGE_USE_BLAS)
#include <cblas.h>
#include <lapacke.h>
#endif

namespace morphage {
namespace detail {
namespace blas {

/// True when the backend is compiled in and handles scalar S (float or double).
template <class S>
inline constexpr bool blasAvailable =
#if defined(MORPHAGE_USE_BLAS)
    std::is_same<S, float>::value || std::is_same<S, double>::value;
#else
    false;
#endif

#if defined(MORPHAGE_USE_BLAS)
inline CBLAS_TRANSPOSE op(bool t) { return t ? CblasTrans : CblasNoTrans; }

/// Lower triangle of C (n x n) = op(A) op(A)^T, op(A) n x k; `trans`: A is k x n and transposed.
inline void syrkLower(bool trans, int n, int k, const double* A, int lda, double* C, int ldc) {
  cblas_dsyrk(CblasColMajor, CblasLower, op(trans), n, k, 1.0, A, lda, 0.0, C, ldc);
}
inline void syrkLower(bool trans, int n, int k, const float* A, int lda, float* C, int ldc) {
  cblas_ssyrk(CblasColMajor, CblasLower, op(trans), n, k, 1.0f, A, lda, 0.0f, C, ldc);
}

/// C (m x n) = op(A) op(B), op(A) m x k, op(B) k x n.
inline void gemm(bool ta, bool tb, int m, int n, int k, const double* A, int lda, const double* B, int ldb,
                 double* C, int ldc) {
  cblas_dgemm(CblasColMajor, op(ta), op(tb), m, n, k, 1.0, A, lda, B, ldb, 0.0, C, ldc);
}
inline void gemm(bool ta, bool tb, int m, int n, int k, const float* A, int lda, const float* B, int ldb,
                 float* C, int ldc) {
  cblas_sgemm(CblasColMajor, op(ta), op(tb), m, n, k, 1.0f, A, lda, B, ldb, 0.0f, C, ldc);
}

/// Eigen-decomposition of the symmetric n x n matrix A (lower triangle read) by divide and
/// conquer: ascending eigenvalues in w, eigenvectors overwrite A. Returns LAPACK's info (0 = ok).
inline int syevdLower(int n, double* A, int lda, double* w) {
  return int(LAPACKE_dsyevd(LAPACK_COL_MAJOR, 'V', 'L', n, A, lda, w));
}
inline int syevdLower(int n, float* A, int lda, float* w) {
  return int(LAPACKE_ssyevd(LAPACK_COL_MAJOR, 'V', 'L', n, A, lda, w));
}
#endif

}  // namespace blas
}  // namespace detail
}  // namespace morphage
