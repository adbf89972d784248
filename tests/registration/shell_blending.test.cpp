// Shell blending (thesis 2.3-2.7): border distance and its logistic weight, normals of a geometry
// map and the view weight, the combined shell weights, and the per-vertex weighted mean.
#include <morphage/registration/shell_blending.hpp>

#include <Eigen/Core>

#include <cmath>

#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("Border distance, logistic border weight, view weight and shell weights (2.3-2.6)", "[registration][blend]") {
  // logistic border weight (2.3): 1/2 at d = o, monotone, -> 1 far inside
  Image<std::uint8_t> mask(30, 20, 1, 1);
  mask(10, 10) = 0;
  const Image<double> dist = borderDistance(mask.view());
  CHECK(dist(10, 10) == 0.0);
  CHECK(dist(0, 5) == 1.0);  // the map's edge counts as missing data
  const Image<double> a = logisticBorderWeight(dist, 3.0, 1.5);
  CHECK(a(13, 10) == Approx(0.5));
  CHECK(a(15, 10) > a(13, 10));
  CHECK(a(10, 10) == Approx(1.0 / (1.0 + std::exp(4.5))));
  // normals of a tilted plane z = 0.5 x and the view weight (2.4-2.6)
  Image<double> G(30, 20, 3, 0.0);
  for (std::size_t y = 0; y < 20; ++y)
    for (std::size_t x = 0; x < 30; ++x) {
      G(x, y, 0) = double(x);
      G(x, y, 1) = double(y);
      G(x, y, 2) = 0.5 * double(x);
    }
  const Image<double> N = geometryNormalMap<double>(G.view(), mask.view());
  const Eigen::Vector3d nExpected = Eigen::Vector3d(-0.5, 0, 1).normalized();
  CHECK(N(20, 5, 0) == Approx(nExpected(0)));
  CHECK(N(20, 5, 2) == Approx(nExpected(2)));
  const Image<double> b = viewWeight(N, Eigen::Vector3d(0, 0, 2));
  CHECK(b(20, 5) == Approx(nExpected(2)));
  CHECK(viewWeight(N, Eigen::Vector3d(0, 0, -1))(20, 5) == 0.0);
  ShellWeightOptions so;
  so.offset = 3;
  so.slope = 1.5;
  so.lambda1 = 2;
  so.lambda2 = 0.5;
  const Image<double> wgt = shellWeights<double>(G.view(), mask.view(), Eigen::Vector3d(0, 0, 1), so);
  CHECK(wgt(20, 5) == Approx(std::pow(a(20, 5), 2.0) * std::sqrt(nExpected(2))));
  CHECK(wgt(10, 10) == 0.0);
}

TEST_CASE("Shell blend is the per-vertex weighted mean (2.7)", "[registration][blend]") {
  PointMatrix<double> s0(3, 3), s1(3, 3);
  s0 << 0, 0, 0, 1, 1, 1, 2, 2, 2;
  s1 << 2, 0, 0, 1, 3, 1, 9, 9, 9;
  Eigen::VectorXd w0(3), w1(3);
  w0 << 1, 0.5, 0;
  w1 << 1, 1.5, 0;
  const PointMatrix<double> fb = PointMatrix<double>::Constant(3, 3, -1.0);
  const auto v = blendShells({s0, s1}, {w0, w1}, &fb);
  CHECK(v(0, 0) == Approx(1.0));
  CHECK(v(1, 1) == Approx((0.5 * 1 + 1.5 * 3) / 2.0));
  CHECK(v(2, 0) == -1.0);
  CHECK_THROWS_AS(blendShells({s0}, {w0, w1}), InvalidArgument);
  Eigen::VectorXd neg = w0;
  neg(0) = -1;
  CHECK_THROWS_AS(blendShells({s0, s1}, {neg, w1}), InvalidArgument);
}
