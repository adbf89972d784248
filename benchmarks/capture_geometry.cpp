// Capture geometry workloads of issue 13: camera projection and rays for 1e6 points (OpenCV
// model with 5 distortion coefficients, Tsai model with kappa1; baseline: a distortion-free
// pinhole loop), LSCM of a ~50k-vertex disk-like patch, and a 2048^2 geometry map of a
// 53k-vertex mesh (baseline: the same triangles scanned over their bounding boxes on one thread
// without the row-band split).
#include <benchmark/benchmark.h>

#include <morphage/capture/camera_model.hpp>
#include <morphage/capture/geometry_map.hpp>
#include <morphage/core/random.hpp>
#include <morphage/geometry/parameterization.hpp>

#include <cmath>
#include <vector>

namespace {

using BenchPoints = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

morphage::CameraModel benchOpenCV() {
  morphage::OpenCVCameraParameters p;
  p.fx = 3000;
  p.fy = 3010;
  p.cx = 1751.5;
  p.cy = 1167.5;
  p.dist = {{-0.12, 0.05, 0.0008, -0.0005, 0.01}};
  p.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  p.t = Eigen::Vector3d(10, -5, 900);
  return morphage::CameraModel::opencv("cv", 3504, 2336, p);
}

morphage::CameraModel benchTsai() {
  morphage::TsaiCameraParameters p;
  p.rotation = Eigen::Vector3d(0.1, -0.3, 0.05);
  p.translation = Eigen::Vector3d(10, -5, 900);
  p.f = 25;
  p.kappa1 = 3e-4;
  p.sx = 1.01;
  p.dx = 0.0064;
  p.dy = 0.0064;
  p.Cx = 1752;
  p.Cy = 1168;
  return morphage::CameraModel::tsai("tsai", 3504, 2336, p);
}

const BenchPoints& benchPoints() {
  static const BenchPoints X = [] {
    morphage::Random rng(1);
    BenchPoints P(1000000, 3);
    for (Eigen::Index i = 0; i < P.rows(); ++i) P.row(i) << rng.uniform(-150, 150), rng.uniform(-150, 150), rng.uniform(-100, 100);
    return P;
  }();
  return X;
}

void BM_CameraProject_OpenCV_1e6(benchmark::State& st) {
  const auto cam = benchOpenCV();
  for (auto _ : st) benchmark::DoNotOptimize(cam.projectPoints(benchPoints()).data());
  st.SetItemsProcessed(st.iterations() * 1000000);
}
BENCHMARK(BM_CameraProject_OpenCV_1e6)->Unit(benchmark::kMillisecond);

void BM_CameraProject_Tsai_1e6(benchmark::State& st) {
  const auto cam = benchTsai();
  for (auto _ : st) benchmark::DoNotOptimize(cam.projectPoints(benchPoints()).data());
  st.SetItemsProcessed(st.iterations() * 1000000);
}
BENCHMARK(BM_CameraProject_Tsai_1e6)->Unit(benchmark::kMillisecond);

// Baseline: a distortion-free pinhole in a plain serial loop.
void BM_CameraProject_PinholeBaseline_1e6(benchmark::State& st) {
  const auto cam = benchOpenCV();
  const auto& p = cam.opencvParameters();
  const auto& X = benchPoints();
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv(X.rows(), 2);
  for (auto _ : st) {
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      const Eigen::Vector3d c = p.R * X.row(i).transpose() + p.t;
      uv(i, 0) = p.fx * c.x() / c.z() + p.cx;
      uv(i, 1) = p.fy * c.y() / c.z() + p.cy;
    }
    benchmark::DoNotOptimize(uv.data());
  }
  st.SetItemsProcessed(st.iterations() * 1000000);
}
BENCHMARK(BM_CameraProject_PinholeBaseline_1e6)->Unit(benchmark::kMillisecond);

const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>& benchPixels() {
  static const auto P = [] {
    morphage::Random rng(2);
    Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> U(1000000, 2);
    for (Eigen::Index i = 0; i < U.rows(); ++i) U.row(i) << rng.uniform(0, 3503), rng.uniform(0, 2335);
    return U;
  }();
  return P;
}

void BM_CameraRays_OpenCV_1e6(benchmark::State& st) {
  const auto cam = benchOpenCV();
  std::size_t bad = 0;
  for (auto _ : st) benchmark::DoNotOptimize(cam.rays(benchPixels(), &bad).data());
  st.counters["not_converged"] = double(bad);
  st.SetItemsProcessed(st.iterations() * 1000000);
}
BENCHMARK(BM_CameraRays_OpenCV_1e6)->Unit(benchmark::kMillisecond);

