/// \file randomized_pca.hpp
/// Randomized truncated PCA (Halko, Martinsson and Tropp 2011, algorithms 4.4 and 5.1): the top-k
/// components of m samples of dimension n from a few passes over the data instead of the m x m
/// Gram matrix, for thesis-scale segment models (issue 14: 18,432-dimensional samples, 15,804 of
/// them) where the exact PCAModel::build costs O(m n min(m, n)). The exact path stays for checks.
///
/// With A = (X - 1 mean^T)^T (n x m, the centred samples as columns), l = k + oversampling and an
/// m x l test matrix Omega (a sparse sign matrix, applied in the pass that computes the mean; or
/// Gaussian, see RandomizedPCAOptions::sparseNonzeros):
///   Y = A Omega, Q = qr(Y); then `powerIterations` times Z = qr(A^T Q), Q = qr(A Z);
///   finally B^T = A^T Q = Qz Rz, SVD of the l x l matrix Rz^T = Ur S Vr^T, basis = Q Ur (top k).
/// The mean is subtracted inside every product (A Omega = X^T Omega - mean (1^T Omega)), so the
/// data is never copied: the work space is O((n + m) l) besides the samples.
/// Cost: (2 powerIterations + 1) passes of 2 m n l multiply-adds and one pass of about m n
/// (sparseNonzeros + 4) additions (mean, trace, sparse sketch); + 1 full pass with a Gaussian Omega.
#pragma once

#include <Eigen/Core>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/core/random.hpp"
#include "morphage/linalg/dense_kernels.hpp"
#include "morphage/model/pca_model.hpp"

