// Capture workloads of issue 13 (photometric stereo, surface refinement, texture extraction):
//  - texture-space photometric stereo on 2048^2 with 4 lights x 3 cameras (specularity
//    reduction, normals, low-pass correction, albedo), and its peer: numpy's batched least
//    squares on the same maps (minimum over cameras, lit test, light vectors, stacked 3 x 3 normal
//    equations solved by np.linalg.solve, normalisation), run in a python subprocess that times
//    its own computation (loading excluded) and reports it as this benchmark's manual time;
//  - 40 iterations of Algorithm 2 on a 2048^2 geometry map (one channel, and three);
//  - texture extraction of a 2048^2 texture from three 3504 x 2336 photos onto a 53k-vertex mesh.
// The ratio numpy / morphage is printed as the counter "x_numpy" of the peer benchmark.
#include <benchmark/benchmark.h>

#include <morphage/capture/photometric_stereo.hpp>
#include <morphage/capture/surface_refinement.hpp>
#include <morphage/capture/texture_extraction.hpp>
#include <morphage/io/npy.hpp>

#include <malloc.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#ifndef MORPHAGE_PYTHON
#define MORPHAGE_PYTHON "/usr/bin/python3"
#endif

namespace {

constexpr double benchPi = 3.14159265358979323846;

// MORPHAGE_BENCH_WARM_HEAP=1: keep freed memory in the heap (no mmap for big blocks, no trim),
// so repeated runs reuse pages already faulted in. On virtual machines where a first-touch page
// fault is expensive (measured 13 s per GB on the development VM) this separates the cost of
// the computation from the cost of fresh memory; the default (cold) run pays both.
const bool benchWarmHeap = [] {
  const char* e = std::getenv("MORPHAGE_BENCH_WARM_HEAP");
  if (!e || std::string(e) != "1") return false;
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, -1);
  return true;
}();

struct BenchPsScene {
  std::size_t N = 2048;
  morphage::Image<float> P, Nv;                    // geometry map, vertex normals
  std::vector<morphage::Image<float>> maps;        // 4 lights x 3 cameras, 3 channels
  std::vector<Eigen::Vector3d> lights;
};

const BenchPsScene& benchPsScene() {
  static std::unique_ptr<BenchPsScene> s;
  if (s) return *s;
  s = std::make_unique<BenchPsScene>();
  const std::size_t N = s->N;
  s->P = morphage::Image<float>(N, N, 3);
  s->Nv = morphage::Image<float>(N, N, 3);
  s->lights = {{-1.2, -1.1, 1.2}, {2.2, -0.9, 1.3}, {2.0, 2.1, 1.4}, {-1.0, 2.2, 1.1}};
  const Eigen::Vector3d cams[3] = {Eigen::Vector3d(-0.7, 0.1, 1).normalized(), Eigen::Vector3d(0, -0.1, 1).normalized(),
                                   Eigen::Vector3d(0.7, 0.1, 1).normalized()};
  for (int k = 0; k < 12; ++k) s->maps.emplace_back(N, N, 3, 0.f);
  morphage::parallel_for<std::size_t>(0, N, [&](std::size_t y) {
    for (std::size_t x = 0; x < N; ++x) {
      const double u = (x + 0.5) / N, v = 1 - (y + 0.5) / N, du = u - 0.5, dv = v - 0.5;
      const double g = 0.18 * std::exp(-(du * du + dv * dv) / 0.08);
      const double r = 0.002 * std::sin(2 * benchPi * 40 * u) * std::sin(2 * benchPi * 31 * v);
      const double hu = g * (-du / 0.04) + 0.002 * 2 * benchPi * 40 * std::cos(2 * benchPi * 40 * u) * std::sin(2 * benchPi * 31 * v);
      const double hv = g * (-dv / 0.04) + 0.002 * 2 * benchPi * 31 * std::sin(2 * benchPi * 40 * u) * std::cos(2 * benchPi * 31 * v);
      const Eigen::Vector3d p(u, v, g + r), n = Eigen::Vector3d(-hu, -hv, 1).normalized();
      const Eigen::Vector3d nb = Eigen::Vector3d(-g * (-du / 0.04), -g * (-dv / 0.04), 1).normalized();
      for (int q = 0; q < 3; ++q) s->P(x, y, std::size_t(q)) = float(p[q]), s->Nv(x, y, std::size_t(q)) = float(nb[q]);
      for (int j = 0; j < 4; ++j) {
        const Eigen::Vector3d l = (s->lights[std::size_t(j)] - p).normalized();
        const double ln = l.dot(n);
        if (ln <= 0) continue;
        const Eigen::Vector3d refl = 2 * ln * n - l;
        for (int k = 0; k < 3; ++k) {
          const double spec = 0.4 * std::pow(std::max(0.0, refl.dot(cams[k])), 30);
          const double a[3] = {0.7, 0.5, 0.35};
          for (int c = 0; c < 3; ++c) s->maps[std::size_t(j * 3 + k)](x, y, std::size_t(c)) = float(a[c] * ln + spec);
        }
      }
    }
  });
  return *s;
}

