// morphage age's workload (issue 16): five target ages on a large face with 2048^2 maps (and the
// default 1024^2), on a SYNTHETIC model built here from a population with known effects
// (tests/support/aging_population.hpp) on the canonical face midpoint-subdivided 3 times
// (29k vertices) and 4 times (116k vertices); the 53k face lies between. No peer exists
// for the whole job; the stages are reported as counters (seconds per age).
#include <benchmark/benchmark.h>

#include <morphage/aging/age_progression.hpp>
#include <morphage/aging/aging_model_builder.hpp>

#include <map>

#include "support/aging_population.hpp"

namespace {

std::string benchAgingDir(const std::string& what, int subdivisions) {
  return std::string(MORPHAGE_BENCH_TMP_DIR) + "/bench_aging_" + what + "_" + std::to_string(subdivisions);
}

const morphage::AgingModel& benchAgingModel(int subdivisions) {
  static std::map<int, morphage::AgingModel> models;
  auto it = models.find(subdivisions);
  if (it != models.end()) return it->second;
  const std::string pop = morphage_test::writeAgingPopulation(std::string(MORPHAGE_BENCH_SOURCE_DIR) + "/tests/data/canonical_face.obj",
                                                              benchAgingDir("pop", subdivisions), 24, subdivisions, 256);
  const std::string dir = benchAgingDir("model", subdivisions);
  morphage::AgingModelBuildOptions o;
  o.colorResolution = 64;
  o.wrinkleResolution = 256;
  o.wrinkleSigmaS = 6;
  morphage::buildAgingModel(pop, dir, o);
  return models.emplace(subdivisions, morphage::AgingModel::load(dir)).first->second;
}

void BM_AgeProgression_FiveAges(benchmark::State& state) {
  const int subdivisions = int(state.range(0)), size = int(state.range(1));
  const morphage::AgingModel& model = benchAgingModel(subdivisions);
  const auto face = morphage::readOBJ<double>(benchAgingDir("pop", subdivisions) + "/meshes/p003.obj");
  morphage::AgeProgressionOptions opt;
  opt.mapSize = size;
  opt.renderSize = 1024;
  const morphage::AgeProgression job(model, opt);
  std::map<std::string, double> stages;
  for (auto _ : state) {
    const auto r = job.run(face, nullptr, 30.0, {40, 50, 60, 70, 80});
    for (const auto& f : r.frames)
      for (const auto& kv : f.stageSeconds) stages[kv.first] += kv.second;
    benchmark::DoNotOptimize(r.frames.back().render.data());
  }
  state.counters["vertices"] = double(face.vertices.rows());
  for (const auto& kv : stages) state.counters[kv.first + "_s_per_age"] = kv.second / (5.0 * double(state.iterations()));
}
BENCHMARK(BM_AgeProgression_FiveAges)->Args({3, 1024})->Args({3, 2048})->Args({4, 2048})->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
