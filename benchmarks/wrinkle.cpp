// Wrinkle module workloads (issue 6):
//  - the Parzen occurrence map from 2,691 curves x 50 points on 512 x 512 x 36 (fast path),
//    beside the exact formula on a coarser 128 x 128 x 36 grid (and the fast path there);
//  - multilevel B-spline approximation of 100,000 points to 512 x 512 with 8 levels, beside
//    ITK's BSplineScatteredDataPointSetToImageFilter with the same control lattice (when ITK
//    is found), with the RMS error against the true smooth function as a counter;
//  - sampling one 60-wrinkle constellation;
//  - wrinkle detection (issue 14, thesis 5.8) in a 1024 x 1024 face of SyntheticWrinklePopulation:
//    the response at the default 4 scales x 36 angles times the occurrence prior (trained on the
//    population's 40 faces), then tracing and fitting. No peer: OpenCV has no steerable
//    line detector with a prior.
// The curves are SYNTHETIC (morphage::SyntheticCurveGenerator), as no labeled set exists.
#include <benchmark/benchmark.h>

#include <morphage/core/random.hpp>
#include <morphage/wrinkle/bspline_scattered_approx.hpp>
#include <morphage/wrinkle/parzen_map3d.hpp>
#include <morphage/wrinkle/rejection_wrinkle_sampler.hpp>
#include <morphage/synth/synthetic_curves.hpp>
#include <morphage/synth/synthetic_wrinkle_population.hpp>
#include <morphage/wrinkle/wrinkle_detector.hpp>
#include <morphage/wrinkle/wrinkle_model.hpp>

#include <cmath>

#if defined(MORPHAGE_BENCH_HAVE_ITK)
#include <itkBSplineScatteredDataPointSetToImageFilter.h>
#include <itkImage.h>
#include <itkPointSet.h>
#include <itkVector.h>
#endif

using namespace morphage;
using Map = ParzenMap3D<float>;

