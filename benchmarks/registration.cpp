// Registration benchmarks (issue 5): a 53,490-vertex template (the Basel Face Model resolution)
// onto a 200,000-vertex target through the eight-level stiffness schedule, and the sparse
// solver's per-step costs beside a from-scratch Eigen factorisation baseline.
//
// The surfaces are generated (documented below), because no real 53k-vertex face is available
// here: a face-like height field (an ellipsoidal cap with a nose, brows and chin) sampled on an
// elliptical grid for the template; the target is the same surface under a smooth non-rigid warp
// and a rigid motion, re-sampled on a rotated, jittered grid (a different triangulation).
#include <benchmark/benchmark.h>

#include <morphage/core/random.hpp>
#include <morphage/geometry/closest_point.hpp>
#include <morphage/geometry/triangle_mesh.hpp>
#include <morphage/linalg/block_sparse_cholesky.hpp>
#include <morphage/registration/non_rigid_icp.hpp>

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <vector>

using namespace morphage;
using Mesh = TriangleMesh<double>;

namespace {

// Face-like height field over the ellipse (x/0.8)^2 + (y/1)^2 <= 1 (units: decimetres).
Eigen::Vector3d surface(double x, double y) {
  const double r2 = (x / 0.8) * (x / 0.8) + y * y;
  double z = 0.6 * std::sqrt(std::max(0.0, 1.1 - r2));
  z += 0.25 * std::exp(-(x * x + (y + 0.05) * (y + 0.05) * 0.6) / 0.012);          // nose
  z += 0.05 * std::exp(-((std::abs(x) - 0.3) * (std::abs(x) - 0.3) + (y - 0.3) * (y - 0.3)) / 0.01);  // brows
  z -= 0.06 * std::exp(-((std::abs(x) - 0.3) * (std::abs(x) - 0.3) + (y - 0.15) * (y - 0.15)) / 0.008);  // eye sockets
  z += 0.04 * std::exp(-(x * x + (y + 0.75) * (y + 0.75)) / 0.02);                 // chin
  return {x, y, z};
}

Eigen::Vector3d warp(const Eigen::Vector3d& p) {
  Eigen::Vector3d q = p;
  q.x() += 0.04 * std::sin(2.0 * p.y()) + 0.03 * p.x() * p.z();
  q.y() += 0.03 * p.x() * p.x() - 0.02 * std::cos(1.5 * p.x());
  q.z() += 0.05 * std::exp(-((p.x() - 0.2) * (p.x() - 0.2) + (p.y() - 0.2) * (p.y() - 0.2)) / 0.05);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  return R * q + Eigen::Vector3d(0.1, -0.05, 0.2);
}

// Grid points (rotated by `angle`, jittered by `jitter` x spacing) inside the ellipse scaled by
// `extent`, the `count` innermost kept, triangulated per grid cell.
Mesh gridMesh(std::size_t count, double extent, double angle, double jitter, bool warped, std::uint64_t seed) {
  const double area = 3.14159265358979 * 0.8 * extent * extent;
  const double h = std::sqrt(area / double(count)) * 0.98;
  const int half = int(std::ceil(1.2 * extent / h)) + 2;
  const double c = std::cos(angle), s = std::sin(angle);
  struct P { double r; int i, j; double x, y; };
  std::vector<P> pts;
  Random rng(seed);
  for (int i = -half; i <= half; ++i)
    for (int j = -half; j <= half; ++j) {
      const double u = (i + jitter * rng.uniform(-0.5, 0.5)) * h, v = (j + jitter * rng.uniform(-0.5, 0.5)) * h;
      const double x = c * u - s * v, y = s * u + c * v;
      const double r = std::sqrt((x / 0.8) * (x / 0.8) + y * y) / extent;
      pts.push_back({r, i, j, x, y});
    }
  std::sort(pts.begin(), pts.end(), [](const P& a, const P& b) { return a.r < b.r || (a.r == b.r && (a.i < b.i || (a.i == b.i && a.j < b.j))); });
  pts.resize(std::min(count, pts.size()));
  std::map<std::pair<int, int>, int> id;
  Mesh m;
  m.vertices.resize(Eigen::Index(pts.size()), 3);
  for (std::size_t k = 0; k < pts.size(); ++k) {
    id[{pts[k].i, pts[k].j}] = int(k);
    const Eigen::Vector3d p = surface(pts[k].x, pts[k].y);
    m.vertices.row(Eigen::Index(k)) = (warped ? warp(p) : p).transpose();
  }
  std::vector<Eigen::Vector3i> F;
  auto get = [&](int i, int j) { auto it = id.find({i, j}); return it == id.end() ? -1 : it->second; };
  for (const auto& kv : id) {
    const int i = kv.first.first, j = kv.first.second;
    const int a = kv.second, b = get(i + 1, j), d = get(i, j + 1), e = get(i + 1, j + 1);
    if (b >= 0 && e >= 0) F.emplace_back(a, b, e);
    if (e >= 0 && d >= 0) F.emplace_back(a, e, d);
    else if (b >= 0 && d >= 0 && e < 0) F.emplace_back(a, b, d);
  }
  m.faces.resize(Eigen::Index(F.size()), 3);
  for (std::size_t f = 0; f < F.size(); ++f) m.faces.row(Eigen::Index(f)) = F[f].transpose();
  // orient triangles so their normals face +z before the warp (CCW seen from the viewer)
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
    const auto pa = surface(pts[std::size_t(m.faces(f, 0))].x, pts[std::size_t(m.faces(f, 0))].y);
    const auto pb = surface(pts[std::size_t(m.faces(f, 1))].x, pts[std::size_t(m.faces(f, 1))].y);
    const auto pc = surface(pts[std::size_t(m.faces(f, 2))].x, pts[std::size_t(m.faces(f, 2))].y);
    if ((pb - pa).cross(pc - pa).z() < 0) std::swap(m.faces(f, 1), m.faces(f, 2));
  }
  return m;
}

