/// \file dense_kernels.hpp
/// The dense products behind large model builds: morphage's own AVX-512 double kernels (chosen at
/// run time, linalg/detail/dense_avx512.hpp), the optional CBLAS/LAPACKE backend
/// (MORPHAGE_USE_BLAS, the morphage::blas CMake target, linalg/detail/blas.hpp) and Eigen.
/// The raw entry points take column-major pointers with leading dimensions, as BLAS does;
/// DenseKernels wraps them for Eigen matrices.
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <functional>
#include <type_traits>

#include "morphage/core/error.hpp"
#include "morphage/linalg/detail/blas.hpp"
#include "morphage/linalg/detail/dense_avx512.hpp"

namespace morphage {

/// True when this build has the AVX-512 kernels and the processor runs them.
inline bool avx512KernelsSupported() noexcept {
#if defined(MORPHAGE_HAVE_AVX512_KERNELS)
  return detail::avx512::supported();
#else
  return false;
#endif
}

/// True when the BLAS/LAPACK backend is compiled in (MORPHAGE_USE_BLAS) and handles scalar S.
template <class S>
inline constexpr bool blasKernelsAvailable = detail::blas::blasAvailable<S>;

#if defined(MORPHAGE_HAVE_AVX512_KERNELS)
/// C (m x n) = A (m x k) B (k x n), column-major; may run in place (see detail::avx512::gemm).
/// `between(done, m)` reports finished row blocks on the calling thread. Needs
/// avx512KernelsSupported().
inline void avx512Gemm(long m, long n, long k, const double* A, long lda, const double* B, long ldb, double* C,
                       long ldc, const std::function<void(long, long)>& between = nullptr) {
  detail::avx512::gemm(m, n, k, A, lda, B, ldb, C, ldc, between);
}
/// C (m x n) = At^T (At k x m) (B - bRowOffset 1^T) (B k x n); bRowOffset may be null.
inline void avx512GemmTransposedA(long m, long n, long k, const double* At, long ldat, const double* B, long ldb,
                                  double* C, long ldc, const double* bRowOffset = nullptr) {
  detail::avx512::gemmTransposedA(m, n, k, At, ldat, B, ldb, C, ldc, bRowOffset);
}
/// Lower triangle of C (n x n) = A^T A, A column-major k x n.
inline void avx512GramLower(long n, long k, const double* A, long lda, double* C, long ldc) {
  detail::avx512::gramLower(n, k, A, lda, C, ldc);
}
#endif

#if defined(MORPHAGE_USE_BLAS)
/// Lower triangle of C (n x n) = op(A) op(A)^T (cblas ?syrk); `trans`: A is k x n.
template <class S>
inline void blasSyrkLower(bool trans, int n, int k, const S* A, int lda, S* C, int ldc) {
  detail::blas::syrkLower(trans, n, k, A, lda, C, ldc);
}
/// C (m x n) = op(A) op(B) (cblas ?gemm).
template <class S>
inline void blasGemm(bool ta, bool tb, int m, int n, int k, const S* A, int lda, const S* B, int ldb, S* C, int ldc) {
  detail::blas::gemm(ta, tb, m, n, k, A, lda, B, ldb, C, ldc);
}
/// Symmetric eigen-decomposition by divide and conquer (LAPACKE ?syevd): ascending w,
/// eigenvectors over A. Returns LAPACK's info (0 = success).
template <class S>
inline int blasSyevdLower(int n, S* A, int lda, S* w) {
  return detail::blas::syevdLower(n, A, lda, w);
}
#endif

/// The dense kernels of a PCA build (Gram matrix, product, symmetric eigen-decomposition, and an
/// orthogonalising rotation), on morphage's AVX-512 kernels when `avx512` is set (double only;
/// the caller checks avx512KernelsSupported()), on the BLAS/LAPACK backend when `blas` is set
/// (the caller checks blasKernelsAvailable<S>), and on Eigen otherwise. Column-major matrices.
template <class Mat>
struct DenseKernels {
  using S = typename Mat::Scalar;
  using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  bool blas = false;
  bool avx512 = false;  // set only when S is double and avx512KernelsSupported()

