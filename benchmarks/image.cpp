// Image module workloads (issue 14):
//  - image quilting (Efros and Freeman 2001) of a 2048 x 2048 RGB output from a 256 x 256 input,
//    32 px patches, 8 px overlap, tolerance 0.1: exhaustive exact search (searchLevels 0) and the
//    coarse-to-fine search on the input downsampled 2x, 4x, 8x (searchLevels 1, 2, 3; 16 best
//    coarse candidates refined at full resolution);
//  - shading ratio and detail transfer of a 1024 x 1024 RGB image, sigma 8.
// The input is the fetched build/data/images/brick.png (2x box-downsampled) when present,
// otherwise a synthetic brick-like pattern with noise (so the benchmark always runs).
#include <benchmark/benchmark.h>

#include <morphage/core/random.hpp>
#include <morphage/image/detail_transfer.hpp>
#include <morphage/image/image_quilting.hpp>
#include <morphage/io/image_io.hpp>

#include <cmath>
#include <fstream>
#include <string>

using namespace morphage;

namespace {

Image<float> benchQuiltInput() {
  Image<float> out(256, 256, 3);
#ifdef MORPHAGE_FETCHED_DATA_DIR
  const std::string path = std::string(MORPHAGE_FETCHED_DATA_DIR) + "/images/brick.png";
#else
  const std::string path = "build/data/images/brick.png";
#endif
  if (std::ifstream(path).good()) {
    const Image<std::uint8_t> im = readImage(path, 3);
    if (im.width() >= 512 && im.height() >= 512) {
      for (std::size_t y = 0; y < 256; ++y)
        for (std::size_t x = 0; x < 256; ++x)
          for (std::size_t c = 0; c < 3; ++c)
            out(x, y, c) = float(im(2 * x, 2 * y, c) + im(2 * x + 1, 2 * y, c) + im(2 * x, 2 * y + 1, c) +
                                 im(2 * x + 1, 2 * y + 1, c)) / 1020.0f;
      return out;
    }
  }
  Random rng(1);
  for (std::size_t y = 0; y < 256; ++y)
    for (std::size_t x = 0; x < 256; ++x) {
      const bool mortar = (y % 32) < 3 || ((x + ((y / 32) % 2) * 24) % 48) < 3;
      for (std::size_t c = 0; c < 3; ++c) out(x, y, c) = float((mortar ? 0.8 : 0.4 + 0.1 * c) + 0.05 * rng.normal());
    }
  return out;
}

void BM_ImageQuilting2048(benchmark::State& state) {
  const Image<float> in = benchQuiltInput();
  ImageQuiltingOptions o;
  o.patchSize = 32;
  o.overlap = 8;
  o.tolerance = 0.1;
  o.seed = 1;
  o.searchLevels = std::size_t(state.range(0));
  for (auto _ : state) {
    auto q = imageQuilting(in, 2048, 2048, o);
    benchmark::DoNotOptimize(q.data());
  }
  state.counters["patches"] = double(((2048 - 8 + 23) / 24) * ((2048 - 8 + 23) / 24));
}
BENCHMARK(BM_ImageQuilting2048)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

void BM_DetailTransfer1024(benchmark::State& state) {
  Random rng(2);
  Image<float> a(1024, 1024, 3), b(1024, 1024, 3);
  for (float& v : a.pixels()) v = float(0.5 + 0.2 * rng.uniform());
  for (float& v : b.pixels()) v = float(0.3 + 0.4 * rng.uniform());
  for (auto _ : state) {
    auto t = detailTransfer(a, b, 8.0);
    benchmark::DoNotOptimize(t.data());
  }
}
BENCHMARK(BM_DetailTransfer1024)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
