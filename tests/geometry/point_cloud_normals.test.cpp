// Point-cloud normals (geometry/point_cloud_normals.hpp): PCA normals of a sphere point outwards,
// an open patch is oriented consistently, its border is flagged, the spacing is right.
#include <morphage/core/random.hpp>
#include <morphage/geometry/point_cloud_normals.hpp>

#include <algorithm>

#include "support/test_support.hpp"

TEST_CASE("estimatePointCloudNormals: sphere outwards, plane patch consistent with a boundary", "[geometry][cloud]") {
  morphage::Random rng(2);
  const int n = 3000;
  morphage::PointMatrix<double> S(n, 3);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d p(rng.normal(), rng.normal(), rng.normal());
    S.row(i) = (2.0 * p.normalized()).transpose();
  }
  const auto sphere = morphage::estimatePointCloudNormals(S);
  double worst = 1;
  for (int i = 0; i < n; ++i) worst = std::min(worst, sphere.normals.row(i).dot(S.row(i).normalized()));
  CHECK(worst > 0.98);  // outwards, within a few degrees
  // Random points leave a few wide gaps by chance; a closed surface has no real boundary.
  CHECK(std::count(sphere.boundary.begin(), sphere.boundary.end(), 1) < n / 50);

  // A 40 x 40 grid of spacing 0.1 on z = 0: one orientation everywhere, spacing 0.5 * ~0.12.
  morphage::PointMatrix<double> G(1600, 3);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) G.row(y * 40 + x) << 0.1 * x, 0.1 * y, 0.0;
  const auto plane = morphage::estimatePointCloudNormals(G);
  const double z0 = plane.normals(0, 2);
  CHECK(std::abs(z0) > 0.999);
  for (int i = 0; i < 1600; ++i) CHECK(plane.normals(i, 2) * z0 > 0.999);
  CHECK(plane.boundary[0] == 1);           // a corner
  CHECK(plane.boundary[20 * 40 + 20] == 0);  // the middle
  CHECK(plane.spacing[20 * 40 + 20] == Approx(0.0812).epsilon(0.05));  // half the mean distance to 15 grid neighbours
  CHECK_THROWS_AS(morphage::estimatePointCloudNormals(G, {2, 1.0}), morphage::InvalidArgument);
}

TEST_CASE("estimatePointCloudNormals: connected parts are numbered and oriented on their own", "[geometry][cloud]") {
  // Two grids far apart (z = 0 and z = 5): two parts of the neighbour graph, each consistent.
  morphage::PointMatrix<double> G(800, 3);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) {
      G.row(y * 20 + x) << 0.1 * x, 0.1 * y, 0.0;
      G.row(400 + y * 20 + x) << 0.1 * x, 0.1 * y, 5.0;
    }
  const auto est = morphage::estimatePointCloudNormals(G);
  REQUIRE(est.component.size() == 800);
  const int a = est.component[0], b = est.component[400];
  CHECK(a != b);
  for (int i = 0; i < 400; ++i) {
    CHECK(est.component[std::size_t(i)] == a);
    CHECK(est.component[std::size_t(400 + i)] == b);
    CHECK(est.normals(i, 2) * est.normals(0, 2) > 0.999);
    CHECK(est.normals(400 + i, 2) * est.normals(400, 2) > 0.999);
  }
  CHECK(*std::max_element(est.component.begin(), est.component.end()) == 1);
}