const Mesh& templ() {
  static const Mesh m = gridMesh(53490, 1.0, 0.0, 0.0, false, 1);
  return m;
}
const Mesh& target() {
  static const Mesh m = gridMesh(200000, 1.04, 0.5, 0.6, true, 2);
  return m;
}

std::vector<PointLandmark> landmarks() {
  // a handful of known correspondences: template vertices nearest to chosen surface points
  std::vector<PointLandmark> l;
  const Mesh& t = templ();
  for (const auto& xy : {Eigen::Vector2d(0, -0.05), Eigen::Vector2d(0.3, 0.15), Eigen::Vector2d(-0.3, 0.15),
                         Eigen::Vector2d(0, -0.75), Eigen::Vector2d(0.5, -0.3), Eigen::Vector2d(-0.5, -0.3)}) {
    const Eigen::Vector3d p = surface(xy.x(), xy.y());
    Eigen::Index best = 0;
    (t.vertices.rowwise() - p.transpose()).rowwise().squaredNorm().minCoeff(&best);
    l.push_back({std::int64_t(best), warp(t.vertices.row(best).transpose()), 1.0});
  }
  return l;
}

// The whole registration, as the must-show: 8 levels, template 53,490, target 200,000.
void BM_NonRigidICP_53490_onto_200000_8levels(benchmark::State& state) {
  const Mesh& T = templ();
  const Mesh& S = target();
  for (auto _ : state) {
    NonRigidICP<Mesh> nicp(T);
    nicp.setLandmarks(landmarks());
    const auto r = nicp.compute(S);
    benchmark::DoNotOptimize(r.vertices.data());
    double err = 0;
    for (Eigen::Index i = 0; i < T.vertices.rows(); ++i) err += (r.vertices.row(i).transpose() - warp(T.vertices.row(i).transpose())).norm();
    const double diag = (T.vertices.colwise().maxCoeff() - T.vertices.colwise().minCoeff()).norm();
    state.counters["iterations"] = r.report.iterations;
    state.counters["analyze_s"] = r.report.analyzeSeconds;
    double f = 0, so = 0, se = 0;
    for (const auto& l : r.report.levels) {
      f += l.factorSeconds;
      so += l.solveSeconds;
      se += l.searchSeconds;
    }
    state.counters["factor_s_per_step"] = f / r.report.iterations;
    state.counters["solve_s_per_step"] = so / r.report.iterations;
    state.counters["search_s_per_step"] = se / r.report.iterations;
    state.counters["mean_error_pct_diag"] = 100.0 * err / double(T.vertices.rows()) / diag;
  }
  state.counters["vertices"] = double(T.vertices.rows());
  state.counters["target_vertices"] = double(S.vertices.rows());
}
BENCHMARK(BM_NonRigidICP_53490_onto_200000_8levels)->Unit(benchmark::kSecond)->Iterations(1);

// A representative normal matrix of the template (stiffness 2, unit data weights).
template <class Sc>
BlockSymmetricMatrix<Sc, 4> nicpMatrix(std::vector<std::pair<int, int>>& edges) {
  const Mesh& T = templ();
  const MeshEdges E = meshEdges(T.faces);
  edges.clear();
  for (Eigen::Index e = 0; e < E.numEdges(); ++e) edges.emplace_back(E.edges(e, 0), E.edges(e, 1));
  BlockSymmetricMatrix<Sc, 4> A;
  A.edges = edges;
  A.diagonal.assign(std::size_t(T.vertices.rows()), Eigen::Matrix<Sc, 4, 4>::Zero());
  const Sc a2 = Sc(4);
  for (const auto& e : edges) {
    A.diagonal[std::size_t(e.first)].diagonal().array() += a2;
    A.diagonal[std::size_t(e.second)].diagonal().array() += a2;
    A.offDiagonal.push_back(-a2 * Eigen::Matrix<Sc, 4, 4>::Identity());
  }
  for (Eigen::Index i = 0; i < T.vertices.rows(); ++i) {
    Eigen::Matrix<Sc, 4, 1> v;
    v << Sc(T.vertices(i, 0)), Sc(T.vertices(i, 1)), Sc(T.vertices(i, 2)), Sc(1);
    A.diagonal[std::size_t(i)] += v * v.transpose();
  }
  return A;
}

