// Non-rigid ICP, its sparse solver, closest points and rigid alignment.
#include <morphage/core/random.hpp>
#include <morphage/geometry/closest_point.hpp>
#include <morphage/geometry/surface_sampling.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/registration/block_sparse_cholesky.hpp>
#include <morphage/registration/non_rigid_icp.hpp>
#include <morphage/registration/rigid_alignment.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <vector>

#include "registration/registration_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using regtest::Mesh;

namespace {

template <class S>
BlockSymmetricMatrix<S, 4> randomBlockMatrix(int n, std::vector<std::pair<int, int>>& edges, Random& rng) {
  edges.clear();
  for (int i = 1; i < n; ++i) {
    edges.emplace_back(int(rng.uniformInt(std::uint64_t(i))), i);  // a random tree keeps it connected
    if (i > 2 && rng.uniform() < 0.7) edges.emplace_back(i, int(rng.uniformInt(std::uint64_t(i))));
  }
  BlockSymmetricMatrix<S, 4> A;
  A.edges = edges;
  A.diagonal.assign(std::size_t(n), Eigen::Matrix<S, 4, 4>::Zero());
  for (const auto& e : edges) {
    Eigen::Matrix<S, 4, 4> M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = S(rng.uniform(-1, 1));
    A.offDiagonal.push_back(M);
    // diagonal dominance keeps it SPD: add |M| row sums to both ends
    const S s = M.cwiseAbs().rowwise().sum().maxCoeff() + M.cwiseAbs().colwise().sum().maxCoeff();
    A.diagonal[std::size_t(e.first)].diagonal().array() += s;
    A.diagonal[std::size_t(e.second)].diagonal().array() += s;
  }
  for (int i = 0; i < n; ++i) {
    Eigen::Matrix<S, 4, 4> Q;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) Q(r, c) = S(rng.uniform(-1, 1));
    A.diagonal[std::size_t(i)] += Q * Q.transpose() + Eigen::Matrix<S, 4, 4>::Identity() * S(0.1);
  }
  return A;
}

Mesh loadFace() { return io::readMesh<double>(morphage_test::dataPath("canonical_face.obj")); }

}  // namespace

TEST_CASE("BlockSparseCholesky matches a dense Cholesky solve", "[registration][solver]") {
  Random rng(7);
  for (int n : {1, 2, 5, 40, 300}) {
    std::vector<std::pair<int, int>> edges;
    const auto A = randomBlockMatrix<double>(n, edges, rng);
    BlockSparseCholesky<double, 4> chol;
    chol.analyzePattern(n, edges);
    REQUIRE(chol.factorize(A));
    Eigen::MatrixXd B = Eigen::MatrixXd::Random(4 * n, 3);
    const Eigen::MatrixXd X = chol.solve(B);
    const Eigen::MatrixXd D = Eigen::MatrixXd(A.toSparse());
    const Eigen::MatrixXd Xd = D.llt().solve(B);
    CHECK((X - Xd).norm() / Xd.norm() < 1e-10);
    // refactorise with new values on the same pattern
    auto A2 = A;
    for (auto& d : A2.diagonal) d *= 2.0;
    for (auto& o : A2.offDiagonal) o *= 0.5;
    REQUIRE(chol.factorize(A2));
    const Eigen::MatrixXd X2 = chol.solve(B);
    CHECK((A2.multiply(X2) - B).norm() / B.norm() < 1e-10);
  }
  // float version agrees to float precision
  std::vector<std::pair<int, int>> edges;
  const auto Af = randomBlockMatrix<float>(200, edges, rng);
  BlockSparseCholesky<float, 4> cf;
  cf.analyzePattern(200, edges);
  REQUIRE(cf.factorize(Af));
  Eigen::MatrixXf B = Eigen::MatrixXf::Random(800, 2);
  CHECK((Af.multiply(cf.solve(B)) - B).norm() / B.norm() < 1e-4);
  // an indefinite matrix is reported, not returned as garbage
  auto Abad = Af;
  Abad.diagonal[3] = -Abad.diagonal[3];
  CHECK_FALSE(cf.factorize(Abad));
  CHECK(cf.info() == Eigen::NumericalIssue);
  CHECK_THROWS_AS(cf.solve(B), InvalidArgument);
  CHECK_THROWS_AS(cf.analyzePattern(3, {{0, 3}}), InvalidArgument);
}