void BM_CameraRays_Tsai_1e6(benchmark::State& st) {
  const auto cam = benchTsai();
  for (auto _ : st) benchmark::DoNotOptimize(cam.rays(benchPixels()).data());
  st.SetItemsProcessed(st.iterations() * 1000000);
}
BENCHMARK(BM_CameraRays_Tsai_1e6)->Unit(benchmark::kMillisecond);

// A latitude-longitude cap of the unit sphere (polar angle < 70 degrees), CCW seen from outside,
// with UVs from the azimuthal projection (x, y) mapped into [0, 1]^2.
morphage::TriangleMesh<double> benchCap(int rings, int seg) {
  morphage::TriangleMesh<double> m;
  m.vertices.resize(1 + rings * seg, 3);
  m.uvs.resize(1 + rings * seg, 2);
  m.vertices.row(0) << 0, 0, 1;
  for (int r = 1; r <= rings; ++r)
    for (int s = 0; s < seg; ++s) {
      const double th = 1.22 * r / rings, ph = 2 * M_PI * s / seg;
      m.vertices.row(1 + (r - 1) * seg + s) << std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th);
    }
  for (Eigen::Index i = 0; i < m.vertices.rows(); ++i)
    m.uvs.row(i) << 0.5 + 0.5 * m.vertices(i, 0) / std::sin(1.22), 0.5 + 0.5 * m.vertices(i, 1) / std::sin(1.22);
  m.faces.resize(seg + 2 * (rings - 1) * seg, 3);
  Eigen::Index k = 0;
  for (int s = 0; s < seg; ++s) m.faces.row(k++) << 0, 1 + s, 1 + (s + 1) % seg;
  for (int r = 1; r < rings; ++r)
    for (int s = 0; s < seg; ++s) {
      const int a = 1 + (r - 1) * seg + s, b = 1 + (r - 1) * seg + (s + 1) % seg, c = 1 + r * seg + s,
                d = 1 + r * seg + (s + 1) % seg;
      m.faces.row(k++) << a, c, d;
      m.faces.row(k++) << a, d, b;
    }
  return m;
}

void BM_LSCM_50k(benchmark::State& st) {
  const auto m = benchCap(156, 320);  // 49,921 vertices
  for (auto _ : st) {
    const auto r = morphage::lscmParameterization(m.vertices, m.faces);
    benchmark::DoNotOptimize(r.uv.data());
    st.counters["mean_conformal"] = r.distortion.meanConformal;
    st.counters["flipped"] = double(r.distortion.flipped);
  }
  st.counters["vertices"] = double(m.vertices.rows());
}
BENCHMARK(BM_LSCM_50k)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_GeometryMap_2048_53k(benchmark::State& st) {
  const auto m = benchCap(166, 320);  // 53,121 vertices
  for (auto _ : st) {
    const auto g = morphage::computeGeometryMap<float>(m, 2048, 2048);
    benchmark::DoNotOptimize(g.positions.data());
    st.counters["covered"] = double(g.coveredTexels);
  }
  st.counters["vertices"] = double(m.vertices.rows());
}
BENCHMARK(BM_GeometryMap_2048_53k)->Unit(benchmark::kMillisecond);

// Baseline: one thread, every triangle scanned over its whole bounding box, positions only.
void BM_GeometryMap_2048_53k_NaiveBaseline(benchmark::State& st) {
  const auto m = benchCap(166, 320);
  const int N = 2048;
  for (auto _ : st) {
    std::vector<float> pos(std::size_t(N) * N * 3, 0.f);
    for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
      Eigen::Vector2d p[3];
      for (int k = 0; k < 3; ++k) p[k] = morphage::uvToRaster(m.uvs(m.faces(f, k), 0), m.uvs(m.faces(f, k), 1), N, N);
      morphage::rasterizeTriangle(p[0], p[1], p[2], N, N, [&](int x, int y, double b0, double b1, double b2) {
        const Eigen::RowVector3d q = b0 * m.vertices.row(m.faces(f, 0)) + b1 * m.vertices.row(m.faces(f, 1)) +
                                     b2 * m.vertices.row(m.faces(f, 2));
        for (int c = 0; c < 3; ++c) pos[(std::size_t(y) * N + std::size_t(x)) * 3 + std::size_t(c)] = float(q(c));
      });
    }
    benchmark::DoNotOptimize(pos.data());
  }
}
BENCHMARK(BM_GeometryMap_2048_53k_NaiveBaseline)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
