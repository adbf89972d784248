// I/O benchmarks. The workload of issue #2: read a ~500k-vertex / 1M-triangle OBJ (with
// texture coordinates, as face meshes have) with morphage and with tinyobjloader, in the same
// binary and on the same file, generated once into a temporary file.
#include <filesystem>
#include <benchmark/benchmark.h>

#include <morphage/io/mesh_io.hpp>

#include <cstdio>
#include <cmath>
#include <unistd.h>
#include <string>

#ifdef MORPHAGE_HAVE_TINYOBJLOADER
#include <tiny_obj_loader.h>
#endif

namespace {

constexpr int kGrid = 708;  // 708^2 = 501,264 vertices, 2 * 707^2 = 999,698 triangles

/// A wavy grid written the way exporters write OBJ (6 decimals, v/vt corners).
const std::string& objPath() {
  static const std::string path = [] {
    const std::string p = std::filesystem::temp_directory_path().string() + "/morphage_bench_io_" + std::to_string(::getpid()) + ".obj";
    std::string s;
    s.reserve(std::size_t(kGrid) * kGrid * 80);
    char buf[128];
    for (int y = 0; y < kGrid; ++y)
      for (int x = 0; x < kGrid; ++x) {
        const double u = double(x) / (kGrid - 1), v = double(y) / (kGrid - 1);
        const int n = std::snprintf(buf, sizeof buf, "v %.6f %.6f %.6f\n", u * 2 - 1, v * 2 - 1,
                                    0.1 * std::sin(9 * u) * std::cos(7 * v));
        s.append(buf, std::size_t(n));
      }
    for (int y = 0; y < kGrid; ++y)
      for (int x = 0; x < kGrid; ++x) {
        const int n = std::snprintf(buf, sizeof buf, "vt %.6f %.6f\n", double(x) / (kGrid - 1), double(y) / (kGrid - 1));
        s.append(buf, std::size_t(n));
      }
    for (int y = 0; y + 1 < kGrid; ++y)
      for (int x = 0; x + 1 < kGrid; ++x) {
        const int a = y * kGrid + x + 1, b = a + 1, c = a + kGrid, d = c + 1;
        const int n = std::snprintf(buf, sizeof buf, "f %d/%d %d/%d %d/%d\nf %d/%d %d/%d %d/%d\n", a, a, b, b, d, d,
                                    a, a, d, d, c, c);
        s.append(buf, std::size_t(n));
      }
    std::FILE* f = std::fopen(p.c_str(), "wb");
    if (!f || std::fwrite(s.data(), 1, s.size(), f) != s.size()) std::abort();
    std::fclose(f);
    return p;
  }();
  // Registered after `path` exists, so it runs before `path` is destroyed.
  static const bool cleanup = (std::atexit([] { std::remove(objPath().c_str()); }), true);
  (void)cleanup;
  return path;
}

void BM_ReadOBJ_morphage(benchmark::State& state) {
  const std::string& p = objPath();
  for (auto _ : state) {
    auto m = morphage::readOBJ<double>(p);
    benchmark::DoNotOptimize(m.vertices.data());
    if (m.numFaces() != std::size_t(2) * (kGrid - 1) * (kGrid - 1)) state.SkipWithError("wrong triangle count");
  }
  state.counters["triangles"] = double(2) * (kGrid - 1) * (kGrid - 1);
}
BENCHMARK(BM_ReadOBJ_morphage)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_ReadOBJ_morphage_float(benchmark::State& state) {
  const std::string& p = objPath();
  for (auto _ : state) {
    auto m = morphage::readOBJ<float>(p);
    benchmark::DoNotOptimize(m.vertices.data());
  }
}
BENCHMARK(BM_ReadOBJ_morphage_float)->Unit(benchmark::kMillisecond)->MinTime(2.0);

#ifdef MORPHAGE_HAVE_TINYOBJLOADER
void BM_ReadOBJ_tinyobjloader(benchmark::State& state) {
  const std::string& p = objPath();
  for (auto _ : state) {
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warn, err;
    const bool ok = tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, p.c_str(), nullptr, true);
    benchmark::DoNotOptimize(attrib.vertices.data());
    if (!ok || shapes.empty() || shapes[0].mesh.num_face_vertices.size() != std::size_t(2) * (kGrid - 1) * (kGrid - 1))
      state.SkipWithError("tinyobjloader failed");
  }
}
BENCHMARK(BM_ReadOBJ_tinyobjloader)->Unit(benchmark::kMillisecond)->MinTime(2.0);
#endif

void BM_WriteOBJ_morphage(benchmark::State& state) {
  const auto m = morphage::readOBJ<double>(objPath());
  for (auto _ : state) {
    std::string s = morphage::encodeOBJ(m);
    benchmark::DoNotOptimize(s.data());
  }
}
BENCHMARK(BM_WriteOBJ_morphage)->Unit(benchmark::kMillisecond);

void BM_ReadPLY_binary_morphage(benchmark::State& state) {
  const std::string ply = morphage::encodePLY(morphage::readOBJ<double>(objPath()));
  for (auto _ : state) {
    auto m = morphage::parsePLY<double>(ply, "bench.ply");
    benchmark::DoNotOptimize(m.vertices.data());
  }
}
BENCHMARK(BM_ReadPLY_binary_morphage)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