namespace morphage {

/// Options of randomizedPCA.
struct RandomizedPCAOptions {
  /// Number of components k, in [1, min(m, n)]. Components whose singular value is numerically
  /// zero (<= max(m, n) eps s_0, as in the exact build, or <= 16 eps ||X||_F: constant samples give
  /// none) are dropped, so the model may have fewer.
  long components = 10;
  /// Extra columns p of the random test matrix (l = min(k + p, min(m, n))); >= 0.
  long oversampling = 10;
  /// Power iterations Q in [0, 20], each followed by a QR re-orthonormalisation. Each costs two
  /// passes over the data; the error of sigma_j shrinks like (sigma_{l+1} / sigma_j)^(4Q + 2).
  int powerIterations = 2;
  /// Seed of the test matrix (results are identical for a seed, whatever the threads).
  std::uint64_t seed = 0;
  /// Test matrix Omega. 0 (default): Gaussian, the textbook algorithm (as scikit-learn's). k > 0:
  /// a sparse sign matrix with k entries +-1 per row at random columns (Martinsson and Tropp
  /// 2020, sec. 9.2), applied in the pass over the data that computes the mean and the trace, so
  /// the first product costs little more than reading the data: one full product fewer (at the
  /// thesis's segment-model size with Q = 2, 1.26 s instead of 1.5 s). The price, measured on
  /// exact spectra (tests/model/randomized_pca.test.cpp): sigma errors about twice the Gaussian's
  /// at the same Q, so use it with one power iteration more where accuracy is tight.
  int sparseNonzeros = 0;
  /// Covariance normalisation, as PCABuildOptions::normalization.
  PCANormalization normalization = PCANormalization::Biased;
  /// Probabilistic-PCA noise variance from the discarded variance, as the exact build computes it.
  bool estimateNoiseVariance = true;
  /// Run the products on the BLAS backend when it is compiled in (MORPHAGE_USE_BLAS, the
  /// morphage::blas target; its threads may change the last bits); false forces Eigen's kernels
  /// in fixed panels, whose results do not depend on the thread count.
  bool useBlas = true;
  /// Progress and cancellation (stages "mean", "range", "power iteration", "basis").
  ProgressCallback progress;
};

namespace detail {

/// Orthonormal basis (n x l) of the columns of Y by Householder QR.
template <class Mat>
Mat randomizedPcaOrthonormalize(const Mat& Y) {
  Eigen::HouseholderQR<Mat> qr(Y);
  return qr.householderQ() * Mat::Identity(Y.rows(), Y.cols());
}

}  // namespace detail

/// Randomized top-k PCA of m samples stored as the columns of the n x m column-major matrix
/// `samplesAsColumns` (the memory layout of numpy's C-order m x n array, as readNpyTransposed
/// returns it). The data is only read. Returns the PCAModel the exact build would give for the
/// same k up to the randomized approximation: mean, orthonormal basis (descending variance),
/// stddev w_i / sqrt(m) (or sqrt(m - 1) with Unbiased), total variance and noise variance from
/// the exact trace of the centred data. Throws InvalidArgument on bad options, fewer than 2
/// samples or non-finite values; Cancelled when the progress callback asks to stop.
template <class Scalar>
PCAModel<Scalar> randomizedPCAFromColumns(
    const Eigen::Ref<const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& samplesAsColumns,
    const RandomizedPCAOptions& opt = {}) {
  using Index = Eigen::Index;
  using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vec = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  const auto& Xt = samplesAsColumns;
  const Index n = Xt.rows(), m = Xt.cols();
  const std::string w = "randomizedPCA: ";
  if (m < 2) throw InvalidArgument(w + "need at least 2 samples (rows), got " + std::to_string(m));
  if (n < 1) throw InvalidArgument(w + "samples have no columns");
  const Index mn = std::min(m, n);
  if (opt.components < 1 || opt.components > mn)
    throw InvalidArgument(w + "components " + std::to_string(opt.components) + " outside [1, min(m, n) = " +
                          std::to_string(mn) + "] (m = " + std::to_string(m) + " samples, n = " + std::to_string(n) +
                          " values)");
  if (opt.oversampling < 0)
    throw InvalidArgument(w + "oversampling must be >= 0, got " + std::to_string(opt.oversampling));
  if (opt.powerIterations < 0 || opt.powerIterations > 20)
    throw InvalidArgument(w + "powerIterations " + std::to_string(opt.powerIterations) + " outside [0, 20]");
  if (opt.sparseNonzeros < 0 || opt.sparseNonzeros > 64)
    throw InvalidArgument(w + "sparseNonzeros " + std::to_string(opt.sparseNonzeros) + " outside [0, 64]");
  const ProgressCallback& cb = opt.progress;
  const Index k = Index(opt.components);
  const Index l = std::min<Index>(k + Index(opt.oversampling), mn);

  // Mean, the exact trace of the centred data and (sparse test matrix) Y = X^T Omega in one pass,
  // in row chunks (per value). Sums are shifted by the first sample (trace = sum (d - mean d)^2 =
  // sum d^2 - (sum d)^2 / m with d = x - x_0: no cancellation against a large mean), run in sample
  // order in Scalar over blocks of 64 samples and in double across blocks: deterministic whatever
  // the thread count.
  reportProgress(cb, "mean", 0, 1);
  const Index rowChunk = 2048;
  const Index nChunks = (n + rowChunk - 1) / rowChunk;
  const Index zeta = std::min<Index>(Index(opt.sparseNonzeros), l);
  // the sparse sign matrix: per sample (row of Omega) zeta distinct columns and signs
  std::vector<std::int32_t> omegaCol(std::size_t(m * zeta));
  std::vector<float> omegaSign(omegaCol.size());
  if (zeta > 0) {
    Random rng(opt.seed);
    std::vector<std::int32_t> cols(static_cast<std::size_t>(l));
    std::iota(cols.begin(), cols.end(), 0);
    for (Index j = 0; j < m; ++j)
      for (Index t = 0; t < zeta; ++t) {  // partial Fisher-Yates: zeta distinct columns
        const std::size_t pick = std::size_t(t) + std::size_t(rng.uniformInt(std::uint64_t(l - t)));
        std::swap(cols[std::size_t(t)], cols[pick]);
        omegaCol[std::size_t(j * zeta + t)] = cols[std::size_t(t)];
        omegaSign[std::size_t(j * zeta + t)] = (rng.bits() & 1) ? 1.f : -1.f;
      }
  }
  Vec mean(n);
  Mat Y0(zeta > 0 ? n : 0, zeta > 0 ? l : 0);
  std::vector<double> chunkSq(std::size_t(nChunks), 0.0);
  std::vector<std::pair<Index, Index>> bad(std::size_t(nChunks), {-1, -1});
  parallel_for(Index(0), nChunks, [&](Index c) {
    const Index r0 = c * rowChunk, h = std::min(rowChunk, n - r0);
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(h), sq = Eigen::VectorXd::Zero(h);
    const Vec x0 = Xt.col(0).segment(r0, h);
    Mat Yc = Mat::Zero(zeta > 0 ? h : 0, zeta > 0 ? l : 0);
    // plain loops (they vectorise): Scalar partial sums over blocks of 64 samples, then double
    Vec sumBlock = Vec::Zero(h), sqBlock = Vec::Zero(h);
    Scalar* sb = sumBlock.data();
    Scalar* qb = sqBlock.data();
    const Scalar* x0p = x0.data();
    for (Index j = 0; j < m; ++j) {
      const Scalar* x = Xt.data() + j * Xt.outerStride() + r0;
      for (Index i = 0; i < h; ++i) {
        const Scalar d = x[i] - x0p[i];
        sb[i] += d;
        qb[i] += d * d;
      }
      for (Index t = 0; t < zeta; ++t) {
        const std::size_t e = std::size_t(j * zeta + t);
        Scalar* y = Yc.data() + Index(omegaCol[e]) * h;
        const Scalar sign = Scalar(omegaSign[e]);
        for (Index i = 0; i < h; ++i) y[i] += sign * x[i];
      }
      if ((j & 63) == 63 || j + 1 == m) {
        sum += sumBlock.template cast<double>();
        sq += sqBlock.template cast<double>();
        sumBlock.setZero();
        sqBlock.setZero();
      }
    }
    if (!sum.allFinite() || !sq.allFinite()) {
      for (Index j = 0; j < m && bad[std::size_t(c)].first < 0; ++j)
        for (Index i = r0; i < r0 + h; ++i)
          if (!std::isfinite(double(Xt(i, j)))) {
            bad[std::size_t(c)] = {j, i};
            break;
          }
      return;
    }
    mean.segment(r0, h) = (x0.template cast<double>() + sum / double(m)).template cast<Scalar>();
    chunkSq[std::size_t(c)] = (sq - sum.cwiseAbs2() / double(m)).cwiseMax(0.0).sum();
    if (zeta > 0) Y0.middleRows(r0, h) = Yc;
  });
  std::pair<Index, Index> first{-1, -1};
  for (const auto& b : bad)
    if (b.first >= 0 && (first.first < 0 || b < first)) first = b;
  if (first.first >= 0)
    throw InvalidArgument(w + "sample " + std::to_string(first.first) + " (row " + std::to_string(first.first) +
                          ") has a non-finite value at index " + std::to_string(first.second));
  double trace = 0;
  for (double q : chunkSq) trace += q;
  if (zeta > 0) {  // centre: A Omega = X^T Omega - mean (1^T Omega)
    Eigen::Matrix<Scalar, 1, Eigen::Dynamic> colSum = Eigen::Matrix<Scalar, 1, Eigen::Dynamic>::Zero(l);
    for (std::size_t e = 0; e < omegaCol.size(); ++e) colSum(omegaCol[e]) += Scalar(omegaSign[e]);
    Y0.noalias() -= mean * colSum;
  }
  reportProgress(cb, "mean", 1, 1);

  // A M = X^T M - mean (1^T M) (n x l) in row panels, and A^T M = X M - 1 (mean^T M) (m x l)
  // in sample panels; each panel is one serial GEMM, so the result does not depend on threads.
  const Index panel = 256;
  const bool useBlas = blasKernelsAvailable<Scalar> && opt.useBlas &&
                       std::max({m, n, Xt.outerStride()}) < Index(std::numeric_limits<int>::max());
  (void)useBlas;  // unused without MORPHAGE_USE_BLAS
  auto timesA = [&](const Mat& M) {
    Mat Y(n, M.cols());
    const Eigen::Matrix<Scalar, 1, Eigen::Dynamic> s = M.colwise().sum();
#if defined(MORPHAGE_USE_BLAS)
    if constexpr (blasKernelsAvailable<Scalar>) {
      if (useBlas) {
        blasGemm(false, false, int(n), int(M.cols()), int(m), Xt.data(), int(Xt.outerStride()), M.data(),
                 int(M.rows()), Y.data(), int(n));
        Y.noalias() -= mean * s;
        return Y;
      }
    }
#endif
    parallel_for(Index(0), (n + panel - 1) / panel, [&](Index c) {
      const Index r0 = c * panel, h = std::min(panel, n - r0);
      Y.middleRows(r0, h).noalias() = Xt.middleRows(r0, h) * M;
      Y.middleRows(r0, h).noalias() -= mean.segment(r0, h) * s;
    });
    return Y;
  };
  auto timesAt = [&](const Mat& M) {
    Mat Z(m, M.cols());
    const Eigen::Matrix<Scalar, 1, Eigen::Dynamic> s = mean.transpose() * M;
#if defined(MORPHAGE_USE_BLAS)
    if constexpr (blasKernelsAvailable<Scalar>) {
      if (useBlas) {
        blasGemm(true, false, int(m), int(M.cols()), int(n), Xt.data(), int(Xt.outerStride()), M.data(),
                 int(M.rows()), Z.data(), int(m));
        Z.rowwise() -= s;
        return Z;
      }
    }
#endif
    parallel_for(Index(0), (m + panel - 1) / panel, [&](Index c) {
      const Index c0 = c * panel, h = std::min(panel, m - c0);
      Z.middleRows(c0, h).noalias() = Xt.middleCols(c0, h).transpose() * M;
      Z.middleRows(c0, h).rowwise() -= s;
    });
    return Z;
  };

  // Range finder (HMT algorithm 4.4, subspace iteration with QR between the products).
  reportProgress(cb, "range", 0, 1);
  Mat Q;
  if (zeta > 0) {
    Q = detail::randomizedPcaOrthonormalize<Mat>(Y0);
    Y0.resize(0, 0);
  } else {
    Mat Omega(m, l);
    Random rng(opt.seed);
    for (Index j = 0; j < l; ++j)
      for (Index i = 0; i < m; ++i) Omega(i, j) = Scalar(rng.normal());
    Q = detail::randomizedPcaOrthonormalize<Mat>(timesA(Omega));
  }
  reportProgress(cb, "range", 1, 1);
  const int P = opt.powerIterations;
  for (int q = 0; q < P; ++q) {
    reportProgress(cb, "power iteration", std::size_t(q), std::size_t(P));
    const Mat Z = detail::randomizedPcaOrthonormalize<Mat>(timesAt(Q));
    Q = detail::randomizedPcaOrthonormalize<Mat>(timesA(Z));
  }
  reportProgress(cb, "power iteration", std::size_t(P), std::size_t(P));

  // B = Q^T A (l x m): B^T = A^T Q = Qz Rz, so B = Rz^T Qz^T and the left singular vectors of B
  // are those of the small Rz^T; its SVD runs in double.
  reportProgress(cb, "basis", 0, 1);
  Eigen::MatrixXd R;
  {
    const Mat Bt = timesAt(Q);
    Eigen::HouseholderQR<Mat> qr(Bt);
    R = qr.matrixQR().topRows(l).template triangularView<Eigen::Upper>().toDenseMatrix().template cast<double>();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(R.transpose(), Eigen::ComputeFullU);
  const Eigen::VectorXd sv = svd.singularValues();  // descending
  const double eps = double(std::numeric_limits<Scalar>::epsilon());
  const double tol = double(std::max(m, n)) * eps * (sv.size() ? sv(0) : 0.0);
  // Also relative to the data's size, ||X||_F = sqrt(trace + m ||mean||^2): for constant samples
  // (trace 0) the sketch finds only the rounding of the centring, a few eps ||X||_F.
  const double dataNorm = std::sqrt(std::max(trace, 0.0) + double(m) * double(mean.template cast<double>().squaredNorm()));
  const double tolData = 16.0 * eps * dataNorm;
  Index kept = 0;
  while (kept < k && sv(kept) > tol && sv(kept) > tolData && sv(kept) > 0) ++kept;
  Mat basis(n, kept);
  {
    const Mat Ur = svd.matrixU().leftCols(kept).template cast<Scalar>();
    parallel_for(Index(0), (n + panel - 1) / panel, [&](Index c) {
      const Index r0 = c * panel, h = std::min(panel, n - r0);
      basis.middleRows(r0, h).noalias() = Q.middleRows(r0, h) * Ur;
    });
  }
  const double norm = opt.normalization == PCANormalization::Biased ? double(m) : double(m - 1);
  Vec stddev(kept);
  for (Index i = 0; i < kept; ++i) stddev(i) = Scalar(sv(i) / std::sqrt(norm));
  Scalar noise = Scalar(0);
  const double total = trace / norm;
  if (opt.estimateNoiseVariance && n > kept) {
    const double kept2 = double(stddev.template cast<double>().squaredNorm());
    noise = Scalar(std::max(0.0, (total - kept2) / double(n - kept)));
  }
  PCAModel<Scalar> model(std::move(mean), std::move(basis), std::move(stddev), noise);
  model.setBookkeeping(total, m);
  reportProgress(cb, "basis", 1, 1);
  return model;
}

/// randomizedPCAFromColumns for samples stored one per row (m x n, numpy's convention). Any
/// row-major matrix is read in place; other expressions are copied once.
template <class Scalar, class Derived>
PCAModel<Scalar> randomizedPCA(const Eigen::MatrixBase<Derived>& samples, const RandomizedPCAOptions& opt = {}) {
  using RowMat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  const Eigen::Ref<const RowMat> X(samples.template cast<Scalar>());
  if (X.outerStride() == X.cols()) {
    const Eigen::Map<const Mat> Xt(X.data(), X.cols(), X.rows());
    return randomizedPCAFromColumns<Scalar>(Xt, opt);
  }
  const Mat Xt = X.transpose();
  return randomizedPCAFromColumns<Scalar>(Xt, opt);
}

}  // namespace morphage
