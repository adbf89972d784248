/// \file grid_search.hpp
/// Model selection for nu-SVR (thesis 4.2.1: "determined by grid search and ten-fold cross
/// validation"): k-fold cross-validation with folds drawn deterministically from a seed, and a
/// grid over C and gamma (and nu) evaluated in parallel, reporting the mean squared error and
/// the correlation of the cross-validated predictions with the true values per cell.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/core/random.hpp"
#include "morphage/learn/nu_svr.hpp"
#include "morphage/learn/svr_gradient.hpp"

namespace morphage {

/// Fold of each of n samples (values 0..k-1): a seeded Fisher-Yates shuffle, then position mod k,
/// so fold sizes differ by at most one and the assignment depends only on (n, k, seed).
inline std::vector<int> kFoldAssignment(std::size_t n, int k, std::uint64_t seed) {
  morphage::require(k >= 2, "kFoldAssignment: need at least 2 folds, got " + std::to_string(k));
  morphage::require(std::size_t(k) <= n, "kFoldAssignment: " + std::to_string(k) + " folds for " +
                                           std::to_string(n) + " samples");
  std::vector<std::size_t> perm(n);
  for (std::size_t i = 0; i < n; ++i) perm[i] = i;
  Random rng(seed);
  for (std::size_t i = n; i > 1; --i) std::swap(perm[i - 1], perm[std::size_t(rng.uniformInt(i))]);
  std::vector<int> fold(n);
  for (std::size_t p = 0; p < n; ++p) fold[perm[p]] = int(p % std::size_t(k));
  return fold;
}

/// Cross-validated predictions and their quality.
struct CrossValidationResult {
  Eigen::VectorXd predictions;  ///< prediction of each sample by the model trained without its fold
  double mse = 0.0;             ///< mean squared error
  double correlation = 0.0;     ///< Pearson correlation of predictions with targets
  double squaredCorrelation = 0.0;  ///< what svm-train -v reports
};

/// Mean squared error and correlation of predictions p against targets y.
inline void scorePredictions(const Eigen::VectorXd& p, const Eigen::VectorXd& y, CrossValidationResult& r) {
  const double n = double(y.size());
  r.mse = (p - y).squaredNorm() / n;
  const double mp = p.mean(), my = y.mean();
  const double spp = (p.array() - mp).square().sum(), syy = (y.array() - my).square().sum();
  const double spy = ((p.array() - mp) * (y.array() - my)).sum();
  r.correlation = spp > 0 && syy > 0 ? spy / std::sqrt(spp * syy) : 0.0;
  r.squaredCorrelation = r.correlation * r.correlation;
}

/// k-fold cross-validation of nu-SVR with the given parameters and fold assignment.
template <class DX, class DY>
CrossValidationResult crossValidateNuSVR(const Eigen::MatrixBase<DX>& X, const Eigen::MatrixBase<DY>& y,
                                         const NuSVRParams& params, const std::vector<int>& fold) {
  const Eigen::Index n = X.rows();
  morphage::require(y.size() == n && Eigen::Index(fold.size()) == n,
                  "crossValidateNuSVR: X, y and fold must have the same number of samples");
  int k = 0;
  for (int f : fold) k = std::max(k, f + 1);
  const Eigen::MatrixXd Xd = X.template cast<double>();
  const Eigen::VectorXd yd = y.template cast<double>();
  CrossValidationResult r;
  r.predictions.resize(n);
  for (int f = 0; f < k; ++f) {
    std::vector<Eigen::Index> tr, te;
    for (Eigen::Index i = 0; i < n; ++i) (fold[std::size_t(i)] == f ? te : tr).push_back(i);
    if (te.empty()) continue;
    Eigen::MatrixXd Xt(Eigen::Index(tr.size()), Xd.cols());
    Eigen::VectorXd yt(Eigen::Index(tr.size()));
    for (std::size_t t = 0; t < tr.size(); ++t) {
      Xt.row(Eigen::Index(t)) = Xd.row(tr[t]);
      yt[Eigen::Index(t)] = yd[tr[t]];
    }
    const SVRModel<double> m = trainNuSVR(Xt, yt, params);
    Eigen::MatrixXd Xe(Eigen::Index(te.size()), Xd.cols());
    for (std::size_t t = 0; t < te.size(); ++t) Xe.row(Eigen::Index(t)) = Xd.row(te[t]);
    Eigen::VectorXd pe;
    if (m.numSupportVectors() == 0) {
      pe = Eigen::VectorXd::Constant(Eigen::Index(te.size()), -m.rho);
    } else {
      pe = SVRGradient<double>(m, Xd.cols()).values(Xe);
    }
    for (std::size_t t = 0; t < te.size(); ++t) r.predictions[te[t]] = pe[Eigen::Index(t)];
  }
  scorePredictions(r.predictions, yd, r);
  return r;
}

/// Values start, start+step, ... up to and including stop (grid.py's range), e.g. log2 exponents.
inline std::vector<double> rangeInclusive(double start, double stop, double step) {
  morphage::require(step != 0 && std::isfinite(step), "range: step must be nonzero");
  morphage::require((stop - start) / step >= -1e-12, "range: step " + std::to_string(step) +
                                                       " does not lead from " + std::to_string(start) + " to " +
                                                       std::to_string(stop));
  std::vector<double> v;
  const long count = long(std::floor((stop - start) / step + 1e-9)) + 1;
  morphage::require(count <= 100000, "range: more than 100000 values");
  for (long i = 0; i < count; ++i) v.push_back(start + double(i) * step);
  return v;
}

/// One grid cell: parameters and cross-validated scores.
struct GridCell {
  double log2C = 0, log2Gamma = 0;
  double C = 1, gamma = 1, nu = 0.5;
  double mse = 0, correlation = 0, squaredCorrelation = 0;
};

/// All cells (C fastest-varying inside gamma inside nu) and the index of the lowest MSE.
struct GridSearchResult {
  std::vector<GridCell> cells;
  std::size_t best = 0;
};

/// Grid search over log2 C x log2 gamma x nu with k-fold CV (folds from `seed`), cells in
/// parallel. `base` supplies eps, shrinking and cache size. Results do not depend on threads.
template <class DX, class DY>
GridSearchResult gridSearchNuSVR(const Eigen::MatrixBase<DX>& X, const Eigen::MatrixBase<DY>& y,
                                 const std::vector<double>& log2Cs, const std::vector<double>& log2Gammas,
                                 const std::vector<double>& nus, int folds, std::uint64_t seed,
                                 NuSVRParams base = {}, const ProgressCallback& progress = {}) {
  morphage::require(!log2Cs.empty() && !log2Gammas.empty() && !nus.empty(), "gridSearchNuSVR: empty grid");
  const std::vector<int> fold = kFoldAssignment(std::size_t(X.rows()), folds, seed);
  GridSearchResult res;
  for (double nu : nus)
    for (double lg : log2Gammas)
      for (double lc : log2Cs) {
        GridCell c;
        c.log2C = lc;
        c.log2Gamma = lg;
        c.C = std::exp2(lc);
        c.gamma = std::exp2(lg);
        c.nu = nu;
        res.cells.push_back(c);
      }
  const Eigen::MatrixXd Xd = X.template cast<double>();
  const Eigen::VectorXd yd = y.template cast<double>();
  const std::size_t total = res.cells.size();
  std::size_t done = 0;
  std::mutex m;
  bool cancelled = false;
  reportProgress(progress, "grid search", 0, total);
  parallel_for<std::size_t>(0, total, [&](std::size_t i) {
    {
      std::lock_guard<std::mutex> lock(m);
      if (cancelled) return;
    }
    NuSVRParams p = base;
    p.C = res.cells[i].C;
    p.gamma = res.cells[i].gamma;
    p.nu = res.cells[i].nu;
    const CrossValidationResult cv = crossValidateNuSVR(Xd, yd, p, fold);
    res.cells[i].mse = cv.mse;
    res.cells[i].correlation = cv.correlation;
    res.cells[i].squaredCorrelation = cv.squaredCorrelation;
    std::lock_guard<std::mutex> lock(m);
    ++done;
    if (progress && !cancelled && !progress(Progress{"grid search", done, total})) cancelled = true;
  });
  if (cancelled) throw Cancelled("grid search");
  for (std::size_t i = 1; i < total; ++i)
    if (res.cells[i].mse < res.cells[res.best].mse) res.best = i;
  return res;
}

}  // namespace morphage