void BM_PhotometricStereo_2048_4Lx3C(benchmark::State& state) {
  const BenchPsScene& s = benchPsScene();
  morphage::PhotometricStereoOptions o;
  o.shadowThreshold = 1e-3;
  morphage::PhotometricStereo<morphage::Image<float>> ps(o);
  ps.setGeometryMap(morphage::ImageView<const float>(s.P.view()));
  ps.setVertexNormals(morphage::ImageView<const float>(s.Nv.view()));
  for (std::size_t j = 0; j < 4; ++j) {
    ps.addLight(morphage::PhotometricLight::point(s.lights[j]));
    for (std::size_t k = 0; k < 3; ++k) ps.addRadianceMap(j, k, s.maps[j * 3 + k]);
  }
  for (auto _ : state) {
    auto r = ps.compute();
    benchmark::DoNotOptimize(r.normals.data());
  }
  state.counters["threads"] = morphage::parallelThreads();
  state.counters["warm_heap"] = benchWarmHeap;
}
BENCHMARK(BM_PhotometricStereo_2048_4Lx3C)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

double benchMorphagePsSeconds() {
  const BenchPsScene& s = benchPsScene();
  morphage::PhotometricStereoOptions o;
  o.shadowThreshold = 1e-3;
  morphage::PhotometricStereo<morphage::Image<float>> ps(o);
  ps.setGeometryMap(morphage::ImageView<const float>(s.P.view()));
  ps.setVertexNormals(morphage::ImageView<const float>(s.Nv.view()));
  for (std::size_t j = 0; j < 4; ++j) {
    ps.addLight(morphage::PhotometricLight::point(s.lights[j]));
    for (std::size_t k = 0; k < 3; ++k) ps.addRadianceMap(j, k, s.maps[j * 3 + k]);
  }
  double best = 1e9;
  for (int i = 0; i < 2; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    auto r = ps.compute();
    benchmark::DoNotOptimize(r.normals.data());
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

// numpy peer: the same maps, the same steps (minus the low-pass correction and albedo, which
// numpy would add on top), its own timing of the computation
void BM_PhotometricStereo_2048_4Lx3C_NumpyBatchedLstsq(benchmark::State& state) {
  const BenchPsScene& s = benchPsScene();
  const std::string dir = std::filesystem::temp_directory_path().string() + "/morphage_bench_ps_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::size_t N = s.N;
  {
    std::vector<float> all(12 * N * N * 3);
    for (std::size_t k = 0; k < 12; ++k) std::copy(s.maps[k].pixels().begin(), s.maps[k].pixels().end(), all.begin() + std::ptrdiff_t(k * N * N * 3));
    morphage::writeNpy(dir + "/maps.npy", all.data(), {4, 3, N, N, 3});
  }
  morphage::writeNpy(dir + "/pos.npy", s.P.data(), {N, N, 3});
  std::vector<double> L;
  for (const auto& l : s.lights) L.insert(L.end(), {l.x(), l.y(), l.z()});
  morphage::writeNpy(dir + "/lights.npy", L.data(), {4, 3});
  const std::string py = dir + "/peer.py";
  {
    std::FILE* f = std::fopen(py.c_str(), "w");
    std::fputs("import numpy as np, sys, time\n"
               "d=sys.argv[1]; M=np.load(d+'/maps.npy'); P=np.load(d+'/pos.npy').astype(np.float64); Lp=np.load(d+'/lights.npy')\n"
               "def run():\n"
               "  g=M.min(axis=1)\n"                                   // specularity reduction: 4,N,N,3
               "  lit=(g.mean(-1)>1e-3)&(g.min(-1)>0)\n"
               "  l=Lp[:,None,None,:]-P[None]; l/=np.linalg.norm(l,axis=-1,keepdims=True)\n"
               "  A=np.where(lit[...,None],l,0).transpose(1,2,0,3)\n"  // N,N,4,3
               "  b=np.where(lit[...,None],g,0).transpose(1,2,0,3)\n"  // N,N,4,C
               "  ok=lit.sum(0)>=3\n"
               "  Ao=A[ok]; bo=b[ok]\n"
               "  sol=np.linalg.solve(np.einsum('tji,tjk->tik',Ao,Ao), np.einsum('tji,tjc->tic',Ao,bo))\n"
               "  sol/=np.linalg.norm(sol,axis=1,keepdims=True)\n"
               "  n=np.zeros(P.shape[:2]+(3,3)); n[ok]=sol.transpose(0,2,1)\n"
               "  return n\n"
               "best=1e9\n"
               "for i in range(2):\n"
               "  t=time.perf_counter(); run(); best=min(best,time.perf_counter()-t)\n"
               "print(best)\n",
               f);
    std::fclose(f);
  }
  const double mine = benchMorphagePsSeconds();
  double numpy = -1;
  for (auto _ : state) {
    const std::string cmd = std::string(MORPHAGE_PYTHON) + " " + py + " " + dir;
    std::FILE* p = ::popen(cmd.c_str(), "r");
    if (p) {
      if (std::fscanf(p, "%lf", &numpy) != 1) numpy = -1;
      ::pclose(p);
    }
    if (numpy <= 0) {
      state.SkipWithError("numpy peer failed (python3 with numpy needed)");
      break;
    }
    state.SetIterationTime(numpy);
  }
  std::filesystem::remove_all(dir);
  state.counters["numpy_s"] = numpy;
  state.counters["morphage_s"] = mine;
  state.counters["morphage_over_numpy"] = numpy > 0 ? mine / numpy : 0;
}
BENCHMARK(BM_PhotometricStereo_2048_4Lx3C_NumpyBatchedLstsq)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1);

void benchRefine(benchmark::State& state, std::size_t C) {
  const BenchPsScene& s = benchPsScene();
  const std::size_t N = s.N;
  // the coarse geometry: the smooth part only; the normal map: the true (detailed) normals
  morphage::Image<float> P0(N, N, 3), A(N, N, 3), Nm(N, N, 3 * C);
  for (std::size_t y = 0; y < N; ++y)
    for (std::size_t x = 0; x < N; ++x) {
      const double u = (x + 0.5) / N, v = 1 - (y + 0.5) / N, du = u - 0.5, dv = v - 0.5;
      const double g = 0.18 * std::exp(-(du * du + dv * dv) / 0.08);
      const double hu = g * (-du / 0.04) + 0.002 * 2 * benchPi * 40 * std::cos(2 * benchPi * 40 * u) * std::sin(2 * benchPi * 31 * v);
      const double hv = g * (-dv / 0.04) + 0.002 * 2 * benchPi * 31 * std::sin(2 * benchPi * 40 * u) * std::cos(2 * benchPi * 31 * v);
      const Eigen::Vector3d n = Eigen::Vector3d(-hu, -hv, 1).normalized();
      P0(x, y, 0) = float(u), P0(x, y, 1) = float(v), P0(x, y, 2) = float(g);
      for (std::size_t q = 0; q < 3; ++q) A(x, y, q) = s.Nv(x, y, q);
      for (std::size_t c = 0; c < C; ++c)
        for (std::size_t q = 0; q < 3; ++q) Nm(x, y, 3 * c + q) = float(n[Eigen::Index(q)]);
    }
  morphage::SurfaceRefinementOptions o;
  o.iterations = 40;
  for (auto _ : state) {
    auto r = morphage::refineSurface(morphage::ImageView<const float>(P0.view()), morphage::ImageView<const float>(A.view()),
                                     morphage::ImageView<const float>(Nm.view()), {}, o);
    benchmark::DoNotOptimize(r.positions.data());
  }
}
void BM_SurfaceRefinement_2048_40it_1channel(benchmark::State& state) { benchRefine(state, 1); }
void BM_SurfaceRefinement_2048_40it_3channels(benchmark::State& state) { benchRefine(state, 3); }
BENCHMARK(BM_SurfaceRefinement_2048_40it_1channel)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BM_SurfaceRefinement_2048_40it_3channels)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

