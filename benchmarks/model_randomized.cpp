// Benchmark of the randomized truncated PCA (model/randomized_pca.hpp, issue 14 item 4) at 1/4 of
// the thesis's segment-model size in each direction: 3,951 samples x 4,608 dimensions (thesis:
// 15,804 x 18,432), float32, k = 40, oversampling 10, Q = 2 power iterations; against the exact
// PCAModel::build (double, see below) on the same data in the same binary, and against scikit-learn's
// PCA(n_components=40, svd_solver='randomized', iterated_power=2) run as a subprocess of the
// system python on the same data (its fit time, measured inside python, best of 3, excluding the
// load). Counters: sklearn_seconds, ratio_vs_sklearn and ratio_sparse_vs_sklearn (ours / sklearn, < 1 is faster; the
// second with the sparse sign test matrix, one product fewer), and the
// accuracy of the randomized model against the exact one (max relative sigma error over the 40
// components, largest principal angle in degrees).
//
// Data: rank-300 factors with weights 0.97^i plus white noise of 1e-3, offset by a mean of
// magnitude 10, generated once with morphage::Random (seeded).
//
// MORPHAGE_BENCH_RPCA_FULL=1 runs the thesis's full size instead (15,804 x 18,432 float32, 1.17 GB;
// the workload), where the exact build (4.6e12 multiply-adds) is skipped.
#include <benchmark/benchmark.h>

#include <morphage/core/random.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/model/randomized_pca.hpp>

#include <Eigen/SVD>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace {

using RowMatrixF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

const bool kRandFull = [] {
  const char* e = std::getenv("MORPHAGE_BENCH_RPCA_FULL");
  return e && std::string(e) == "1";
}();
const Eigen::Index kRandSamples = kRandFull ? 15804 : 3951, kRandDim = kRandFull ? 18432 : 4608;
constexpr Eigen::Index kRandK = 40;
constexpr int kRandQ = 2;

const RowMatrixF& randPopulation() {
  static RowMatrixF X = [] {
    morphage::Random rng(2024);
    const Eigen::Index r = 300;
    Eigen::MatrixXf L(kRandSamples, r), R(r, kRandDim);
    for (Eigen::Index j = 0; j < r; ++j)
      for (Eigen::Index i = 0; i < kRandSamples; ++i) L(i, j) = float(rng.normal() * std::pow(0.97, double(j)));
    for (Eigen::Index j = 0; j < kRandDim; ++j)
      for (Eigen::Index i = 0; i < r; ++i) R(i, j) = float(rng.normal());
    RowMatrixF Y = L * R;
    for (Eigen::Index i = 0; i < Y.size(); ++i) Y.data()[i] += float(1e-3 * rng.normal());
    Eigen::RowVectorXf mean(kRandDim);
    for (Eigen::Index j = 0; j < kRandDim; ++j) mean(j) = float(10.0 * rng.normal());
    Y.rowwise() += mean;
    return Y;
  }();
  return X;
}

/// Samples as the columns of an n x m matrix (the memory of the row-major X).
Eigen::MatrixXf randColumns(const RowMatrixF& X) {
  Eigen::MatrixXf C(X.cols(), X.rows());
  std::memcpy(C.data(), X.data(), std::size_t(X.size()) * sizeof(float));
  return C;
}

morphage::RandomizedPCAOptions randOptions() {
  morphage::RandomizedPCAOptions o;
  o.components = kRandK;
  o.powerIterations = kRandQ;
  o.oversampling = 10;
  o.seed = 1;
  return o;
}

// Timings of our builds (Gaussian, sparse sign test matrix), reused for the sklearn ratios.
double gRandOurSeconds = 0, gRandSparseSeconds = 0;

// state.range(0): 0 = Gaussian test matrix (as scikit-learn), 8 = sparse sign, 8 per sample.
void BM_RandomizedPCA(benchmark::State& state) {
  const RowMatrixF& X = randPopulation();
  const Eigen::MatrixXf columns = randColumns(X);
  auto opt = randOptions();
  opt.sparseNonzeros = int(state.range(0));
  double best = 1e300;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto model = morphage::randomizedPCAFromColumns<float>(columns, opt);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    benchmark::DoNotOptimize(model.stddev().data());
  }
  (opt.sparseNonzeros ? gRandSparseSeconds : gRandOurSeconds) = best;
  state.counters["samples"] = double(kRandSamples);
  state.counters["dimension"] = double(kRandDim);
  state.counters["k"] = double(kRandK);
  state.counters["Q"] = double(kRandQ);
  state.counters["threads"] = morphage::parallelThreads();
  state.counters["blas"] = morphage::blasKernelsAvailable<float> ? 1 : 0;
}
BENCHMARK(BM_RandomizedPCA)->ArgName("sparse")->Arg(0)->Arg(8)->Unit(benchmark::kSecond)->Iterations(3)->UseRealTime();

