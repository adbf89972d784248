/// \file pca_model.hpp
/// PCAModel: the linear Gaussian model behind every morphable model (thesis chapter 3,
/// eq. 3.1-3.15): mean, orthonormal principal directions and their standard deviations, built
/// exactly and fast from example vectors stored one per row (numpy's convention).
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <string>
#include <type_traits>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/detail/blas.hpp"
#include "morphage/core/detail/dense_avx512.hpp"
#include "morphage/core/detail/large_buffer.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/core/random.hpp"

namespace morphage {

/// How PCAModel::build normalises the covariance (thesis eq. 3.5 uses 1/m).
enum class PCANormalization {
  Biased,   ///< Sigma = X X^T / m, the thesis's choice (default)
  Unbiased  ///< Sigma = X X^T / (m - 1), as statismo and the Basel Face Model use
};

/// Options of PCAModel::build.
struct PCABuildOptions {
  /// Keep at most this many components (<= 0: no limit).
  long maxComponents = 0;
  /// Keep the fewest leading components whose variance sums to at least this fraction of the
  /// total variance (1 keeps all; must be in (0, 1]).
  double varianceFraction = 1.0;
  /// Covariance normalisation.
  PCANormalization normalization = PCANormalization::Biased;
  /// Components with s_i <= rankTolerance * s_0 are dropped as numerically zero (the centred
  /// data has rank m - 1 at most). Negative: max(m, n) * machine epsilon, numpy's matrix_rank.
  double rankTolerance = -1.0;
  /// Estimate the probabilistic-PCA noise variance from the discarded variance (Tipping and
  /// Bishop: the mean variance per discarded direction). Off: noise variance 0.
  bool estimateNoiseVariance = true;
  /// Use the BLAS/LAPACK backend when it is compiled in (MORPHAGE_USE_BLAS, the morphage::blas
  /// target); false forces Eigen's kernels.
  bool useBlas = true;
  /// For double data on a processor with AVX-512, compute the Gram matrix and the basis with
  /// morphage's own AVX-512 kernels (core/detail/dense_avx512.hpp), ahead of the BLAS: they run
  /// at the vector width the processor has, whatever kernel the BLAS was pinned to.
  bool useAvx512 = true;
  /// Progress and cancellation (stages "mean", "Gram matrix"/"covariance", "eigen", "basis").
  ProgressCallback progress;
};

namespace detail {

/// The dense kernels of a PCA build, on the BLAS/LAPACK backend when `blas` is true (the caller
/// checks blas::blasAvailable) and on Eigen otherwise. Column-major matrices.
template <class Mat>
struct PCAKernels {
  using S = typename Mat::Scalar;
  using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  bool blas = false;
  bool avx512 = false;  // set only when S is double and avx512::supported()