namespace {

const std::vector<Map::Sample>& parzenSamples() {
  static const std::vector<Map::Sample> s = [] {
    const SyntheticCurveGenerator gen;
    LabeledCurveSet set = gen.population(600, 20, 85, 2026);
    // exactly 2,691 curves, as in the thesis
    LabeledCurveSet cut;
    cut.width = set.width;
    cut.height = set.height;
    std::size_t n = 0;
    for (auto& f : set.faces) {
      LabeledFace g;
      g.age = f.age;
      for (auto& w : f.wrinkles)
        if (n < 2691) g.wrinkles.push_back(w), ++n;
      cut.faces.push_back(g);
    }
    return occurrenceSamples(cut, 50);
  }();
  return s;
}

void BM_ParzenFast_2691x50_512x512x36(benchmark::State& st) {
  const auto& s = parzenSamples();
  for (auto _ : st) {
    Map m = Map::build(s, 512, 512, 36, 10, 2);
    benchmark::DoNotOptimize(m.data().data());
  }
  st.counters["points"] = double(s.size());
  st.counters["threads"] = parallelThreads();
}
BENCHMARK(BM_ParzenFast_2691x50_512x512x36)->Unit(benchmark::kMillisecond)->UseRealTime();

// Coarser grid: 128 x 128 x 36 with positions scaled by 1/4 (sigma_s 2.5 pixels there).
std::vector<Map::Sample> coarseSamples() {
  std::vector<Map::Sample> c = parzenSamples();
  for (auto& x : c) x.u /= 4, x.v /= 4;
  return c;
}

void BM_ParzenExact_2691x50_128x128x36(benchmark::State& st) {
  const auto c = coarseSamples();
  for (auto _ : st) {
    Map m = Map::build(c, 128, 128, 36, 2.5, 2, Map::Method::Exact);
    benchmark::DoNotOptimize(m.data().data());
  }
}
BENCHMARK(BM_ParzenExact_2691x50_128x128x36)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

void BM_ParzenFast_2691x50_128x128x36(benchmark::State& st) {
  const auto c = coarseSamples();
  Map exact = Map::build(c, 128, 128, 36, 2.5, 2, Map::Method::Exact);
  double worst = 0;
  for (auto _ : st) {
    Map m = Map::build(c, 128, 128, 36, 2.5, 2);
    benchmark::DoNotOptimize(m.data().data());
    worst = 0;
    for (std::size_t k = 0; k < m.data().size(); ++k)
      worst = std::max(worst, std::abs(double(m.data()[k]) - double(exact.data()[k])));
  }
  st.counters["max_err_rel"] = worst / double(exact.maximum());
}
BENCHMARK(BM_ParzenFast_2691x50_128x128x36)->Unit(benchmark::kMillisecond)->UseRealTime();

// ---- B-spline: 100,000 points of a smooth function on [0, 512]^2, 8 levels ----------------
double truth(double x, double y) {
  return std::sin(x / 40.0) * std::cos(y / 55.0) + 0.5 * std::exp(-((x - 300) * (x - 300) + (y - 200) * (y - 200)) / 8000.0);
}

struct Scattered {
  Eigen::MatrixXd P, V;
};
const Scattered& scattered() {
  static const Scattered d = [] {
    Random rng(77);
    Scattered s;
    const int n = 100000;
    s.P.resize(n, 2);
    s.V.resize(n, 1);
    for (int i = 0; i < n; ++i) {
      s.P(i, 0) = 512 * rng.uniform();
      s.P(i, 1) = 512 * rng.uniform();
      s.V(i, 0) = truth(s.P(i, 0), s.P(i, 1));
    }
    s.P.row(0) << 512, 512;  // on the domain edge
    s.V(0, 0) = truth(512, 512);
    return s;
  }();
  return d;
}

// RMS against the truth on the 513 x 513 integer grid (ITK's output grid for domain [0, 512]).
double rmsOnIntegerGrid(const std::vector<double>& g) {
  double se = 0;
  for (int i = 0; i <= 512; ++i)
    for (int j = 0; j <= 512; ++j) {
      const double e = g[std::size_t(i) * 513 + std::size_t(j)] - truth(i, j);
      se += e * e;
    }
  return std::sqrt(se / (513.0 * 513.0));
}

// Same control lattice as ITK with SetNumberOfControlPoints(4) and 8 levels: 1 span at level
// 0, 128 spans (131 control points) at the last; fit plus evaluation on the 513 x 513 grid.
void BM_BSpline_100k_512x512_L8(benchmark::State& st) {
  const auto& d = scattered();
  double rms = 0;
  for (auto _ : st) {
    BSplineScatteredApprox<2, 1, double> b({0, 0}, {512, 512}, {1, 1}, 8);
    b.fit(d.P, d.V);
    const auto g = b.evaluateGrid({513, 513}, {0, 0}, {1, 1});
    benchmark::DoNotOptimize(g.data());
    st.PauseTiming();
    rms = rmsOnIntegerGrid(g);
    st.ResumeTiming();
  }
  st.counters["rms_error"] = rms;
}
BENCHMARK(BM_BSpline_100k_512x512_L8)->Unit(benchmark::kMillisecond)->UseRealTime();

// The map the CLI writes: 512 x 512 pixel centres.
void BM_BSpline_100k_512x512_L8_pixelCentres(benchmark::State& st) {
  const auto& d = scattered();
  for (auto _ : st) {
    BSplineScatteredApprox<2, 1, double> b({0, 0}, {512, 512}, {1, 1}, 8);
    b.fit(d.P, d.V);
    const auto g = b.evaluateGrid({512, 512}, {0.5, 0.5}, {1, 1});
    benchmark::DoNotOptimize(g.data());
  }
}
BENCHMARK(BM_BSpline_100k_512x512_L8_pixelCentres)->Unit(benchmark::kMillisecond)->UseRealTime();

#if defined(MORPHAGE_BENCH_HAVE_ITK)
void BM_ITK_BSplineScatteredData_100k_512x512_L8(benchmark::State& st) {
  const auto& d = scattered();
  using Value = itk::Vector<double, 1>;
  using PointSet = itk::PointSet<Value, 2>;
  using Image = itk::Image<Value, 2>;
  using Filter = itk::BSplineScatteredDataPointSetToImageFilter<PointSet, Image>;
  auto ps = PointSet::New();
  for (Eigen::Index i = 0; i < d.P.rows(); ++i) {
    PointSet::PointType p;
    p[0] = d.P(i, 0);
    p[1] = d.P(i, 1);
    ps->SetPoint(i, p);
    Value v;
    v[0] = d.V(i, 0);
    ps->SetPointData(i, v);
  }
  double rms = 0;
  for (auto _ : st) {
    auto f = Filter::New();
    Image::SpacingType spacing;
    spacing.Fill(1.0);
    Image::PointType origin;
    origin.Fill(0.0);
    Image::SizeType size;
    size.Fill(513);  // parametric domain [0, 512]
    f->SetSpacing(spacing);
    f->SetOrigin(origin);
    f->SetSize(size);
    f->SetSplineOrder(3);
    Filter::ArrayType ncps;
    ncps.Fill(4);
    f->SetNumberOfControlPoints(ncps);
    f->SetNumberOfLevels(8);
    f->SetGenerateOutputImage(true);
    f->SetInput(ps);
    f->Update();
    st.PauseTiming();
    const Image* out = f->GetOutput();
    std::vector<double> g(513 * 513);
    for (int i = 0; i <= 512; ++i)
      for (int j = 0; j <= 512; ++j) {
        Image::IndexType idx;
        idx[0] = i;
        idx[1] = j;
        g[std::size_t(i) * 513 + std::size_t(j)] = out->GetPixel(idx)[0];
      }
    rms = rmsOnIntegerGrid(g);
    st.ResumeTiming();
  }
  st.counters["rms_error"] = rms;
}
BENCHMARK(BM_ITK_BSplineScatteredData_100k_512x512_L8)->Unit(benchmark::kMillisecond)->UseRealTime();
#endif

// ---- sampling one 60-wrinkle constellation -------------------------------------------------
const WrinkleModel& model() {
  static const WrinkleModel m = [] {
    SyntheticCurveGenerator::Options o;
    o.countScale = 0.0045;  // older, denser faces so 60 wrinkles fit
    const auto set = SyntheticCurveGenerator(o).population(520, 20, 85, 5);
    return WrinkleModel::train(set);
  }();
  return m;
}

void BM_SampleConstellation_60(benchmark::State& st) {
  const auto& m = model();
  RejectionWrinkleSampler::Options opt;
  opt.separation = 0.6;
  const RejectionWrinkleSampler s(m.occurrence, m.maps, m.count, opt);
  std::uint64_t seed = 0;
  RejectionWrinkleSampler::Report rep;
  for (auto _ : st) {
    const auto r = s.sampleCount(60, 80, seed++);
    rep = r.report;
    benchmark::DoNotOptimize(r.wrinkles.data());
  }
  st.counters["accepted"] = rep.accepted;
  st.counters["attempts"] = double(rep.attempts);
}
BENCHMARK(BM_SampleConstellation_60)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_WrinkleDetect_1024_prior(benchmark::State& st) {
  static const int S = 1024;
  SyntheticWrinklePopulationOptions po;
  po.size = S;
  static const SyntheticWrinklePopulation pop(po);
  static const LabeledCurveSet set = pop.curves(40, 3);
  static const WrinkleModel model = [] {
    WrinkleModel::Options mo;
    mo.sigmaS = 20;
    return WrinkleModel::train(set, mo);
  }();
  static const Image<float> lum = [] {
    std::size_t fi = 0;
    while (set.faces[fi].wrinkles.size() < 6) ++fi;
    const auto f = pop.face(set.faces[fi], fi, 3);
    Image<float> g(S, S, 1);
    for (std::size_t k = 0; k < g.size(); ++k)
      g.data()[k] = 0.2126f * f.texture.data()[3 * k] + 0.7152f * f.texture.data()[3 * k + 1] + 0.0722f * f.texture.data()[3 * k + 2];
    return g;
  }();
  const WrinkleDetector det;
  std::size_t found = 0;
  for (auto _ : st) {
    const auto w = det.detect(ImageView<const float>(lum.view()), &model.occurrence);
    found = w.size();
    benchmark::DoNotOptimize(w.data());
  }
  st.counters["wrinkles_found"] = double(found);
  st.counters["scales"] = double(det.scales().size());
  st.counters["angles"] = model.occurrence.angles();
}
BENCHMARK(BM_WrinkleDetect_1024_prior)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
