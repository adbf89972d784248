// Lights: directions towards the light, no falloff unless asked (then 1/d^2), spot cones with a
// hard edge at the half-angle, validation messages.
#include <morphage/render/light.hpp>

#include <cmath>

#include "support/test_support.hpp"

TEST_CASE("Light: directions, falloff, spot cone", "[render][light]") {
  Eigen::Vector3d l;
  double d;
  const morphage::Light dir = morphage::Light::directional({0, 3, 4});
  dir.towards({5, 5, 5}, l, d);
  CHECK(l.isApprox(Eigen::Vector3d(0, 0.6, 0.8)));
  CHECK(std::isinf(d));
  CHECK(dir.attenuation(l, d) == 1.0);
  morphage::Light p = morphage::Light::point({0, 0, 2});
  p.towards({0, 0, -1}, l, d);
  CHECK(d == Approx(3.0));
  CHECK(l.isApprox(Eigen::Vector3d(0, 0, 1)));
  CHECK(p.attenuation(l, d) == 1.0);
  p.falloff = true;
  CHECK(p.attenuation(l, d) == Approx(1.0 / 9.0));
  const morphage::Light s = morphage::Light::spot({0, 0, 2}, {0, 0, -1}, 10.0);
  const double a9 = 9.0 * morphage::kPi / 180, a11 = 11.0 * morphage::kPi / 180;
  s.towards({2 * std::tan(a9), 0, 0}, l, d);
  CHECK(s.attenuation(l, d) == 1.0);
  s.towards({2 * std::tan(a11), 0, 0}, l, d);
  CHECK(s.attenuation(l, d) == 0.0);
}

TEST_CASE("Light: validation", "[render][light]") {
  morphage::Light l = morphage::Light::spot({0, 0, 1}, {0, 0, -1}, 95.0);
  CHECK_THROWS_WITH(l.validate("light 2"), Catch::Contains("light 2") && Catch::Contains("cone_degrees"));
  l = morphage::Light::directional({0, 0, 0});
  CHECK_THROWS_WITH(l.validate(), Catch::Contains("direction is zero"));
  l = morphage::Light::directional({0, 0, 1}, -1.0f);
  CHECK_THROWS_WITH(l.validate(), Catch::Contains("intensity"));
  l = morphage::Light::directional({0, 0, 1});
  l.size = 95;
  CHECK_THROWS_WITH(l.validate(), Catch::Contains("angular diameter"));
  CHECK_NOTHROW(morphage::Light::point({1, 2, 3}).validate());
}
