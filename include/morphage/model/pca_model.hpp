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

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/large_buffer.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/core/random.hpp"
#include "morphage/linalg/dense_kernels.hpp"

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
  /// morphage's own AVX-512 kernels (linalg/dense_kernels.hpp), ahead of the BLAS: they run
  /// at the vector width the processor has, whatever kernel the BLAS was pinned to.
  bool useAvx512 = true;
  /// Progress and cancellation (stages "mean", "Gram matrix"/"covariance", "eigen", "basis").
  ProgressCallback progress;
};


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
  /// memory layout of numpy's C-order m x n array; readNpyTransposed reads one so). The basis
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
    morphage::require(std::isfinite(double(v)) && v >= Scalar(0), "PCAModel::setNoiseVariance: must be finite and >= 0");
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
    morphage::requireFinite(v, "PCAModel::coefficients input");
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
    morphage::requireFinite(Y, "PCAModel::coefficientsOfRows input");
    RowMatrix C(Y.rows(), numComponents());
    if (!orthonormal_) {
      for (Index r = 0; r < Y.rows(); ++r)
        C.row(r) = leastSquares(Y.row(r).transpose().template cast<Scalar>() - mean_).transpose();
      return C;
    }
#if defined(MORPHAGE_HAVE_AVX512_KERNELS)
    if constexpr (std::is_same<Scalar, double>::value) {
      if (avx512KernelsSupported() && C.size() > 0) {
        // C^T = U^T (Y - 1 mean^T)^T: Y's row-major storage is Y^T column-major and C's is C^T;
        // the mean is subtracted as Y is packed, so there is no centred copy of Y.
        const Eigen::Ref<const RowMatrix, 0, Eigen::OuterStride<>> Yr(Y.template cast<Scalar>());
        avx512GemmTransposedA(long(C.cols()), long(C.rows()), long(Yr.cols()), basis_.data(),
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
    morphage::requireFinite(alpha, "PCAModel::instance coefficients");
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
    const double pi = kPi;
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
    morphage::require(dim > 0 && dimension() % dim == 0,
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
    morphage::require(k >= 0 && k <= numComponents(), "PCAModel::truncated: k = " + std::to_string(k) +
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
    morphage::requireFinite(mean_, w + " mean");
    morphage::requireFinite(basis_, w + " basis");
    morphage::requireFinite(stddev_, w + " stddev");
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

}  // namespace morphage

// The build algorithm (Gram / covariance routes, refinement) lives in its own file.
#include "morphage/model/pca_builder.hpp"