  /// Y^T Y (lower triangle is what eigenDescending reads).
  Mat columnGram(const Eigen::Ref<const Mat>& Y) const {
    Mat G(Y.cols(), Y.cols());
#if defined(MORPHAGE_HAVE_AVX512_KERNELS)
    if constexpr (std::is_same<S, double>::value) {
      if (avx512) {
        avx512GramLower(long(Y.cols()), long(Y.rows()), Y.data(), long(Y.outerStride()), G.data(), long(G.rows()));
        return G;
      }
    }
#endif
#if defined(MORPHAGE_USE_BLAS)
    if constexpr (blasKernelsAvailable<S>) {
      if (blas) {
        blasSyrkLower(true, int(Y.cols()), int(Y.rows()), Y.data(), int(Y.outerStride()), G.data(), int(G.rows()));
        return G;
      }
    }
#endif
    G.template triangularView<Eigen::Lower>() = Y.transpose() * Y;
    return G;
  }

  /// A B.
  Mat product(const Eigen::Ref<const Mat>& A, const Eigen::Ref<const Mat>& B) const {
    Mat C(A.rows(), B.cols());
#if defined(MORPHAGE_HAVE_AVX512_KERNELS)
    if constexpr (std::is_same<S, double>::value) {
      if (avx512) {
        avx512Gemm(long(A.rows()), long(B.cols()), long(A.cols()), A.data(), long(A.outerStride()), B.data(),
                     long(B.outerStride()), C.data(), long(C.rows()));
        return C;
      }
    }
#endif
#if defined(MORPHAGE_USE_BLAS)
    if constexpr (blasKernelsAvailable<S>) {
      if (blas) {
        if (C.size() == 0) return C;
        if (A.cols() == 0) return Mat::Zero(A.rows(), B.cols());
        blasGemm(false, false, int(A.rows()), int(B.cols()), int(A.cols()), A.data(), int(A.outerStride()), B.data(),
                   int(B.outerStride()), C.data(), int(C.rows()));
        return C;
      }
    }
#endif
    C.noalias() = A * B;
    return C;
  }

  /// Eigenvalues of the symmetric G (lower triangle) in descending order, with eigenvectors as
  /// matching columns of E. G is consumed.
  void eigenDescending(Mat& G, Vec& lam, Mat& E) const {
#if defined(MORPHAGE_USE_BLAS)
    if constexpr (blasKernelsAvailable<S>) {
      if (blas) {
        Vec w(G.rows());
        if (G.rows() > 0 && blasSyevdLower(int(G.rows()), G.data(), int(G.rows()), w.data()) != 0)
          throw NumericalError("DenseKernels: eigen-decomposition (LAPACK syevd) did not converge");
        lam = w.reverse();
        E = G.rowwise().reverse();
        return;
      }
    }
#endif
    Eigen::SelfAdjointEigenSolver<Mat> es(G, Eigen::ComputeEigenvectors);
    if (es.info() != Eigen::Success) throw NumericalError("DenseKernels: eigen-decomposition did not converge");
    lam = es.eigenvalues().reverse();
    E = es.eigenvectors().rowwise().reverse();
  }

  /// Rotation W (t x t, orthogonal) that makes the columns of Y W mutually orthogonal, found
  /// from the small Gram matrix Y^T Y. Columns whose squared norm is below tau^2 times the
  /// largest are refined again on their own (recursively), so small singular values keep their
  /// relative accuracy instead of drowning in the eigen-solver's absolute error eps * ||Y||^2.
  Mat orthogonalizingRotation(const Eigen::Ref<const Mat>& Y, double tau, int depth) const {
    const Eigen::Index t = Y.cols();
    if (t == 0) return Mat::Identity(0, 0);
    Mat G = columnGram(Y);
    Vec lam;
    Mat W;
    eigenDescending(G, lam, W);
    const double top = double(lam(0));
    if (!(top > 0)) return W;
    Eigen::Index head = 0;
    while (head < t && double(lam(head)) >= tau * tau * top) ++head;
    const Eigen::Index sub = t - head;
    if (sub > 0 && head > 0 && depth < 6) {
      const Mat Z = product(Y, W.rightCols(sub));
      const Mat Wsub = orthogonalizingRotation(Z, tau, depth + 1);
      W.rightCols(sub) = product(W.rightCols(sub), Wsub);
    }
    return W;
  }
};

}  // namespace morphage