// The exact build runs in double: in float, LAPACK's ssyevd (the BLAS backend's eigen-solver)
// reported no convergence on this 3,951 x 3,951 Gram matrix when this benchmark was written.
void BM_ExactPCADouble(benchmark::State& state) {
  if (kRandFull) {
    state.SkipWithError("full size: the exact build (4.6e12 multiply-adds) is skipped");
    for (auto _ : state) {
    }
    return;
  }
  const RowMatrixF& X = randPopulation();
  morphage::PCABuildOptions eo;
  eo.maxComponents = kRandK;
  morphage::PCAModel<double> exact;
  for (auto _ : state) {
    state.PauseTiming();
    Eigen::MatrixXd columns = randColumns(X).cast<double>();
    state.ResumeTiming();
    exact = morphage::PCAModel<double>::buildFromColumnsInPlace(columns, eo);
    benchmark::DoNotOptimize(exact.stddev().data());
  }
  // Accuracy of the randomized model against this exact one.
  const auto rnd = morphage::randomizedPCAFromColumns<float>(randColumns(X), randOptions());
  const Eigen::VectorXd se = exact.stddev().cast<double>(), sr = rnd.stddev().cast<double>();
  state.counters["rand_max_rel_sigma_err"] = ((sr - se).cwiseAbs().array() / se.array()).maxCoeff();
  const Eigen::MatrixXd M = exact.basis().cast<double>().transpose() * rnd.basis().cast<double>();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(M);
  state.counters["rand_max_angle_deg"] =
      std::acos(std::min(1.0, svd.singularValues().minCoeff())) * 180.0 / 3.14159265358979323846;
  state.counters["threads"] = morphage::parallelThreads();
}
BENCHMARK(BM_ExactPCADouble)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// scikit-learn on the same float32 data, timed inside python (fit only, best of 3).
void BM_SklearnRandomizedPCA(benchmark::State& state) {
  if (std::system("/usr/bin/python3 -c 'import sklearn' >/dev/null 2>&1") != 0) {
    state.SkipWithError("scikit-learn not installed (apt-get install python3-sklearn)");
    for (auto _ : state) {
    }
    return;
  }
  const std::string dir = (std::filesystem::temp_directory_path() / ("morphage_bench_rpca_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(dir);
  const std::string npy = dir + "/X.npy", script = dir + "/fit.py", out = dir + "/t.txt";
  morphage::writeNpy(npy, randPopulation());
  {
    std::ofstream py(script);
    py << "import sys, time, numpy as np\n"
          "from sklearn.decomposition import PCA\n"
          "X = np.load(sys.argv[1])\n"
          "assert X.dtype == np.float32 and X.shape == (" << kRandSamples << ", " << kRandDim << ")\n"
          "best = 1e300\n"
          "for _ in range(3):\n"
          "    t0 = time.perf_counter()\n"
          "    PCA(n_components=" << kRandK << ", svd_solver='randomized', iterated_power=" << kRandQ
       << ", random_state=0).fit(X)\n"
          "    best = min(best, time.perf_counter() - t0)\n"
          "open(sys.argv[2], 'w').write(repr(best))\n";
  }
  double sk = -1;
  for (auto _ : state) {
    const std::string cmd = "/usr/bin/python3 " + script + " " + npy + " " + out;
    if (std::system(cmd.c_str()) != 0) {
      state.SkipWithError("the sklearn subprocess failed");
      break;
    }
    std::ifstream in(out);
    in >> sk;
  }
  std::filesystem::remove_all(dir);
  if (sk > 0) {
    state.counters["sklearn_seconds"] = sk;
    if (gRandOurSeconds > 0) {
      state.counters["morphage_seconds"] = gRandOurSeconds;
      state.counters["ratio_vs_sklearn"] = gRandOurSeconds / sk;
    }
    if (gRandSparseSeconds > 0) {
      state.counters["morphage_sparse_seconds"] = gRandSparseSeconds;
      state.counters["ratio_sparse_vs_sklearn"] = gRandSparseSeconds / sk;
    }
  }
}
BENCHMARK(BM_SklearnRandomizedPCA)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
