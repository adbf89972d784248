// ClosestPointQuery against brute force on the canonical face mesh (every triangle through
// closestPointOnTriangle) and on point clouds (nearest sample, tangent-plane projection,
// boundary flags).
#include <morphage/core/constants.hpp>
#include <morphage/core/random.hpp>
#include <morphage/geometry/closest_point.hpp>
#include <morphage/geometry/point_triangle.hpp>

#include <algorithm>
#include <cmath>

#include "geometry/geometry_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("ClosestPointQuery is exact against brute force, mesh and cloud", "[geometry][closest]") {
  const TriangleMesh<double> face = morphage_test::readObjTriangleMesh(morphage_test::dataPath("canonical_face.obj"));
  REQUIRE(face.numFaces() == 898);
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
  CHECK_FALSE(q.closestCompatible(front, Eigen::Vector3d(0, 0, -1), std::cos(kPi / 3), false, 1e300, 8).valid());
  CHECK(q.closestCompatible(front, Eigen::Vector3d(0, 0, 1), std::cos(kPi / 3), false, 1e300, 8).valid());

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

TEST_CASE("ClosestPointQuery: estimated cloud normals are turned to agree with a placed reference", "[geometry][closest]") {
  // A bowl-shaped open patch whose rim lies above its centroid: "away from the centroid" at the
  // outermost point (the rim) points up and out, so the propagated normals point up; a reference
  // surface whose normals point down (as a template placed on the patch says) flips the part.
  const int n = 30;
  PointMatrix<double> V(n * n, 3), refN(n * n, 3);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = -1 + 2.0 * i / (n - 1), y = -1 + 2.0 * j / (n - 1);
      V.row(j * n + i) << x, y, 0.4 * (x * x + y * y);
      refN.row(j * n + i) = Eigen::RowVector3d(0.8 * x, 0.8 * y, -1.0).normalized();  // the bowl's downward normals
    }
  ClosestPointQuery<double> q(V, TriangleMatrix(0, 3));
  const Eigen::Vector3d centre = V.row((n / 2) * n + n / 2).transpose();
  const double before = q.closest(centre).normal.z();
  CHECK(q.orientEstimatedNormals(V, refN) == (before > 0 ? 1 : 0));
  CHECK(q.closest(centre).normal.z() < -0.99);
  CHECK(q.orientEstimatedNormals(V, refN) == 0);  // already agrees
  // Given normals are the scan's own: never flipped.
  ClosestPointQuery<double> given(V, TriangleMatrix(0, 3), PointMatrix<double>(-refN));
  CHECK(given.orientEstimatedNormals(V, refN) == 0);
  CHECK(given.closest(centre).normal.z() > 0.99);
  CHECK_THROWS_AS(q.orientEstimatedNormals(V, PointMatrix<double>(3, 3)), InvalidArgument);
}