  /// Y^T Y (lower triangle is what eigenDescending reads).
  Mat columnGram(const Eigen::Ref<const Mat>& Y) const {
    Mat G(Y.cols(), Y.cols());
#if defined(MORPHAGE_HAVE_AVX512_KERNELS)
    if constexpr (std::is_same<S, double>::value) {
      if (avx512) {
        avx512::gramLower(long(Y.cols()), long(Y.rows()), Y.data(), long(Y.outerStride()), G.data(), long(G.rows()));
        return G;
      }
    }
#endif
#if defined(MORPHAGE_USE_BLAS)
    if constexpr (blas::blasAvailable<S>) {
      if (blas) {
        blas::syrkLower(true, int(Y.cols()), int(Y.rows()), Y.data(), int(Y.outerStride()), G.data(), int(G.rows()));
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
        avx512::gemm(long(A.rows()), long(B.cols()), long(A.cols()), A.data(), long(A.outerStride()), B.data(),
                     long(B.outerStride()), C.data(), long(C.rows()));
        return C;
      }
    }
#endif
#if defined(MORPHAGE_USE_BLAS)
    if constexpr (blas::blasAvailable<S>) {
      if (blas) {
        if (C.size() == 0) return C;
        if (A.cols() == 0) return Mat::Zero(A.rows(), B.cols());
        blas::gemm(false, false, int(A.rows()), int(B.cols()), int(A.cols()), A.data(), int(A.outerStride()), B.data(),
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
    if constexpr (blas::blasAvailable<S>) {
      if (blas) {
        Vec w(G.rows());
        if (G.rows() > 0 && blas::syevdLower(int(G.rows()), G.data(), int(G.rows()), w.data()) != 0)
          throw NumericalError("PCAModel::build: eigen-decomposition (LAPACK syevd) did not converge");
        lam = w.reverse();
        E = G.rowwise().reverse();
        return;
      }
    }
#endif
    Eigen::SelfAdjointEigenSolver<Mat> es(G, Eigen::ComputeEigenvectors);
    if (es.info() != Eigen::Success) throw NumericalError("PCAModel::build: eigen-decomposition did not converge");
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

}  // namespace detail

/// A PCA model v = mean + U diag(sigma) alpha (thesis eq. 3.10-3.11) over vectors of dimension n
/// (n = 3 * #vertices for shapes stacked as in eq. 2.11), with k components.
///
/// - `mean()`     : n, the sample mean (3.2)
/// - `basis()`    : n x k, orthonormal columns u_i (principal directions, descending variance)
/// - `stddev()`   : k, sigma_i = w_i / sqrt(m) (3.9), or w_i / sqrt(m - 1) with
///                  PCANormalization::Unbiased, where w_i are the singular values of the
///                  centred data
/// - `noiseVariance()`: isotropic probabilistic-PCA noise (statismo's model carries one)
///
/// A model restricted to a vertex subset (restrictToVertices) has a basis whose columns are no
/// longer orthonormal; its coefficients are then found by (regularised) least squares.
template <class Scalar_>
class PCAModel {
public:
  using Scalar = Scalar_;
  using Index = Eigen::Index;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  /// Samples, one per row (m x n), as numpy stores them.
  using RowMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  PCAModel() = default;

  /// Model from its parts: mean (n), basis (n x k, orthonormal columns unless
  /// `orthonormal` is false), stddev (k, positive, any order is kept as given).
  PCAModel(Vector mean, Matrix basis, Vector stddev, Scalar noiseVariance = Scalar(0), bool orthonormal = true)
      : mean_(std::move(mean)), basis_(std::move(basis)), stddev_(std::move(stddev)),
        noiseVariance_(noiseVariance), orthonormal_(orthonormal) {
    validate();
    totalVariance_ = double(stddev_.squaredNorm()) + double(noiseVariance_) * double(mean_.size() - stddev_.size());
  }

  /// Builds the model from m samples, one per row (m x n). Uses the m x m Gram matrix when
  /// m <= n and the n x n covariance otherwise (both blocked and multithreaded), and refines
  /// components with small variance so that every kept s_i matches an SVD of the centred data to
  /// about eps * s_0 / s_i relative. Throws InvalidArgument for fewer than 2 samples, non-finite
  /// values or bad options; Cancelled when `options.progress` asks to stop.
  template <class Derived>
  static PCAModel build(const Eigen::MatrixBase<Derived>& samples, const PCABuildOptions& options = {}) {
    Matrix Xt = samples.transpose().template cast<Scalar>();
    return buildFromColumnsInPlace(Xt, options);
  }

  /// As build(), but uses `samples` (m x n) as scratch space instead of copying it (its contents
  /// are unspecified afterwards). Saves one copy of large data sets.
  static PCAModel buildInPlace(RowMatrix& samples, const PCABuildOptions& options = {});

  /// As buildInPlace(), for samples held as the columns of an n x m column-major matrix (the
  /// memory layout of numpy's C-order m x n array; io::readNpyTransposed reads one so). The basis
  /// is computed into the samples' own storage and `samplesAsColumns` is moved into the model:
  /// building needs no memory beyond the data and m x m work space. Afterwards it is empty.
  static PCAModel buildFromColumnsInPlace(Matrix& samplesAsColumns, const PCABuildOptions& options = {});

  /// Dimension n of the modelled vectors.
  Index dimension() const noexcept { return mean_.size(); }
  /// Number of components k.
  Index numComponents() const noexcept { return stddev_.size(); }
  /// Number of samples the model was built from (0 when assembled from parts or loaded).
  Index numSamples() const noexcept { return numSamples_; }

  const Vector& mean() const noexcept { return mean_; }
  /// n x k principal directions (orthonormal columns unless isOrthonormal() is false).
  const Matrix& basis() const noexcept { return basis_; }
  /// k standard deviations sigma_i (eq. 3.9).
  const Vector& stddev() const noexcept { return stddev_; }
  /// k variances lambda_i = sigma_i^2 (eq. 3.8).
  Vector variance() const { return stddev_.array().square().matrix(); }
  /// Isotropic noise variance of the probabilistic PCA model (0 when none).
  Scalar noiseVariance() const noexcept { return noiseVariance_; }
  void setNoiseVariance(Scalar v) {
    ::morphage::detail::require(std::isfinite(double(v)) && v >= Scalar(0), "PCAModel::setNoiseVariance: must be finite and >= 0");
    noiseVariance_ = v;
  }
  bool isOrthonormal() const noexcept { return orthonormal_; }

  /// Fraction of the total variance of the training data explained by each component (k).
  /// The total includes discarded components; for models assembled from parts it is the sum of
  /// the kept variances plus noiseVariance times the discarded directions.
  Vector explainedVariance() const {
    const double total = totalVariance_ > 0 ? totalVariance_ : 1.0;
    return (variance().template cast<double>() / total).template cast<Scalar>();
  }
  /// Total variance (trace of the covariance) of the training data.
  double totalVariance() const noexcept { return totalVariance_; }

  /// Coefficients alpha of a vector v (n) (eq. 3.12): diag(1/sigma) U^T (v - mean). For
  /// non-orthonormal (restricted) models: the least-squares / posterior-mean coefficients
  /// argmin ||U diag(sigma) alpha - (v - mean)||^2 + noiseVariance ||alpha||^2 (minimum norm
  /// when noiseVariance is 0).
  template <class Derived>
  Vector coefficients(const Eigen::MatrixBase<Derived>& v) const {
    requireBuilt("coefficients");
    if (v.size() != dimension())
      throw InvalidArgument("PCAModel::coefficients: vector has " + std::to_string(v.size()) +
                            " entries, expected " + std::to_string(dimension()));
    ::morphage::detail::requireFinite(v, "PCAModel::coefficients input");
    const Vector d = v.template cast<Scalar>() - mean_;
    if (orthonormal_) return (basis_.transpose() * d).cwiseQuotient(stddev_);
    return leastSquares(d);
  }

  /// Coefficients of many samples, one per row (p x n) -> p x k, one row per sample.
  template <class Derived>
  RowMatrix coefficientsOfRows(const Eigen::MatrixBase<Derived>& Y) const {
    requireBuilt("coefficientsOfRows");
    if (Y.cols() != dimension())
      throw InvalidArgument("PCAModel::coefficientsOfRows: samples have " + std::to_string(Y.cols()) +
                            " columns, expected " + std::to_string(dimension()));
    ::morphage::detail::requireFinite(Y, "PCAModel::coefficientsOfRows input");
    RowMatrix C(Y.rows(), numComponents());
    if (!orthonormal_) {
      for (Index r = 0; r < Y.rows(); ++r)
        C.row(r) = leastSquares(Y.row(r).transpose().template cast<Scalar>() - mean_).transpose();
      return C;
    }
#if defined(MORPHAGE_HAVE_AVX512_KERNELS)
    if constexpr (std::is_same<Scalar, double>::value) {
      if (detail::avx512::supported() && C.size() > 0) {
        // C^T = U^T (Y - 1 mean^T)^T: Y's row-major storage is Y^T column-major and C's is C^T;
        // the mean is subtracted as Y is packed, so there is no centred copy of Y.
        const Eigen::Ref<const RowMatrix, 0, Eigen::OuterStride<>> Yr(Y.template cast<Scalar>());
        detail::avx512::gemmTransposedA(long(C.cols()), long(C.rows()), long(Yr.cols()), basis_.data(),
                                        long(basis_.rows()), Yr.data(), long(Yr.outerStride()), C.data(),
                                        long(C.cols()), mean_.data());
        C.array().rowwise() /= stddev_.transpose().array();
        return C;
      }
    }
#endif
    RowMatrix D = Y.template cast<Scalar>();
    D.rowwise() -= mean_.transpose();
    C.noalias() = D * basis_;
    C.array().rowwise() /= stddev_.transpose().array();
    return C;
  }

  /// Reconstruction mean + U diag(sigma) alpha (eq. 3.10) of k coefficients.
  template <class Derived>
  Vector instance(const Eigen::MatrixBase<Derived>& alpha) const {
    requireBuilt("instance");
    if (alpha.size() != numComponents())
      throw InvalidArgument("PCAModel::instance: " + std::to_string(alpha.size()) + " coefficients, expected " +
                            std::to_string(numComponents()));
    ::morphage::detail::requireFinite(alpha, "PCAModel::instance coefficients");
    return mean_ + basis_ * (stddev_.cwiseProduct(alpha.template cast<Scalar>()));
  }
  /// Alias of instance() with the thesis's word.
  template <class Derived>
  Vector reconstruct(const Eigen::MatrixBase<Derived>& alpha) const { return instance(alpha); }

  /// Projection of v onto the model (instance of its coefficients).
  template <class Derived>
  Vector project(const Eigen::MatrixBase<Derived>& v) const { return instance(coefficients(v)); }

  /// Coefficients alpha ~ N(0, I) (k).
  Vector sampleCoefficients(Random& rng) const {
    Vector a(numComponents());
    for (Index i = 0; i < a.size(); ++i) a(i) = Scalar(rng.normal());
    return a;
  }
  /// A random instance: mean + U diag(sigma) alpha with alpha ~ N(0, I), plus isotropic noise of
  /// noiseVariance when `addNoise`.
  Vector sample(Random& rng, bool addNoise = false) const {
    requireBuilt("sample");
    Vector v = instance(sampleCoefficients(rng));
    if (addNoise && noiseVariance_ > Scalar(0)) {
      const double s = std::sqrt(double(noiseVariance_));
      for (Index i = 0; i < v.size(); ++i) v(i) += Scalar(s * rng.normal());
    }
    return v;
  }

  /// log N(alpha; 0, I) = -||alpha||^2 / 2 - k/2 log(2 pi) (eq. 3.15 with its normalisation).
  template <class Derived>
  double logPrior(const Eigen::MatrixBase<Derived>& alpha) const {
    if (alpha.size() != numComponents())
      throw InvalidArgument("PCAModel::logPrior: " + std::to_string(alpha.size()) + " coefficients, expected " +
                            std::to_string(numComponents()));
    const double pi = 3.14159265358979323846;
    return -0.5 * double(alpha.template cast<double>().squaredNorm()) - 0.5 * double(alpha.size()) * std::log(2 * pi);
  }

  /// Mahalanobis distance of v from the mean in model space: ||coefficients(v)||.
  template <class Derived>
  double mahalanobisDistance(const Eigen::MatrixBase<Derived>& v) const {
    return double(coefficients(v).template cast<double>().norm());
  }

  /// The model restricted to the given vertices (rows dim*i .. dim*i+dim-1 of mean and basis,
  /// in the order given), e.g. for fitting to sparse points. The result's basis is not
  /// orthonormal; its coefficients() solve a least-squares problem in the full model's alpha.
  PCAModel restrictToVertices(const std::vector<Index>& vertices, int dim = 3) const {
    requireBuilt("restrictToVertices");
    ::morphage::detail::require(dim > 0 && dimension() % dim == 0,
                    "PCAModel::restrictToVertices: dimension " + std::to_string(dimension()) +
                        " is not a multiple of " + std::to_string(dim));
    const Index nv = dimension() / dim;
    PCAModel r;
    r.mean_.resize(Index(vertices.size()) * dim);
    r.basis_.resize(Index(vertices.size()) * dim, numComponents());
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      if (vertices[i] < 0 || vertices[i] >= nv)
        throw InvalidArgument("PCAModel::restrictToVertices: vertex " + std::to_string(vertices[i]) + " at position " +
                              std::to_string(i) + " is outside [0, " + std::to_string(nv) + ")");
      for (int d = 0; d < dim; ++d) {
        r.mean_(Index(i) * dim + d) = mean_(vertices[i] * dim + d);
        r.basis_.row(Index(i) * dim + d) = basis_.row(vertices[i] * dim + d);
      }
    }
    r.stddev_ = stddev_;
    r.noiseVariance_ = noiseVariance_;
    r.orthonormal_ = false;
    r.totalVariance_ = totalVariance_;
    r.numSamples_ = numSamples_;
    return r;
  }

  /// The first k components (k <= numComponents()); the discarded variance moves into
  /// totalVariance bookkeeping only (noise variance unchanged).
  PCAModel truncated(Index k) const {
    ::morphage::detail::require(k >= 0 && k <= numComponents(), "PCAModel::truncated: k = " + std::to_string(k) +
                                                        " outside [0, " + std::to_string(numComponents()) + "]");
    PCAModel r = *this;
    r.basis_ = basis_.leftCols(k);
    r.stddev_ = stddev_.head(k);
    return r;
  }

  /// Same model in another scalar type.
  template <class S>
  PCAModel<S> cast() const {
    PCAModel<S> r(mean_.template cast<S>(), basis_.template cast<S>(), stddev_.template cast<S>(), S(noiseVariance_),
                  orthonormal_);
    r.setBookkeeping(totalVariance_, numSamples_);
    return r;
  }

  /// Sets the total variance and sample count reported by explainedVariance()/numSamples()
  /// (readers of model files that store them).
  void setBookkeeping(double totalVariance, Index numSamples) {
    totalVariance_ = totalVariance;
    numSamples_ = numSamples;
  }

private:
  /// The build on m samples of dimension n stored back to back at `data` (consumed); `storage`,
  /// when given, owns that memory and is moved into the model as its basis.
  static PCAModel buildCore(Scalar* data, Index m, Index n, Matrix* storage, const PCABuildOptions& opt);

  void requireBuilt(const char* what) const {
    if (mean_.size() == 0) throw InvalidArgument(std::string("PCAModel::") + what + ": the model is empty");
  }

  void validate() const {
    const std::string w = "PCAModel";
    if (basis_.rows() != mean_.size())
      throw InvalidArgument(w + ": basis has " + std::to_string(basis_.rows()) + " rows, mean has " +
                            std::to_string(mean_.size()) + " entries");
    if (basis_.cols() != stddev_.size())
      throw InvalidArgument(w + ": basis has " + std::to_string(basis_.cols()) + " columns, stddev has " +
                            std::to_string(stddev_.size()) + " entries");
    ::morphage::detail::requireFinite(mean_, w + " mean");
    ::morphage::detail::requireFinite(basis_, w + " basis");
    ::morphage::detail::requireFinite(stddev_, w + " stddev");
    for (Index i = 0; i < stddev_.size(); ++i)
      if (!(stddev_(i) > Scalar(0)))
        throw InvalidArgument(w + ": stddev(" + std::to_string(i) + ") = " + std::to_string(double(stddev_(i))) +
                              " is not positive");
    if (!(std::isfinite(double(noiseVariance_)) && noiseVariance_ >= Scalar(0)))
      throw InvalidArgument(w + ": noise variance must be finite and >= 0");
  }

  Vector leastSquares(const Vector& d) const {
    const Matrix W = basis_ * stddev_.asDiagonal();
    if (noiseVariance_ > Scalar(0)) {
      Matrix M = W.transpose() * W;
      M.diagonal().array() += noiseVariance_;
      return M.ldlt().solve(W.transpose() * d);
    }
    return W.completeOrthogonalDecomposition().solve(d);
  }

  Vector mean_;
  Matrix basis_;
  Vector stddev_;
  Scalar noiseVariance_ = Scalar(0);
  bool orthonormal_ = true;
  double totalVariance_ = 0.0;
  Index numSamples_ = 0;
};

// ------------------------------------------------------------------------------------------------

template <class Scalar>
PCAModel<Scalar> PCAModel<Scalar>::buildInPlace(RowMatrix& X, const PCABuildOptions& opt) {
  return buildCore(X.data(), X.rows(), X.cols(), nullptr, opt);
}

template <class Scalar>
PCAModel<Scalar> PCAModel<Scalar>::buildFromColumnsInPlace(Matrix& Xt, const PCABuildOptions& opt) {
  return buildCore(Xt.data(), Xt.cols(), Xt.rows(), &Xt, opt);
}

template <class Scalar>
PCAModel<Scalar> PCAModel<Scalar>::buildCore(Scalar* data, Index m, Index n, Matrix* storage,
                                             const PCABuildOptions& opt) {
  // The m samples of dimension n, sample j at data[j n, (j + 1) n): a row-major m x n view for
  // centring and the Gram matrix, a column-major n x m view for the in-place basis.
  Eigen::Map<RowMatrix> X(data, m, n);
  Eigen::Map<Matrix> Xt(data, n, m);
  if (m < 2) throw InvalidArgument("PCAModel::build: need at least 2 samples (rows), got " + std::to_string(m));
  if (n < 1) throw InvalidArgument("PCAModel::build: samples have no columns");
  if (!(opt.varianceFraction > 0.0 && opt.varianceFraction <= 1.0))
    throw InvalidArgument("PCAModel::build: varianceFraction " + std::to_string(opt.varianceFraction) +
                          " outside (0, 1]");
  const ProgressCallback& cb = opt.progress;

  // Mean (3.2) and centring (3.3), in column chunks so each thread streams its own slice; the
  // per-column sums run in row order, so the result does not depend on the thread count.
  reportProgress(cb, "mean", 0, 1);
  const Index colChunk = 2048;
  const Index nChunks = (n + colChunk - 1) / colChunk;
  Vector mean(n);
  std::vector<char> bad(std::size_t(nChunks), 0);
  std::vector<double> sumsq(std::size_t(nChunks), 0.0);
  parallel_for(Index(0), nChunks, [&](Index c) {
    const Index c0 = c * colChunk, w = std::min(colChunk, n - c0);
    Eigen::Matrix<double, Eigen::Dynamic, 1> acc = Eigen::Matrix<double, Eigen::Dynamic, 1>::Zero(w);
    for (Index r = 0; r < m; ++r) acc += X.row(r).segment(c0, w).transpose().template cast<double>();
    if (!acc.allFinite()) bad[std::size_t(c)] = 1;
    double sq = 0;
    for (Index r = 0; r < m; ++r) sq += double(X.row(r).segment(c0, w).template cast<double>().squaredNorm());
    sumsq[std::size_t(c)] = sq;
    acc /= double(m);
    mean.segment(c0, w) = acc.template cast<Scalar>();
    for (Index r = 0; r < m; ++r) X.row(r).segment(c0, w) -= mean.segment(c0, w).transpose();
  });
  for (std::size_t c = 0; c < bad.size(); ++c)
    if (bad[c]) ::morphage::detail::requireFinite(X.middleCols(Index(c) * colChunk, std::min(colChunk, n - Index(c) * colChunk)),
                                      "PCAModel::build samples (columns from " + std::to_string(Index(c) * colChunk) + ")");
  reportProgress(cb, "mean", 1, 1);

  const bool gram = m <= n;
  const Index r = gram ? m : n;  // size of the small symmetric matrix
  // The BLAS backend (MORPHAGE_USE_BLAS) takes the three dense kernels when it handles Scalar and
  // the sizes fit its 32-bit integers.
  const bool useBlas = detail::blas::blasAvailable<Scalar> && opt.useBlas &&
                       std::max(m, n) < Index(std::numeric_limits<int>::max());
  const bool useAvx512 = std::is_same<Scalar, double>::value && opt.useAvx512 && detail::avx512::supported();
  detail::PCAKernels<Matrix> kernels;
  kernels.blas = useBlas;
  kernels.avx512 = useAvx512;
  const double norm = opt.normalization == PCANormalization::Biased ? double(m) : double(m - 1);

  // G = X X^T (m x m) or C = X^T X (n x n), lower triangle. X is row-major, so its storage is
  // the column-major n x m matrix X^T.
  Matrix G(r, r);
  const char* stage = gram ? "Gram matrix" : "covariance";
  if (gram && useAvx512) {
    reportProgress(cb, stage, 0, 1);
    G = kernels.columnGram(Xt);
    reportProgress(cb, stage, 1, 1);
  } else if (useBlas) {
#if defined(MORPHAGE_USE_BLAS)
    if constexpr (detail::blas::blasAvailable<Scalar>) {
      reportProgress(cb, stage, 0, 1);
      detail::blas::syrkLower(gram, int(r), int(gram ? n : m), X.data(), int(n), G.data(), int(r));
      reportProgress(cb, stage, 1, 1);
    }
#endif
  } else {
    // In blocks; each block is one serial GEMM so the blocks run in parallel and results do not
    // depend on the thread count.
    const Index bs = 96;
    const Index nb = (r + bs - 1) / bs;
    std::vector<std::pair<Index, Index>> jobs;
    for (Index i = 0; i < nb; ++i)
      for (Index j = 0; j <= i; ++j) jobs.emplace_back(i, j);
    const Index nj = Index(jobs.size());
    const Index rounds = std::min<Index>(nj, 16);
    for (Index q = 0; q < rounds; ++q) {
      reportProgress(cb, stage, std::size_t(q), std::size_t(rounds));
      const Index j0 = nj * q / rounds, j1 = nj * (q + 1) / rounds;
      parallel_for(j0, j1, [&](Index jj) {
        const Index i = jobs[std::size_t(jj)].first, j = jobs[std::size_t(jj)].second;
        const Index i0 = i * bs, ri = std::min(bs, r - i0), k0 = j * bs, rj = std::min(bs, r - k0);
        if (gram)
          G.block(i0, k0, ri, rj).noalias() = X.middleRows(i0, ri) * X.middleRows(k0, rj).transpose();
        else
          G.block(i0, k0, ri, rj).noalias() = X.middleCols(i0, ri).transpose() * X.middleCols(k0, rj);
      });
    }
    reportProgress(cb, stage, std::size_t(rounds), std::size_t(rounds));
  }
  const double trace = double(G.diagonal().template cast<double>().sum());  // = ||X||_F^2

  reportProgress(cb, "eigen", 0, 1);
  Vector lam;  // descending
  Matrix E;    // matching eigenvector columns
  kernels.eigenDescending(G, lam, E);
  G.resize(0, 0);
  reportProgress(cb, "eigen", 1, 1);

  // Choose k from the eigenvalues (count, variance fraction, rank).
  const double eps = double(std::numeric_limits<Scalar>::epsilon());
  const double tol = opt.rankTolerance >= 0 ? opt.rankTolerance : double(std::max(m, n)) * eps;
  // Centring rounds every entry to about eps * |x|, so singular values below eps * ||X||_F of the
  // UNcentred data are rounding noise (the null direction of the centring among them), whatever
  // the spread: they are dropped unless an explicit rankTolerance is given.
  double frob2 = 0;
  for (double q : sumsq) frob2 += q;
  const double noiseFloor = opt.rankTolerance >= 0 ? 0.0 : 4.0 * eps * std::sqrt(frob2);
  const double lam0 = std::max(0.0, double(lam(0)));
  // Every eigenpair is a candidate: tiny eigenvalues carry the eigen-solver's absolute error
  // (about eps * lam0), so the rank decision waits for the refined singular values below.
  Index k = r;
  if (opt.varianceFraction < 1.0 && trace > 0) {
    double acc = 0;
    Index kv = 0;
    while (kv < k) {
      acc += std::max(0.0, double(lam(kv)));
      ++kv;
      if (acc >= opt.varianceFraction * trace * (1 - 1e-12)) break;
    }
    k = kv;
  }
  if (opt.maxComponents > 0) k = std::min<Index>(k, opt.maxComponents);
  if (lam0 <= 0) k = 0;

  // Refinement threshold: components below tau * s_0 get their own small eigen-problem. Above it
  // the Gram route's relative error in w_i, about eps (s_0 / w_i)^2, stays below 1e-10.
  const double tau = 1e-3;
  Index head = 0;
  while (head < k && double(lam(head)) >= tau * tau * lam0) ++head;

  Matrix Ucov;        // n x k, covariance route
  Vector sing(k);     // singular values w_i of the centred data
  // Gram route: U = X^T V (before the 1/w scaling) overwrites the samples' storage in row panels.
  // Row panel [r0, r0 + w) of U needs only the same panel of the n x m view Xt, so each panel is
  // copied out, multiplied by V and written back over its first k columns (k <= m).
  auto U = Xt.leftCols(gram ? k : 0);
  reportProgress(cb, "basis", 0, 1);
  if (gram) {
    const Matrix V = E.leftCols(k);
    E.resize(0, 0);
    if (useAvx512) {
#if defined(MORPHAGE_HAVE_AVX512_KERNELS)
      if constexpr (std::is_same<Scalar, double>::value) {
        // In place: each block of rows is packed before the same rows of U are written.
        const auto progress = [&](long done, long total) {
          reportProgress(cb, "basis", std::size_t(done), std::size_t(total));
        };
        detail::avx512::gemm(long(n), long(k), long(m), Xt.data(), long(n), V.data(), long(m), Xt.data(), long(n),
                             progress);
      }
#endif
    } else if (useBlas) {
#if defined(MORPHAGE_USE_BLAS)
      if constexpr (detail::blas::blasAvailable<Scalar>) {
        // One threaded GEMM per panel, small enough to report progress.
        const Index rc = 2048;
        Matrix panel;
        for (Index r0 = 0; r0 < n; r0 += rc) {
          reportProgress(cb, "basis", std::size_t(r0), std::size_t(n));
          const Index w = std::min(rc, n - r0);
          panel = Xt.middleRows(r0, w);
          detail::blas::gemm(false, false, int(w), int(k), int(m), panel.data(), int(w), V.data(), int(m),
                             Xt.data() + r0, int(n));
        }
      }
#endif
    } else {
      // Panels in parallel, each one serial GEMM (results do not depend on the thread count).
      const Index rc = 256;
      const Index nrc = (n + rc - 1) / rc;
      const Index rounds = std::min<Index>(nrc, 16);
      for (Index q = 0; q < rounds; ++q) {
        reportProgress(cb, "basis", std::size_t(q), std::size_t(rounds));
        parallel_for(nrc * q / rounds, nrc * (q + 1) / rounds, [&](Index c) {
          const Index r0 = c * rc, w = std::min(rc, n - r0);
          const Matrix panel = Xt.middleRows(r0, w);
          Xt.block(r0, 0, w, k).noalias() = panel * V;
        });
      }
    }
    if (head < k) {
      const Matrix W = kernels.orthogonalizingRotation(U.rightCols(k - head), tau, 0);
      U.rightCols(k - head) = kernels.product(U.rightCols(k - head), W);
    }
    for (Index i = 0; i < k; ++i) sing(i) = Scalar(std::sqrt(double(U.col(i).template cast<double>().squaredNorm())));
  } else {
    Ucov = E.leftCols(k);
    E.resize(0, 0);
    for (Index i = 0; i < head; ++i) sing(i) = Scalar(std::sqrt(std::max(0.0, double(lam(i)))));
    if (head < k) {
      const Matrix Y = X * Ucov.rightCols(k - head);  // m x t, = V_t diag(w_t) up to a rotation
      const Matrix W = kernels.orthogonalizingRotation(Y, tau, 0);
      Ucov.rightCols(k - head) = kernels.product(Ucov.rightCols(k - head), W);
      const Matrix YW = kernels.product(Y, W);
      for (Index i = head; i < k; ++i)
        sing(i) = Scalar(std::sqrt(double(YW.col(i - head).template cast<double>().squaredNorm())));
    }
  }

  // Sort descending, drop numerically zero components, normalise.
  std::vector<Index> order(static_cast<std::size_t>(k));
  std::iota(order.begin(), order.end(), Index(0));
  std::stable_sort(order.begin(), order.end(), [&](Index a, Index b) { return sing(a) > sing(b); });
  const double s0 = k > 0 ? double(sing(order[0])) : 0.0;
  Index kept = 0;
  while (kept < k && double(sing(order[std::size_t(kept)])) > std::max(tol * s0, noiseFloor) &&
         sing(order[std::size_t(kept)]) > Scalar(0))
    ++kept;
  if (opt.maxComponents > 0) kept = std::min<Index>(kept, opt.maxComponents);

  PCAModel model;
  model.mean_ = std::move(mean);
  model.stddev_.resize(kept);
  const bool identity = [&] {
    for (Index i = 0; i < kept; ++i)
      if (order[std::size_t(i)] != i) return false;
    return true;
  }();
  if (gram && identity && storage) {
    // Usual case: the basis already sits in the first columns of the samples' storage; dropping
    // the trailing columns of a column-major matrix shrinks it in place.
    storage->conservativeResize(n, kept);
    model.basis_ = std::move(*storage);
    storage->resize(0, 0);
  } else if (gram) {
    model.basis_.resize(n, kept);
    detail::adviseHugePages(model.basis_);
    for (Index i = 0; i < kept; ++i) model.basis_.col(i) = U.col(order[std::size_t(i)]);
  } else {
    model.basis_.resize(n, kept);
    for (Index i = 0; i < kept; ++i) model.basis_.col(i) = Ucov.col(order[std::size_t(i)]);
  }
  if (storage) storage->resize(0, 0);  // consumed in every case, as documented
  if (gram) parallel_for(Index(0), kept, [&](Index i) { model.basis_.col(i) /= sing(order[std::size_t(i)]); });
  for (Index i = 0; i < kept; ++i) model.stddev_(i) = Scalar(double(sing(order[std::size_t(i)])) / std::sqrt(norm));
  model.totalVariance_ = trace / norm;
  model.numSamples_ = m;
  if (opt.estimateNoiseVariance && n > kept) {
    const double kept2 = double(model.stddev_.template cast<double>().squaredNorm());
    model.noiseVariance_ = Scalar(std::max(0.0, (model.totalVariance_ - kept2) / double(n - kept)));
  }
  reportProgress(cb, "basis", 1, 1);
  return model;
}

}  // namespace morphage
