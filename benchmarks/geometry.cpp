// Geometry benchmarks: BVH ray casting against brute force on a ~100k-triangle mesh, BVH build,
// vertex normals, surface sampling and the small rasterizer. Items = rays / vertices / samples /
// pixels, so the BVH-vs-brute-force ratio reads off items_per_second of one run.
#include <benchmark/benchmark.h>

#include <morphage/geometry/bounding_box.hpp>
#include <morphage/geometry/bvh.hpp>
#include <morphage/geometry/normals.hpp>
#include <morphage/geometry/surface_sampling.hpp>
#include <morphage/render/rasterizer.hpp>

#include "geometry/shapes.hpp"

namespace {

// 400 x 125 torus grid: 50,000 vertices, 100,000 triangles.
const morphage::TriangleMesh<double>& bigMesh() {
  static const auto m = morphage_test::torus<double>(400, 125, 1.0, 0.35);
  return m;
}

std::vector<morphage::Ray<double>> rays(std::size_t n) {
  morphage::Random r(42);
  std::vector<morphage::Ray<double>> out(n);
  for (auto& ray : out) {
    ray.origin = Eigen::Vector3d(r.uniform(-2, 2), r.uniform(-2, 2), r.uniform(-1, 1)) * 1.5;
    const Eigen::Vector3d target(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-0.3, 0.3));
    ray.direction = (target - ray.origin).normalized();
  }
  return out;
}

void BM_BVHBuild(benchmark::State& st) {
  for (auto _ : st) {
    morphage::BVH<double> bvh(bigMesh());
    benchmark::DoNotOptimize(bvh.numNodes());
  }
  st.SetItemsProcessed(st.iterations() * std::int64_t(bigMesh().numFaces()));
}
BENCHMARK(BM_BVHBuild)->Unit(benchmark::kMillisecond);

void BM_RayClosestHit_BVH(benchmark::State& st) {
  const morphage::BVH<double> bvh(bigMesh());
  const auto rs = rays(4096);
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(bvh.intersect(rs[i++ % rs.size()]));
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_RayClosestHit_BVH);

void BM_RayClosestHit_BruteForce(benchmark::State& st) {
  const morphage::BVH<double> bvh(bigMesh());
  const auto rs = rays(64);
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(bvh.intersectBruteForce(rs[i++ % rs.size()]));
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_RayClosestHit_BruteForce)->Unit(benchmark::kMillisecond);

void BM_RayAnyHit_BVH(benchmark::State& st) {
  const morphage::BVH<double> bvh(bigMesh());
  const auto rs = rays(4096);
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(bvh.occluded(rs[i++ % rs.size()]));
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_RayAnyHit_BVH);

void BM_RayBatch_BVH_Parallel(benchmark::State& st) {
  const morphage::BVH<double> bvh(bigMesh());
  const auto rs = rays(65536);
  for (auto _ : st) benchmark::DoNotOptimize(bvh.intersect(rs));
  st.SetItemsProcessed(st.iterations() * std::int64_t(rs.size()));
}
BENCHMARK(BM_RayBatch_BVH_Parallel)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_VertexNormals(benchmark::State& st) {
  const auto w = static_cast<morphage::NormalWeighting>(st.range(0));
  for (auto _ : st) benchmark::DoNotOptimize(morphage::vertexNormals(bigMesh(), w));
  st.SetItemsProcessed(st.iterations() * std::int64_t(bigMesh().numVertices()));
  st.SetLabel(w == morphage::NormalWeighting::Angle ? "angle" : w == morphage::NormalWeighting::Area ? "area" : "uniform");
}
BENCHMARK(BM_VertexNormals)->Arg(int(morphage::NormalWeighting::Area))->Arg(int(morphage::NormalWeighting::Angle))
    ->Unit(benchmark::kMillisecond);

void BM_SurfaceSampling(benchmark::State& st) {
  const std::size_t n = std::size_t(st.range(0));
  for (auto _ : st) benchmark::DoNotOptimize(morphage::sampleSurface(bigMesh(), n, std::uint64_t(7)));
  st.SetItemsProcessed(st.iterations() * std::int64_t(n));
}
BENCHMARK(BM_SurfaceSampling)->Arg(100000)->Unit(benchmark::kMillisecond);

void BM_Rasterize512(benchmark::State& st) {
  morphage::Camera cam;
  cam.width = cam.height = 512;
  cam = cam.fitToBox(morphage::boundingBox(bigMesh()), Eigen::Vector3d(-0.3, -0.6, -1.0));
  morphage::RenderOptions o;
  o.supersampling = int(st.range(0));
  const morphage::Rasterizer r(cam, o);
  for (auto _ : st) benchmark::DoNotOptimize(r.render(bigMesh()));
  st.SetItemsProcessed(st.iterations() * 512 * 512);
}
BENCHMARK(BM_Rasterize512)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
