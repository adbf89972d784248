// Benchmarks of the fitting module (issue 4): one attribute fit with four SVRs of about 500
// support vectors each over 199 coefficients (age changed by +20, the other three kept), with the
// default Gauss-Newton + L-BFGS scheme and with L-BFGS alone as the baseline. Synthetic data:
// coefficients ~ N(0, I), four smooth nonlinear attributes plus noise.
#include <benchmark/benchmark.h>

#include <morphage/core/random.hpp>
#include <morphage/fitting/attribute_fitter.hpp>
#include <morphage/learn/nu_svr.hpp>

namespace {

using namespace morphage;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Setup {
  RowMatrix X;
  std::vector<SVRModel<double>> svr;
};

const Setup& setup() {
  static const Setup s = [] {
    Setup r;
    const int n = 773, k = 199;
    Random rng(23);
    r.X.resize(n, k);
    for (Eigen::Index i = 0; i < r.X.size(); ++i) r.X.data()[i] = rng.normal();
    for (int a = 0; a < 4; ++a) {
      Eigen::VectorXd y(n);
      for (int i = 0; i < n; ++i) {
        const auto x = r.X.row(i);
        y[i] = a == 0   ? 45 + 12 * std::tanh(0.6 * x(0) + 0.3 * x(1)) + 3 * x(2) * x(3) / (1 + x(2) * x(2))
               : a == 1 ? 70 + 10 * x(1) + 4 * std::sin(x(4))
               : a == 2 ? 170 + 8 * x(2) - 3 * x(0) * x(0)
                        : std::tanh(2 * x(5) + x(0));
        y[i] += 0.3 * rng.normal() * (a == 3 ? 0.1 : 1.0);
      }
      NuSVRParams p;
      p.nu = 0.55;  // about 500 support vectors each
      p.C = a == 3 ? 0.3 : 3.0;
      p.gamma = 0.5 / k;
      r.svr.push_back(trainNuSVR(r.X, y, p));
    }
    return r;
  }();
  return s;
}

void runFit(benchmark::State& state, int gaussNewton) {
  const Setup& s = setup();
  const char* names[4] = {"age", "weight", "height", "sex"};
  AttributeFitter fit(199);
  double svs = 0;
  for (int a = 0; a < 4; ++a) {
    fit.addAttribute(names[a], s.svr[std::size_t(a)]);
    svs += double(s.svr[std::size_t(a)].numSupportVectors());
  }
  const Eigen::VectorXd a0 = s.X.row(0).transpose();
  const auto before = fit.predict(a0);
  fit.setTarget("age", before.at("age") + 20);
  fit.keep("weight");
  fit.keep("height");
  fit.keep("sex");
  fit.setGaussNewtonIterations(gaussNewton);
  AttributeFitResult res;
  for (auto _ : state) {
    res = fit.fit(a0);
    benchmark::DoNotOptimize(res.alpha.data());
  }
  state.counters["mean_support_vectors"] = svs / 4;
  state.counters["evaluations"] = res.report.evaluations;
  state.counters["energy"] = res.report.energy;
  state.counters["age_error"] = res.attributes.at("age") - (before.at("age") + 20);
  state.counters["converged"] = res.report.converged;
}

void BM_AttributeFit_4SVR_199(benchmark::State& state) { runFit(state, 30); }
BENCHMARK(BM_AttributeFit_4SVR_199)->Unit(benchmark::kMillisecond);

void BM_AttributeFit_4SVR_199_LBFGSOnly(benchmark::State& state) { runFit(state, 0); }
BENCHMARK(BM_AttributeFit_4SVR_199_LBFGSOnly)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
