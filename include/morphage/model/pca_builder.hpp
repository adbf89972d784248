/// \file pca_builder.hpp
/// How PCAModel::build computes a model from samples (thesis eq. 3.1-3.9): centring, the m x m
/// Gram matrix or the n x n covariance (whichever is smaller), its eigen-decomposition, the basis
/// product, and a refinement of small components so every kept sigma_i matches an SVD of the
/// centred data. The model type and its use are in pca_model.hpp, which includes this file;
/// the dense products are linalg/dense_kernels.hpp.
#pragma once

#include <Eigen/Core>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/large_buffer.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/linalg/dense_kernels.hpp"
#include "morphage/model/pca_model.hpp"

namespace morphage {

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
  // First non-finite value per chunk as (sample, value index), found before centring smears a
  // NaN over the whole column.
  std::vector<std::pair<Index, Index>> bad(std::size_t(nChunks), {-1, -1});
  std::vector<double> sumsq(std::size_t(nChunks), 0.0);
  parallel_for(Index(0), nChunks, [&](Index c) {
    const Index c0 = c * colChunk, w = std::min(colChunk, n - c0);
    Eigen::Matrix<double, Eigen::Dynamic, 1> acc = Eigen::Matrix<double, Eigen::Dynamic, 1>::Zero(w);
    for (Index r = 0; r < m; ++r) acc += X.row(r).segment(c0, w).transpose().template cast<double>();
    if (!acc.allFinite()) {
      for (Index r = 0; r < m && bad[std::size_t(c)].first < 0; ++r)
        for (Index j = c0; j < c0 + w; ++j)
          if (!std::isfinite(double(X(r, j)))) {
            bad[std::size_t(c)] = {r, j};
            break;
          }
      return;
    }
    double sq = 0;
    for (Index r = 0; r < m; ++r) sq += double(X.row(r).segment(c0, w).template cast<double>().squaredNorm());
    sumsq[std::size_t(c)] = sq;
    acc /= double(m);
    mean.segment(c0, w) = acc.template cast<Scalar>();
    for (Index r = 0; r < m; ++r) X.row(r).segment(c0, w) -= mean.segment(c0, w).transpose();
  });
  std::pair<Index, Index> first{-1, -1};
  for (const auto& b : bad)
    if (b.first >= 0 && (first.first < 0 || b < first)) first = b;
  if (first.first >= 0)
    throw InvalidArgument("PCAModel::build: sample " + std::to_string(first.first) + " (row " +
                          std::to_string(first.first) + ") has a non-finite value at index " +
                          std::to_string(first.second) + " (column " + std::to_string(first.second) + ")");
  reportProgress(cb, "mean", 1, 1);

  const bool gram = m <= n;
  const Index r = gram ? m : n;  // size of the small symmetric matrix
  // The BLAS backend (MORPHAGE_USE_BLAS) takes the three dense kernels when it handles Scalar and
  // the sizes fit its 32-bit integers.
  const bool useBlas = blasKernelsAvailable<Scalar> && opt.useBlas &&
                       std::max(m, n) < Index(std::numeric_limits<int>::max());
  const bool useAvx512 = std::is_same<Scalar, double>::value && opt.useAvx512 && avx512KernelsSupported();
  DenseKernels<Matrix> kernels;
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
    if constexpr (blasKernelsAvailable<Scalar>) {
      reportProgress(cb, stage, 0, 1);
      blasSyrkLower(gram, int(r), int(gram ? n : m), X.data(), int(n), G.data(), int(r));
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
        avx512Gemm(long(n), long(k), long(m), Xt.data(), long(n), V.data(), long(m), Xt.data(), long(n),
                             progress);
      }
#endif
    } else if (useBlas) {
#if defined(MORPHAGE_USE_BLAS)
      if constexpr (blasKernelsAvailable<Scalar>) {
        // One threaded GEMM per panel, small enough to report progress.
        const Index rc = 2048;
        Matrix panel;
        for (Index r0 = 0; r0 < n; r0 += rc) {
          reportProgress(cb, "basis", std::size_t(r0), std::size_t(n));
          const Index w = std::min(rc, n - r0);
          panel = Xt.middleRows(r0, w);
          blasGemm(false, false, int(w), int(k), int(m), panel.data(), int(w), V.data(), int(m),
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
    adviseHugePages(model.basis_);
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
