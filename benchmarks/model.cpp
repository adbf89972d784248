// Benchmarks of the model module (issue "Morphable models"): PCAModel builds at the thesis's
// attribute-fitting size (773 samples x 39,954 = 3 x 13,318 dimensions) and at Basel Face Model
// size (200 x 160,470), float64, against Eigen's BDCSVD of the same centred data in the same
// binary; projection of 1,000 faces onto the 773-sample model. The third build argument picks the
// kernels: 0 the defaults (morphage's AVX-512 products on processors that have them, then the
// BLAS when linked), 1 without the AVX-512 products, so one run shows what they bring.
//
// Data: a random population with a decaying spectrum (s_i ~ exp(-i / 60) plus white noise of
// 1e-3), offset by a mean of magnitude 100, generated once per size with morphage::Random.
#include <benchmark/benchmark.h>

#include <morphage/core/random.hpp>
#include <morphage/model/pca_model.hpp>

#include <Eigen/SVD>

#include <cmath>
#include <cstring>
#include <map>

namespace {

using RowMatrix = morphage::PCAModel<double>::RowMatrix;

const RowMatrix& population(Eigen::Index m, Eigen::Index n) {
  static std::map<std::pair<Eigen::Index, Eigen::Index>, RowMatrix> cache;
  auto it = cache.find({m, n});
  if (it != cache.end()) return it->second;
  morphage::Random rng(1234);
  // Low-rank part: 60 smooth-ish factors with decaying weights; plus white noise.
  const Eigen::Index r = 60;
  Eigen::MatrixXd L(m, r), R(r, n);
  for (Eigen::Index j = 0; j < r; ++j)
    for (Eigen::Index i = 0; i < m; ++i) L(i, j) = rng.normal() * std::exp(-double(j) / 15.0);
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < r; ++i) R(i, j) = rng.normal();
  RowMatrix X = L * R;
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] += 1e-3 * rng.normal();
  Eigen::RowVectorXd mean(n);
  for (Eigen::Index j = 0; j < n; ++j) mean(j) = 100.0 * rng.normal();
  X.rowwise() += mean;
  return cache.emplace(std::make_pair(m, n), std::move(X)).first->second;
}

void BM_PCAModelBuild(benchmark::State& state) {
  const RowMatrix& X = population(state.range(0), state.range(1));
  morphage::PCABuildOptions opt;
  opt.useAvx512 = state.range(2) == 0;
  state.SetLabel(state.range(2) == 0 ? "default kernels" : "no AVX-512 kernels");
  for (auto _ : state) {
    // The samples as columns (the memory of the row-major X), copied untimed: the build centres
    // them and computes its basis into the same storage, as `morphage pca build` does.
    state.PauseTiming();
    Eigen::MatrixXd columns(X.cols(), X.rows());
    std::memcpy(columns.data(), X.data(), std::size_t(X.size()) * sizeof(double));
    state.ResumeTiming();
    auto model = morphage::PCAModel<double>::buildFromColumnsInPlace(columns, opt);
    benchmark::DoNotOptimize(model.stddev().data());
  }
  state.counters["threads"] = morphage::parallelThreads();
}

void BM_EigenBDCSVD(benchmark::State& state) {
  const RowMatrix& X = population(state.range(0), state.range(1));
  for (auto _ : state) {
    // Same work as a PCA: centre, thin SVD with the right singular vectors (the basis).
    Eigen::MatrixXd Xc = X.rowwise() - X.colwise().mean();
    Eigen::BDCSVD<Eigen::MatrixXd> svd(Xc, Eigen::ComputeThinV);
    benchmark::DoNotOptimize(svd.singularValues().data());
  }
}

void BM_PCAModelProject1000(benchmark::State& state) {
  const RowMatrix& X = population(773, 39954);
  static const morphage::PCAModel<double> model = [&] {
    RowMatrix copy = X;
    return morphage::PCAModel<double>::buildInPlace(copy);
  }();
  morphage::Random rng(5);
  RowMatrix Y(1000, X.cols());
  for (Eigen::Index i = 0; i < Y.rows(); ++i) Y.row(i) = model.sample(rng).transpose();
  for (auto _ : state) {
    RowMatrix C = model.coefficientsOfRows(Y);
    benchmark::DoNotOptimize(C.data());
  }
  state.SetItemsProcessed(state.iterations() * 1000);
}

}  // namespace

BENCHMARK(BM_PCAModelBuild)
    ->Args({773, 39954, 0})
    ->Args({773, 39954, 1})
    ->Args({200, 160470, 0})
    ->Args({200, 160470, 1})
    ->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_EigenBDCSVD)->Args({773, 39954})->Args({200, 160470})->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_PCAModelProject1000)->Unit(benchmark::kMillisecond)->Iterations(3);

BENCHMARK_MAIN();
