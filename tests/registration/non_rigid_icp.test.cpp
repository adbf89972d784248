// Non-rigid ICP on the canonical face: warped, moved and re-triangulated targets (meshes and
// point clouds), float factorisation, option checks, per-vertex data weights, line landmarks.
#include <morphage/core/random.hpp>
#include <morphage/geometry/surface_sampling.hpp>
#include <morphage/registration/non_rigid_icp.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "registration/registration_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using regtest::loadFace;
using regtest::Mesh;

namespace {
struct WarpCase {
  Mesh templ, truth;  // template and its true registered positions
  regtest::Warp warp;
};
WarpCase makeWarpCase(double amp, double angle) {
  WarpCase w;
  const Mesh face = loadFace();
  w.templ = regtest::subdivideMidpoint(face);
  w.warp.c = face.vertices.colwise().mean().transpose();
  w.warp.size = regtest::bboxDiagonal(face.vertices);
  w.warp.amp = amp;
  w.warp.R = Eigen::AngleAxisd(angle, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  w.warp.t = Eigen::Vector3d(2.0, -1.0, 3.0);
  w.truth = w.warp.apply(w.templ);
  return w;
}
std::vector<PointLandmark> landmarksOf(const WarpCase& w, std::initializer_list<int> ids) {
  std::vector<PointLandmark> l;
  for (int i : ids) l.push_back({i, w.truth.vertices.row(i).transpose(), 1.0});
  return l;
}
}  // namespace

TEST_CASE("NonRigidICP: warped, moved, re-triangulated real face lands within 0.5% of the diagonal", "[registration][nicp]") {
  const WarpCase w = makeWarpCase(0.06, 0.35);
  // Target: the warped original surface, re-triangulated (centroid splits twice), no shared edges.
  const Mesh face = loadFace();
  const Mesh target = w.warp.apply(regtest::splitCentroids(regtest::splitCentroids(face)));
  NonRigidICP<Mesh> nicp(w.templ);
  // a handful of known correspondences: nose tip (1), chin (152), eye corners (33, 263), mouth corners (61, 291)
  nicp.setLandmarks(landmarksOf(w, {1, 152, 33, 263, 61, 291, 10}));
  std::vector<std::string> stages;
  const auto res = nicp.compute(target, [&](const Progress& p) {
    if (stages.empty() || stages.back() != p.stage) stages.push_back(p.stage);
    return true;
  });
  const double diag = regtest::bboxDiagonal(w.truth.vertices);
  const double meanErr = (res.vertices - w.truth.vertices).rowwise().norm().mean();
  INFO("mean error " << meanErr << " = " << 100 * meanErr / diag << "% of diagonal " << diag);
  CHECK(meanErr < 0.005 * diag);
  CHECK(regtest::flippedTriangles(res.vertices, w.truth.vertices, w.templ.faces) == 0);
  // report: one entry per level, landmark weight fades to zero, distances shrink
  REQUIRE(res.report.levels.size() == 8);
  CHECK(res.report.levels.front().landmarkWeight > 0);
  CHECK(res.report.levels.back().landmarkWeight == 0.0);
  CHECK(res.report.levels.back().meanDistance < res.report.levels.front().meanDistance);
  CHECK(res.report.meanDistance < 0.002 * diag);
  CHECK(stages.front() == "stiffness 50");
  CHECK(stages.back() == "done");
  for (const auto& l : res.report.levels) {
    CHECK(l.iterations >= 1);
    CHECK(l.matchedFraction > 0.5);
  }
}

TEST_CASE("NonRigidICP: point-cloud target resampled at random surface points", "[registration][nicp]") {
  const WarpCase w = makeWarpCase(0.05, -0.3);
  const Mesh face = loadFace();
  const Mesh warpedFace = w.warp.apply(face);
  const auto samples = sampleSurface(warpedFace, 12000, std::uint64_t(11));
  TriangleMesh<double> cloud;
  cloud.vertices = samples.points;
  NonRigidICP<Mesh> nicp(w.templ);
  nicp.setLandmarks(landmarksOf(w, {1, 152, 33, 263, 61, 291}));
  const auto res = nicp.compute(cloud);
  const double diag = regtest::bboxDiagonal(w.truth.vertices);
  const double meanErr = (res.vertices - w.truth.vertices).rowwise().norm().mean();
  INFO("mean error " << 100 * meanErr / diag << "% of diagonal");
  CHECK(meanErr < 0.005 * diag);
  CHECK(regtest::flippedTriangles(res.vertices, w.truth.vertices, w.templ.faces) == 0);
}

TEST_CASE("NonRigidICP: float and double factorisations agree; options are validated", "[registration][nicp]") {
  const WarpCase w = makeWarpCase(0.04, 0.2);
  const Mesh target = w.warp.apply(regtest::splitCentroids(loadFace()));
  NonRigidICPOptions od;
  od.factorizeInFloat = false;
  od.stiffness = {20, 5, 1};
  NonRigidICPOptions of = od;
  of.factorizeInFloat = true;
  NonRigidICP<Mesh> a(w.templ, od), b(w.templ, of);
  a.setLandmarks(landmarksOf(w, {1, 152, 33, 263}));
  b.setLandmarks(landmarksOf(w, {1, 152, 33, 263}));
  const auto ra = a.compute(target), rb = b.compute(target);
  const double diag = regtest::bboxDiagonal(w.truth.vertices);
  CHECK((ra.vertices - rb.vertices).rowwise().norm().maxCoeff() < 1e-4 * diag);

  NonRigidICPOptions bad;
  bad.stiffness = {5, -1};
  CHECK_THROWS_AS(NonRigidICP<Mesh>(w.templ, bad), InvalidArgument);
  bad.stiffness = {};
  CHECK_THROWS_AS(NonRigidICP<Mesh>(w.templ, bad), InvalidArgument);
  NonRigidICPOptions badW;
  badW.vertexDataWeight = {1.0, 2.0};
  CHECK_THROWS_AS(NonRigidICP<Mesh>(w.templ, badW), InvalidArgument);
  for (int k = 0; k < 5; ++k) {  // the acceleration, folding guard, resolution and stopping settings
    NonRigidICPOptions o;
    if (k == 0) o.andersonDepth = -1;
    if (k == 1) o.flipRepairs = -1;
    if (k == 2) o.referenceVertices = 0;
    if (k == 3) o.referenceVertices = std::numeric_limits<double>::quiet_NaN();
    if (k == 4) o.medianChangeTolerance = 0;
    CAPTURE(k);
    CHECK_THROWS_AS(NonRigidICP<Mesh>(w.templ, o), InvalidArgument);
  }
  CHECK_THROWS_AS(a.setLandmarks({{-1, Eigen::Vector3d::Zero(), 1.0}}), InvalidArgument);
  CHECK_THROWS_AS(a.setLandmarks({{100000, Eigen::Vector3d::Zero(), 1.0}}), InvalidArgument);
  // cancellation through the progress callback
  CHECK_THROWS_AS(a.compute(target, [](const Progress& p) { return p.done < 2; }), Cancelled);
}

TEST_CASE("NonRigidICP: zero data weight leaves a region to the stiffness; line landmarks pull to a curve",
          "[registration][nicp]") {
  const WarpCase w = makeWarpCase(0.0, 0.0);  // target = template surface itself (moved rigidly)
  const Mesh target = w.warp.apply(regtest::splitCentroids(loadFace()));
  // Ignore the data for the vertices of the lower half; constrain vertex 152 (chin) to a line
  // through its true position along x.
  NonRigidICPOptions o;
  o.stiffness = {50, 10, 2};
  NonRigidICP<Mesh> nicp(w.templ, o);
  nicp.setLandmarks(landmarksOf(w, {1, 33, 263, 152}));
  LineLandmark line;
  line.vertices = {152};
  line.points.resize(2, 3);
  const Eigen::Vector3d p = w.truth.vertices.row(152).transpose();
  line.points.row(0) = (p + Eigen::Vector3d(-5, 0, 0)).transpose();
  line.points.row(1) = (p + Eigen::Vector3d(5, 0, 0)).transpose();
  line.weight = 100.0;
  nicp.addLineLandmark(line);
  const auto res = nicp.compute(target);
  // distance of vertex 152 to the line is tiny
  const Eigen::Vector3d q = res.vertices.row(152).transpose();
  const Eigen::Vector3d d = q - p;
  CHECK(std::hypot(d.y(), d.z()) < 0.05);  // cm
  const double diag = regtest::bboxDiagonal(w.truth.vertices);
  CHECK((res.vertices - w.truth.vertices).rowwise().norm().mean() < 0.005 * diag);

  NonRigidICPOptions ow = o;
  ow.vertexDataWeight.assign(w.templ.vertices.rows(), 1.0);
  for (Eigen::Index i = 0; i < w.templ.vertices.rows(); ++i)
    if (w.templ.vertices(i, 1) < w.warp.c.y() - 3) ow.vertexDataWeight[std::size_t(i)] = 0.0;
  NonRigidICP<Mesh> partial(w.templ, ow);
  partial.setLandmarks(landmarksOf(w, {1, 33, 263}));
  const auto rp = partial.compute(target);
  // with a rigid truth, the unobserved part follows rigidly: still close
  CHECK((rp.vertices - w.truth.vertices).rowwise().norm().mean() < 0.01 * diag);
}

TEST_CASE("NonRigidICP: degenerate landmarks and targets are refused; no match is not convergence",
          "[registration][nicp][inputs]") {
  const WarpCase w = makeWarpCase(0.04, 0.2);
  NonRigidICP<Mesh> nicp(w.templ);
  // a vertex given twice
  auto dup = landmarksOf(w, {1, 152, 33});
  dup.push_back({1, w.truth.vertices.row(2).transpose(), 1.0});
  CHECK_THROWS_WITH(nicp.setLandmarks(dup), Catch::Contains("given twice"));
  // collinear targets: three points on a line
  std::vector<PointLandmark> line = {{1, Eigen::Vector3d(0, 0, 0), 1.0}, {152, Eigen::Vector3d(1, 0, 0), 1.0},
                                     {33, Eigen::Vector3d(2, 0, 0), 1.0}};
  CHECK_THROWS_WITH(nicp.setLandmarks(line), Catch::Contains("collinear"));
  // an increasing stiffness schedule
  NonRigidICPOptions up;
  up.stiffness = {1, 5};
  CHECK_THROWS_WITH(NonRigidICP<Mesh>(w.templ, up), Catch::Contains("must not increase"));
  // a target whose points coincide
  PointMatrix<double> same = PointMatrix<double>::Constant(50, 3, 1.0);
  CHECK_THROWS_WITH(nicp.compute(same, TriangleMatrix(0, 3)), Catch::Contains("coincide"));
  // a target nowhere near (every correspondence rejected by distance): not converged
  NonRigidICPOptions far;
  far.stiffness = {50, 20};
  far.maxDistance = 1e-6;
  NonRigidICP<Mesh> lonely(w.templ, far);
  const auto res = lonely.compute(w.truth);
  CHECK_FALSE(res.report.converged);
  for (const auto& l : res.report.levels) CHECK(l.matchedFraction < far.minMatchedFraction);
}

TEST_CASE("NonRigidICP: a template in other units than its target converges the same way", "[registration][nicp][units]") {
  const WarpCase w = makeWarpCase(0.05, 0.3);
  const Mesh target = w.truth;
  NonRigidICPOptions opt;
  opt.stiffness = {50, 20, 5, 2};
  std::vector<int> iterations;
  std::vector<PointMatrix<double>> results;
  for (double unit : {1.0, 100.0, 1e-4}) {
    Mesh t = w.templ;
    t.vertices *= unit;  // the same template given in other units
    NonRigidICP<Mesh> nicp(t, opt);
    nicp.setLandmarks(landmarksOf(w, {1, 152, 33, 263, 61, 291, 10}));
    const auto r = nicp.compute(target);
    iterations.push_back(r.report.iterations);
    results.push_back(r.vertices);
  }
  INFO(iterations[0] << " " << iterations[1] << " " << iterations[2]);
  CHECK(iterations[1] == iterations[0]);
  CHECK(iterations[2] == iterations[0]);
  const double diag = regtest::bboxDiagonal(target.vertices);
  for (std::size_t k = 1; k < results.size(); ++k) CHECK((results[k] - results[0]).rowwise().norm().maxCoeff() < 1e-4 * diag);
}

namespace {
/// An open height-field patch (n x n grid over [-1, 1]^2) with a central bump and a ripple: a
/// scan-like surface with few features, whose corners lie below its centroid (so normals
/// oriented "away from the centroid" point down on the whole patch).
Mesh nicpHeightPatch(int n) {
  Mesh m;
  m.vertices.resize(n * n, 3);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = -1 + 2.0 * i / (n - 1), y = -1 + 2.0 * j / (n - 1);
      m.vertices.row(j * n + i) << x, y, 0.3 * std::exp(-(x * x + y * y) / 0.3) + 0.05 * std::sin(3 * x) * std::cos(2 * y);
    }
  m.faces.resize(2 * (n - 1) * (n - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i, b = a + 1, c = a + n, d = c + 1;
      m.faces.row(f++) << a, b, d;
      m.faces.row(f++) << a, d, c;
    }
  return m;
}
struct NicpPatchCase {
  Mesh templ, truth;
  TriangleMesh<double> cloud;  // dense warped samples of the patch (no faces)
  std::vector<PointLandmark> landmarks;
};
NicpPatchCase nicpPatchCase(int n, bool withNormals) {
  NicpPatchCase c;
  c.templ = nicpHeightPatch(n);
  regtest::Warp warp;
  warp.c = c.templ.vertices.colwise().mean().transpose();
  warp.size = regtest::bboxDiagonal(c.templ.vertices);
  warp.amp = 0.05;
  warp.R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.2, -1, 0.4).normalized()).toRotationMatrix();
  warp.t = Eigen::Vector3d(0.5, 0.2, -0.3);
  c.truth = warp.apply(c.templ);
  const Mesh dense = warp.apply(regtest::subdivideMidpoint(regtest::subdivideMidpoint(nicpHeightPatch(n))));
  c.cloud.vertices = dense.vertices;
  if (withNormals) c.cloud.normals = vertexNormals(dense.vertices, dense.faces, NormalWeighting::Area);
  Random rng{std::uint64_t(n)};
  std::vector<int> ids;
  while (ids.size() < 10) {
    const int v = int(rng.uniformInt(std::uint64_t(n * n)));
    if (std::find(ids.begin(), ids.end(), v) == ids.end()) ids.push_back(v);
  }
  for (int v : ids) c.landmarks.push_back({v, c.truth.vertices.row(v).transpose(), 1.0});
  return c;
}
}  // namespace