// a 53k-vertex lat-long sphere with per-vertex UVs, three 3504 x 2336 photos
void BM_TextureExtraction_2048_3x3504x2336_53k(benchmark::State& state) {
  const int nu = 260, nv = 204;  // (nu + 1) (nv + 1) = 53,505 vertices
  morphage::PointMatrix<double> V((nu + 1) * (nv + 1), 3);
  morphage::TriangleMatrix F(2 * nu * nv, 3);
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> UV((nu + 1) * (nv + 1), 2);
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      const double s = double(i) / nu, t = double(j) / nv, phi = 2 * benchPi * s, theta = benchPi * t;
      const int k = j * (nu + 1) + i;
      const double r = 100 * (1 + 0.02 * std::sin(9 * phi) * std::sin(7 * theta));
      V.row(k) << r * std::sin(theta) * std::cos(phi), r * std::cos(theta), r * std::sin(theta) * std::sin(phi);
      UV.row(k) << s, 1 - t;
    }
  int f = 0;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const int a = j * (nu + 1) + i, b = a + 1, c = a + nu + 1, d = c + 1;
      F.row(f++) << a, b, c;
      F.row(f++) << b, d, c;
    }
  const morphage::PointMatrix<double> noN;
  const Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor> noFUV;
  const auto gm = morphage::computeGeometryMap<float>(V, F, UV, noFUV, noN, 2048, 2048);
  std::vector<morphage::CameraModel> cams;
  std::vector<morphage::Image<std::uint8_t>> photos;
  for (int k = 0; k < 3; ++k) {
    const double a = -benchPi / 2 + 0.7 * (k - 1);
    const Eigen::Vector3d eye = 400 * Eigen::Vector3d(std::cos(a), 0.2, std::sin(a));
    const Eigen::Vector3d z = (-eye).normalized(), x = z.cross(Eigen::Vector3d(0, 1, 0)).normalized(), y = z.cross(x);
    morphage::OpenCVCameraParameters p;
    p.fx = p.fy = 4200, p.cx = 1751.5, p.cy = 1167.5;
    p.dist = {{-0.05, 0.01, 0.0005, -0.0003, 0}};
    p.R.row(0) = x.transpose(), p.R.row(1) = y.transpose(), p.R.row(2) = z.transpose();
    p.t = -(p.R * eye);
    cams.push_back(morphage::CameraModel::opencv("cam" + std::to_string(k), 3504, 2336, p));
    morphage::Image<std::uint8_t> img(3504, 2336, 3);
    for (std::size_t i = 0; i < img.size(); ++i) img.pixels()[i] = std::uint8_t((i * 2654435761u) >> 24);
    photos.push_back(std::move(img));
  }
  std::vector<const morphage::Image<std::uint8_t>*> ph;
  for (const auto& p : photos) ph.push_back(&p);
  std::size_t seen = 0;
  for (auto _ : state) {
    auto r = morphage::extractTexture(gm, V, F, cams, ph);
    seen = r.seenTexels;
    benchmark::DoNotOptimize(r.texture.data());
  }
  state.counters["seen_texels"] = double(seen);
  state.counters["covered_texels"] = double(gm.coveredTexels);
}
BENCHMARK(BM_TextureExtraction_2048_3x3504x2336_53k)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
