// BRDF terms against their defining properties: the Beckmann distribution is normalised
// (integral of D(h) (n.h) over the hemisphere = 1, integrated numerically here), Schlick's F is
// F0 at normal incidence and 1 at grazing, Cook-Torrance G is 1 at normal incidence and never
// above 1, S vanishes where n.l <= 0, Blinn-Phong is ks (n.h)^s, names parse.
#include <morphage/render/brdf.hpp>

#include <cmath>

#include "support/test_support.hpp"

TEST_CASE("BRDF: Beckmann D integrates to 1 against n.h", "[render][brdf]") {
  for (const double m : {0.1, 0.3, 0.6}) {
    // Integral over theta in [0, pi/2) of D(cos t) cos t sin t dt * 2 pi (midpoint rule).
    const int n = 200000;
    double s = 0;
    for (int k = 0; k < n; ++k) {
      const double t = (k + 0.5) / n * morphage::kPi / 2;
      s += morphage::detail::beckmannD(std::cos(t), m) * std::cos(t) * std::sin(t);
    }
    s *= 2 * morphage::kPi * (morphage::kPi / 2) / n;
    CHECK(s == Approx(1.0).epsilon(1e-4));
  }
}

TEST_CASE("BRDF: Schlick F, Cook-Torrance G, Torrance-Sparrow S", "[render][brdf]") {
  morphage::Material mat;
  mat.ior = 1.5f;
  CHECK(mat.f0() == Approx(0.04));
  CHECK(morphage::detail::schlickF(1.0, 0.04) == Approx(0.04));
  CHECK(morphage::detail::schlickF(0.0, 0.04) == Approx(1.0));
  CHECK(morphage::detail::cookTorranceG(1.0, 1.0, 1.0, 1.0) == 1.0);
  for (double a = 0.05; a < 1.5; a += 0.1) {
    const Eigen::Vector3d n(0, 0, 1), l(std::sin(a), 0, std::cos(a)), v(-std::sin(0.7 * a), 0.1, std::cos(0.7 * a));
    const Eigen::Vector3d h = (l + v).normalized();
    const double G = morphage::detail::cookTorranceG(n.dot(h), n.dot(v.normalized()), n.dot(l), v.normalized().dot(h));
    CHECK(G <= 1.0);
    CHECK(G > 0.0);
  }
  // Mirror configuration with normal incidence: S = ks D(1) F0 / 4 = ks F0 / (4 pi m^2).
  mat.brdf = morphage::BRDF::TorranceSparrow;
  mat.roughness = 0.3f;
  mat.specular = 0.7f;
  const Eigen::Vector3d z(0, 0, 1);
  CHECK(morphage::specularTerm(mat, z, z, z) == Approx(0.7 * 0.04 / (4 * morphage::kPi * 0.09)).epsilon(1e-6));
  // Below the horizon: nothing.
  CHECK(morphage::specularTerm(mat, z, Eigen::Vector3d(0, 0.1, -1).normalized(), z) == 0.0);
  CHECK(morphage::reflectedFactor(mat, 0.5, z, Eigen::Vector3d(0, 0.1, -1).normalized(), z) == 0.0);
  // Blinn-Phong: ks (n.h)^s.
  mat.brdf = morphage::BRDF::Phong;
  mat.shininess = 20.0f;
  const Eigen::Vector3d l = Eigen::Vector3d(0.3, 0, 1).normalized(), v = Eigen::Vector3d(-0.1, 0.2, 1).normalized();
  const double nh = z.dot((l + v).normalized());
  CHECK(morphage::specularTerm(mat, z, l, v) == Approx(double(mat.specular) * std::pow(nh, 20.0)).epsilon(1e-12));
  CHECK(morphage::reflectedFactor(mat, 0.5, z, l, v) == Approx(0.5 * l.z() + double(mat.specular) * std::pow(nh, 20.0)).epsilon(1e-12));
  mat.brdf = morphage::BRDF::Lambert;
  CHECK(morphage::specularTerm(mat, z, l, v) == 0.0);
  // Float and double agree.
  mat.brdf = morphage::BRDF::TorranceSparrow;
  CHECK(double(morphage::specularTerm<float>(mat, z.cast<float>(), l.cast<float>(), v.cast<float>())) ==
        Approx(morphage::specularTerm(mat, z, l, v)).epsilon(1e-5));
}

TEST_CASE("BRDF: names, validation, roughness-exponent mapping", "[render][brdf]") {
  for (const auto b : {morphage::BRDF::Lambert, morphage::BRDF::Phong, morphage::BRDF::TorranceSparrow})
    CHECK(morphage::parseBRDF(morphage::brdfName(b)) == b);
  CHECK_THROWS_AS(morphage::parseBRDF("ward"), morphage::InvalidArgument);
  morphage::Material m;
  m.ior = 0.5f;
  CHECK_THROWS_WITH(m.validate(), Catch::Contains("ior"));
  m = morphage::Material();
  m.albedo.x() = -1;
  CHECK_THROWS_WITH(m.validate(), Catch::Contains("albedo"));
  CHECK(morphage::roughnessOfPhongExponent(morphage::phongExponentOfRoughness(0.3f)) == Approx(0.3f));
}