TEST_CASE("NonRigidICP: open height-field patch onto a dense cloud, with and without its normals", "[registration][nicp][patch]") {
  for (bool withNormals : {true, false}) {
    const NicpPatchCase c = nicpPatchCase(41, withNormals);
    NonRigidICP<Mesh> nicp(c.templ);
    nicp.setLandmarks(c.landmarks);
    const auto r = nicp.compute(c.cloud);
    const double diag = regtest::bboxDiagonal(c.truth.vertices);
    const double meanErr = (r.vertices - c.truth.vertices).rowwise().norm().mean();
    CAPTURE(withNormals, 100 * meanErr / diag, r.report.iterations, r.report.flippedNormalParts);
    CHECK(meanErr < 0.005 * diag);
    CHECK(regtest::flippedTriangles(r.vertices, c.truth.vertices, c.templ.faces) == 0);
    CHECK(r.report.converged);
    for (const auto& l : r.report.levels) CHECK(l.matchedFraction > 0.9);
    // The estimate orients the patch away from its centroid, i.e. downwards; the placed
    // template turns it. Given normals are used as they are.
    CHECK(r.report.flippedNormalParts == (withNormals ? 0 : 1));
  }
}

TEST_CASE("NonRigidICP: the same schedule means the same smoothness at any template resolution", "[registration][nicp][patch]") {
  // One shape at two resolutions (21^2 and 81^2 vertices): the correspondence errors agree.
  std::vector<double> errors;
  for (int n : {21, 81}) {
    const NicpPatchCase c = nicpPatchCase(n, true);
    NonRigidICP<Mesh> nicp(c.templ);
    nicp.setLandmarks(c.landmarks);
    const auto r = nicp.compute(c.cloud);
    const double diag = regtest::bboxDiagonal(c.truth.vertices);
    errors.push_back((r.vertices - c.truth.vertices).rowwise().norm().mean() / diag);
    CHECK(regtest::flippedTriangles(r.vertices, c.truth.vertices, c.templ.faces) == 0);
  }
  CAPTURE(errors[0], errors[1]);
  CHECK(errors[0] < 0.005);
  CHECK(errors[1] < 0.005);
  CHECK(errors[1] < 2.0 * errors[0]);
}

TEST_CASE("NonRigidICP: Anderson acceleration takes fewer iterations to the same registration", "[registration][nicp]") {
  const NicpPatchCase c = nicpPatchCase(41, true);
  std::vector<int> iterations;
  std::vector<PointMatrix<double>> results;
  for (int depth : {0, 5}) {
    NonRigidICPOptions opt;
    opt.andersonDepth = depth;
    NonRigidICP<Mesh> nicp(c.templ, opt);
    nicp.setLandmarks(c.landmarks);
    const auto r = nicp.compute(c.cloud);
    iterations.push_back(r.report.iterations);
    results.push_back(r.vertices);
    CHECK(r.report.converged);
  }
  const double diag = regtest::bboxDiagonal(c.truth.vertices);
  const double e0 = (results[0] - c.truth.vertices).rowwise().norm().mean() / diag;
  const double e1 = (results[1] - c.truth.vertices).rowwise().norm().mean() / diag;
  CAPTURE(iterations[0], iterations[1], e0, e1);
  CHECK(iterations[1] < iterations[0]);
  CHECK(e1 < 1.1 * e0 + 2e-4);
}
