// Benchmarks of the learn module (issue 4): nu-SVR training on 773 samples x 199 coefficients
// (the thesis's population size and model dimension) against LIBSVM's svm-train spawned on the
// same data in the same run, and batched prediction / gradient evaluation. Data are synthetic:
// coefficients ~ N(0, I) with a smooth nonlinear attribute plus noise.
#include <filesystem>
#include <benchmark/benchmark.h>

#include <morphage/core/random.hpp>
#include <morphage/learn/libsvm_format.hpp>
#include <morphage/learn/nu_svr.hpp>
#include <morphage/learn/svr_gradient.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using namespace morphage;

struct Data {
  RowMatrix X;
  Eigen::VectorXd y;
  std::string file;
};

const Data& data() {
  static const Data d = [] {
    Data r;
    const int n = 773, k = 199;
    Random rng(2024);
    r.X.resize(n, k);
    r.y.resize(n);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < k; ++j) r.X(i, j) = rng.normal();
      const auto x = r.X.row(i);
      r.y[i] = 45 + 12 * std::tanh(0.6 * x(0) + 0.3 * x(1)) + 3 * x(2) * x(3) / (1 + x(2) * x(2)) + 0.3 * rng.normal();
    }
    r.file = std::filesystem::temp_directory_path().string() + "/morphage_bench_learn_" + std::to_string(::getpid()) + ".txt";
    writeLibsvmData(r.file, r.X, r.y);
    return r;
  }();
  return d;
}

morphage::NuSVRParams params() {
  NuSVRParams p;
  p.nu = 0.5;
  p.C = 16;
  p.gamma = 1.0 / 256;  // float-exact, so svm-train solves the identical problem
  p.eps = 1e-3;
  return p;
}

/// Wall time of one svm-train run on the same data (seconds), or -1 when it is missing.
double svmTrainSeconds() {
  const Data& d = data();
  const std::string model = d.file + ".model";
  const std::string cmd = "svm-train -s 4 -t 2 -n 0.5 -c 16 -g 0.00390625 -e 0.001 " + d.file + " " + model + " >/dev/null 2>&1";
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = std::system(cmd.c_str());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::remove(model.c_str());
  return rc == 0 ? s : -1.0;
}

void BM_NuSVRTrain_773x199(benchmark::State& state) {
  const Data& d = data();
  NuSVRReport rep;
  double total = 0;
  long runs = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto m = trainNuSVR(d.X, d.y, params(), &rep);
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++runs;
    benchmark::DoNotOptimize(m.rho);
  }
  // svm-train in the same run on the same file: the ratio is what the issue asks for (<= 0.5).
  double ref = 1e30;
  for (int i = 0; i < 3; ++i) ref = std::min(ref, svmTrainSeconds());
  state.counters["iterations"] = double(rep.iterations);
  state.counters["support_vectors"] = double(rep.numSV);
  state.counters["svm_train_s"] = ref;
  state.counters["ours_s"] = total / double(runs);
  if (ref > 0) state.counters["ratio_vs_svm_train"] = total / double(runs) / ref;
}
BENCHMARK(BM_NuSVRTrain_773x199)->Unit(benchmark::kMillisecond)->UseRealTime();

/// The peer itself as a benchmark row (process start and file parsing included, as users see it).
void BM_SvmTrain_773x199(benchmark::State& state) {
  for (auto _ : state) {
    const double s = svmTrainSeconds();
    if (s < 0) {
      state.SkipWithError("svm-train not available");
      break;
    }
  }
}
BENCHMARK(BM_SvmTrain_773x199)->Unit(benchmark::kMillisecond)->UseRealTime();

/// Same training without the precomputed kernel matrix (LRU cache of vectorised columns).
void BM_NuSVRTrain_773x199_cache(benchmark::State& state) {
  const Data& d = data();
  NuSVRParams p = params();
  p.cacheMB = 1.0;  // ~340 of 773 columns
  for (auto _ : state) benchmark::DoNotOptimize(trainNuSVR(d.X, d.y, p).rho);
}
BENCHMARK(BM_NuSVRTrain_773x199_cache)->Unit(benchmark::kMillisecond)->UseRealTime();

const SVRModel<double>& model() {
  static const SVRModel<double> m = trainNuSVR(data().X, data().y, params());
  return m;
}

RowMatrix queries(int n) {
  Random rng(7);
  RowMatrix Q(n, 199);
  for (Eigen::Index i = 0; i < Q.size(); ++i) Q.data()[i] = rng.normal();
  return Q;
}

void BM_SVRPredictBatch(benchmark::State& state) {
  const SVRGradient<double> G(model());
  const RowMatrix Q = queries(int(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(G.values(Q).sum());
  state.SetItemsProcessed(state.iterations() * state.range(0));
  state.counters["support_vectors"] = double(G.numSupportVectors());
}
BENCHMARK(BM_SVRPredictBatch)->Arg(1000)->Unit(benchmark::kMillisecond);

/// Baseline: LIBSVM-style per-sample loop over support vectors (SVRModel::predict).
void BM_SVRPredictNaive(benchmark::State& state) {
  const auto& m = model();
  const RowMatrix Q = queries(int(state.range(0)));
  for (auto _ : state) {
    double s = 0;
    for (Eigen::Index i = 0; i < Q.rows(); ++i) s += m.predict(Q.row(i));
    benchmark::DoNotOptimize(s);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_SVRPredictNaive)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_SVRGradientBatch(benchmark::State& state) {
  const SVRGradient<double> G(model());
  const RowMatrix Q = queries(int(state.range(0)));
  RowMatrix grads;
  for (auto _ : state) {
    benchmark::DoNotOptimize(G.valuesAndGradients(Q, grads).sum());
    benchmark::DoNotOptimize(grads.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_SVRGradientBatch)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_SVRGradientSingle(benchmark::State& state) {
  const SVRGradient<double> G(model());
  const RowMatrix Q = queries(1);
  const Eigen::VectorXd c = Q.row(0).transpose();
  Eigen::VectorXd g;
  for (auto _ : state) {
    benchmark::DoNotOptimize(G.valueAndGradient(c, g));
    benchmark::DoNotOptimize(g.data());
  }
}
BENCHMARK(BM_SVRGradientSingle)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