template <class Sc>
void BM_BlockCholesky_Analyze(benchmark::State& state) {
  std::vector<std::pair<int, int>> edges;
  const auto A = nicpMatrix<Sc>(edges);
  for (auto _ : state) {
    BlockSparseCholesky<Sc, 4> c;
    c.analyzePattern(A.numNodes(), edges);
    benchmark::DoNotOptimize(c.factorEntries());
  }
}
BENCHMARK_TEMPLATE(BM_BlockCholesky_Analyze, float)->Unit(benchmark::kMillisecond);

// Per step: refactorise on the analysed pattern.
template <class Sc>
void BM_BlockCholesky_Factorize_PerStep(benchmark::State& state) {
  std::vector<std::pair<int, int>> edges;
  const auto A = nicpMatrix<Sc>(edges);
  BlockSparseCholesky<Sc, 4> c;
  c.analyzePattern(A.numNodes(), edges);
  for (auto _ : state) benchmark::DoNotOptimize(c.factorize(A));
  state.counters["factor_entries"] = double(c.factorEntries());
}
BENCHMARK_TEMPLATE(BM_BlockCholesky_Factorize_PerStep, float)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_BlockCholesky_Factorize_PerStep, double)->Unit(benchmark::kMillisecond);

// Per step: the three coordinates as one 3-column solve.
template <class Sc>
void BM_BlockCholesky_Solve3_PerStep(benchmark::State& state) {
  std::vector<std::pair<int, int>> edges;
  const auto A = nicpMatrix<Sc>(edges);
  BlockSparseCholesky<Sc, 4> c;
  c.analyzePattern(A.numNodes(), edges);
  c.factorize(A);
  const Eigen::Matrix<Sc, Eigen::Dynamic, Eigen::Dynamic> B = Eigen::Matrix<Sc, Eigen::Dynamic, Eigen::Dynamic>::Ones(4 * A.numNodes(), 3);
  for (auto _ : state) benchmark::DoNotOptimize(c.solve(B).data());
}
BENCHMARK_TEMPLATE(BM_BlockCholesky_Solve3_PerStep, float)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_BlockCholesky_Solve3_PerStep, double)->Unit(benchmark::kMillisecond);

// Baseline: Eigen's SimplicialLLT (AMD) from scratch per step, as a naive implementation does.
template <class Sc>
void BM_EigenSimplicialLLT_FromScratch_Baseline(benchmark::State& state) {
  std::vector<std::pair<int, int>> edges;
  const auto A = nicpMatrix<Sc>(edges);
  const Eigen::SparseMatrix<Sc> S = A.toSparse();
  for (auto _ : state) {
    Eigen::SimplicialLLT<Eigen::SparseMatrix<Sc>, Eigen::Lower, Eigen::AMDOrdering<int>> llt;
    llt.compute(S);
    benchmark::DoNotOptimize(llt.info());
  }
}
BENCHMARK_TEMPLATE(BM_EigenSimplicialLLT_FromScratch_Baseline, double)->Unit(benchmark::kMillisecond)->Iterations(1);
// Baseline: Eigen's SimplicialLLT with the pattern analysed once (factorize only).
template <class Sc>
void BM_EigenSimplicialLLT_FactorizeOnly_Baseline(benchmark::State& state) {
  std::vector<std::pair<int, int>> edges;
  const auto A = nicpMatrix<Sc>(edges);
  const Eigen::SparseMatrix<Sc> S = A.toSparse();
  Eigen::SimplicialLLT<Eigen::SparseMatrix<Sc>, Eigen::Lower, Eigen::AMDOrdering<int>> llt;
  llt.analyzePattern(S);
  for (auto _ : state) {
    llt.factorize(S);
    benchmark::DoNotOptimize(llt.info());
  }
}
BENCHMARK_TEMPLATE(BM_EigenSimplicialLLT_FactorizeOnly_Baseline, double)->Unit(benchmark::kMillisecond)->Iterations(1);

// Closest compatible points of all template vertices on the 200,000-vertex target.
void BM_ClosestPoints_53490_on_200000(benchmark::State& state) {
  const Mesh& T = templ();
  const Mesh& S = target();
  const ClosestPointQuery<double> q(S.vertices, S.faces);
  PointMatrix<double> P(T.vertices.rows(), 3);
  for (Eigen::Index i = 0; i < T.vertices.rows(); ++i) P.row(i) = warp(T.vertices.row(i).transpose()).transpose();
  for (auto _ : state) {
    double s = 0;
    std::vector<double> d(static_cast<std::size_t>(P.rows()));
    parallel_for<Eigen::Index>(0, P.rows(), [&](Eigen::Index i) { d[std::size_t(i)] = q.closest(P.row(i).transpose()).squaredDistance; }, Eigen::Index(256));
    for (double x : d) s += x;
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_ClosestPoints_53490_on_200000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