TEST_CASE("ClosestPointQuery is exact against brute force, mesh and cloud", "[registration][closest]") {
  const Mesh face = loadFace();
  ClosestPointQuery<double> q(face.vertices, face.faces);
  Random rng(3);
  const Eigen::Vector3d lo = face.vertices.colwise().minCoeff().transpose(), hi = face.vertices.colwise().maxCoeff().transpose();
  for (int t = 0; t < 300; ++t) {
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) p(k) = rng.uniform(lo(k) - 3, hi(k) + 3);
    const ClosestPoint<double> c = q.closest(p);
    double best = 1e300;
    for (Eigen::Index f = 0; f < face.faces.rows(); ++f) {
      const auto r = closestPointOnTriangle<double>(p, face.vertices.row(face.faces(f, 0)).transpose(),
                                                    face.vertices.row(face.faces(f, 1)).transpose(),
                                                    face.vertices.row(face.faces(f, 2)).transpose());
      best = std::min(best, r.squaredDistance);
    }
    REQUIRE(c.valid());
    CHECK(c.squaredDistance == Approx(best).epsilon(1e-12).margin(1e-14));
    CHECK((c.point - p).squaredNorm() == Approx(c.squaredDistance).epsilon(1e-9).margin(1e-14));
  }
  // A point far outside the mesh's outline projects onto the boundary.
  const Eigen::Vector3d farAway = 0.5 * (lo + hi) + Eigen::Vector3d(3 * (hi - lo).x(), 0, 0);
  CHECK(q.closest(farAway).onBoundary);
  // ... and is rejected as incompatible when boundary matches are excluded.
  const auto cc = q.closestCompatible(farAway, Eigen::Vector3d(0, 0, 1), -1.0, true, 1e300, 8);
  CHECK((!cc.valid() || !cc.onBoundary));
  // Normal test: asking for normals facing -z on a face looking +z finds nothing compatible nearby.
  const Eigen::Vector3d front = face.vertices.row(1).transpose() + Eigen::Vector3d(0, 0, 0.5);
  CHECK_FALSE(q.closestCompatible(front, Eigen::Vector3d(0, 0, -1), std::cos(M_PI / 3), false, 1e300, 8).valid());
  CHECK(q.closestCompatible(front, Eigen::Vector3d(0, 0, 1), std::cos(M_PI / 3), false, 1e300, 8).valid());

  // Point cloud: nearest point by brute force; PCA normal of a plane.
  PointMatrix<double> P(400, 3);
  for (Eigen::Index i = 0; i < P.rows(); ++i) P.row(i) << rng.uniform(-1, 1), rng.uniform(-1, 1), 0.0;
  ClosestPointQuery<double> qc(P, TriangleMatrix());
  CHECK(qc.isPointCloud());
  for (int t = 0; t < 50; ++t) {
    const Eigen::Vector3d p(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const auto c = qc.closest(p);
    Eigen::Index nearest = 0;
    const double best = (P.rowwise() - p.transpose()).rowwise().squaredNorm().minCoeff(&nearest);
    CHECK(c.face == nearest);                        // the nearest sample, found exactly
    CHECK(c.squaredDistance <= best + 1e-12);         // ... projected onto its tangent plane
    CHECK(std::abs(c.point.z()) < 1e-9);              // which is the plane z = 0
    CHECK(c.squaredDistance == Approx(p.z() * p.z() + (c.point - p).head<2>().squaredNorm()));
    CHECK(std::abs(c.normal.z()) == Approx(1.0).margin(1e-9));
  }
  // cloud boundary: the samples of a regular grid on the square's edges are flagged, inner ones not
  PointMatrix<double> grid(400, 3);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) grid.row(y * 20 + x) << x, y, 0.0;
  ClosestPointQuery<double> qg(grid, TriangleMatrix());
  CHECK(qg.closest(Eigen::Vector3d(-3, 7, 0.5)).onBoundary);
  CHECK_FALSE(qg.closest(Eigen::Vector3d(9.2, 10.1, 0.5)).onBoundary);
  CHECK(qg.vertexNormals()(0, 2) != 0);
  CHECK_THROWS_AS(ClosestPointQuery<double>(PointMatrix<double>(), TriangleMatrix()), InvalidArgument);
}

TEST_CASE("Umeyama recovers a similarity; rigid ICP recovers a rigid motion", "[registration][rigid]") {
  const Mesh face = loadFace();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(1.5, -2, 0.7);
  SimilarityTransform<double> T;
  T.rotation = R;
  T.translation = t;
  T.scale = 1.3;
  const PointMatrix<double> moved = T.apply(face.vertices);
  const auto est = umeyamaTransform<double>(face.vertices, moved, true);
  CHECK((est.rotation - R).norm() < 1e-10);
  CHECK(est.scale == Approx(1.3).epsilon(1e-12));
  CHECK((est.translation - t).norm() < 1e-9);
  // mirrored data still yields a proper rotation
  PointMatrix<double> mirrored = face.vertices;
  mirrored.col(0) *= -1;
  CHECK(umeyamaTransform<double>(face.vertices, mirrored, false).rotation.determinant() == Approx(1.0));
  CHECK_THROWS_AS(umeyamaTransform<double>(face.vertices.topRows(2), moved.topRows(2), false), InvalidArgument);

  // rigid ICP from a small perturbation: target = moved face (mesh), source = original vertices
  T.scale = 1.0;
  T.rotation = Eigen::AngleAxisd(0.12, Eigen::Vector3d(0, 1, 0)).toRotationMatrix();
  T.translation = Eigen::Vector3d(0.4, 0.2, -0.3);
  const Mesh target = [&] { Mesh m = face; m.vertices = T.apply(face.vertices); return m; }();
  ClosestPointQuery<double> q(target.vertices, target.faces);
  RigidICPOptions o;
  o.trimFraction = 1.0;
  o.maxIterations = 200;
  const auto rep = rigidICP<double>(face.vertices, q, {}, o);
  const double err = std::sqrt((rep.transform.apply(face.vertices) - target.vertices).rowwise().squaredNorm().mean());
  CHECK(err < 1e-3);  // cm
}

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
