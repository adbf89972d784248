// sampleSurface: deterministic for a seed, area-proportional face choice, uniform density inside
// faces and on a sphere (Archimedes' bands).
#include <morphage/adaptors/eigen_mesh.hpp>
#include <morphage/adaptors/vector_mesh.hpp>
#include <morphage/core/random.hpp>
#include <morphage/geometry/surface_sampling.hpp>

#include <Eigen/Geometry>  // surface_sampling.hpp uses cross() without including it

#include <algorithm>

#include "geometry/geometry_support.hpp"
#include "geometry/shapes.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using morphage_test::V3;

TEMPLATE_TEST_CASE("sampleSurface: deterministic, area-proportional, uniform inside faces", "[geometry][sampling]",
                   float, double) {
  using S = TestType;
  // Two triangles with areas 1 and 3 plus a zero-area one that must never be picked.
  VectorMesh<S> m;
  m.points = {{0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {0, 0, 1}, {3, 0, 1}, {0, 2, 1}, {5, 5, 5}, {6, 6, 6}, {7, 7, 7}};
  m.triangles = {{0, 1, 2}, {6, 7, 8}, {3, 4, 5}};
  const std::size_t n = 40000;
  const auto s1 = sampleSurface(m, n, std::uint64_t(99));
  const auto s2 = sampleSurface(m, n, std::uint64_t(99));
  const auto s3 = sampleSurface(m, n, std::uint64_t(100));
  CHECK(s1.points == s2.points);
  CHECK(s1.faces == s2.faces);
  CHECK(!(s1.faces == s3.faces));
  std::size_t big = 0;
  Eigen::Vector3d meanBig = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const int f = s1.faces(Eigen::Index(i));
    REQUIRE(f != 1);
    const auto w = s1.barycentric.row(Eigen::Index(i));
    REQUIRE(w.minCoeff() >= S(0));
    REQUIRE(double(w.sum()) == Approx(1.0).margin(1e-6));
    V3<S> p = V3<S>::Zero();
    for (int k = 0; k < 3; ++k) {
      const auto& q = m.points[std::size_t(m.triangles[std::size_t(f)][std::size_t(k)])];
      p += w(k) * V3<S>(q[0], q[1], q[2]);
    }
    REQUIRE((p - s1.points.row(Eigen::Index(i)).transpose()).norm() < 1e-5);
    if (f == 2) {
      ++big;
      meanBig += s1.points.row(Eigen::Index(i)).transpose().template cast<double>();
    }
  }
  // Binomial: p = 3/4, sd = sqrt(p(1-p)/n) = 0.0022; allow 5 sd.
  CHECK(double(big) / n == Approx(0.75).margin(0.011));
  // Uniform density inside a triangle has the centroid as its mean (sd of a coordinate / sqrt(n)).
  meanBig /= double(big);
  CHECK((meanBig - Eigen::Vector3d(1.0, 2.0 / 3.0, 1.0)).norm() < 0.02);
  CHECK_THROWS_AS(sampleSurface(VectorMesh<S>{{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}, {{0, 1, 2}}}, 5, std::uint64_t(1)),
                  InvalidArgument);
  CHECK(sampleSurface(VectorMesh<S>{{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}, {{0, 1, 2}}}, 0, std::uint64_t(1)).points.rows() == 0);
}

TEST_CASE("sampleSurface on a sphere is uniform by area (hemisphere and band fractions)", "[geometry][sampling]") {
  const auto s = morphage_test::uvSphere<double>(32, 64);
  Eigen::MatrixXd V = s.vertices;
  Eigen::MatrixXi F = s.faces.cast<int>();
  const auto view = makeEigenMeshView(V, F);
  Random rng(3);
  const auto samples = sampleSurface(view, 50000, rng);
  // On a sphere, z is uniform in [-1, 1] (Archimedes): check the 4 quartile bands.
  int bands[4] = {0, 0, 0, 0};
  for (Eigen::Index i = 0; i < samples.points.rows(); ++i) {
    const double z = samples.points(i, 2) / samples.points.row(i).norm();
    bands[std::min(3, int((z + 1) * 2))]++;
  }
  for (int b : bands) CHECK(b / 50000.0 == Approx(0.25).margin(0.01));
}
