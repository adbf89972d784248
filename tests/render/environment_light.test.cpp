// EnvironmentLight: a constant map gives pi L irradiance and L prefiltered radiance; SH
// irradiance agrees with brute-force integration of a smooth map (integrated here, per texel,
// from the map's own texels); the map orientation follows the convention.
#include <morphage/render/environment_light.hpp>

#include <cmath>
#include <random>

#include "support/test_support.hpp"

namespace {

Eigen::Vector3d envTestDirection(double u, double t) {  // issue convention, written out
  const double phi = 2 * morphage::kPi * u - morphage::kPi, th = morphage::kPi * t;
  return {std::sin(th) * std::sin(phi), std::cos(th), -std::sin(th) * std::cos(phi)};
}

morphage::Image<float> envTestSmoothMap(int W, int H) {
  morphage::Image<float> m(std::size_t(W), std::size_t(H), 3);
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      const Eigen::Vector3d d = envTestDirection((i + 0.5) / W, (j + 0.5) / H);
      const double sky = 1.0 + 0.8 * d.y() + 0.3 * d.x() * d.z();
      const double sun = 2.0 * std::exp(4.0 * (d.dot(Eigen::Vector3d(0.3, 0.6, 0.74).normalized()) - 1.0));
      m(std::size_t(i), std::size_t(j), 0) = float(sky + sun);
      m(std::size_t(i), std::size_t(j), 1) = float(0.8 * sky + 0.5 * sun);
      m(std::size_t(i), std::size_t(j), 2) = float(0.6 * sky + 0.2 * sun);
    }
  return m;
}

}  // namespace

TEST_CASE("EnvironmentLight: a constant map gives pi L irradiance and L specular", "[render][env]") {
  const Eigen::Vector3f L(0.25f, 0.5f, 2.0f);
  for (const auto& env : {morphage::EnvironmentLight::constant(L),
                          [&] {
                            morphage::Image<float> m(37, 11, 3);
                            for (std::size_t j = 0; j < 11; ++j)
                              for (std::size_t i = 0; i < 37; ++i)
                                for (std::size_t c = 0; c < 3; ++c) m(i, j, c) = L(Eigen::Index(c));
                            return morphage::EnvironmentLight(m.view());
                          }()}) {
    std::mt19937 rng(7);
    std::normal_distribution<float> g;
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3f n = Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized();
      const Eigen::Vector3f e = env.irradiance(n);
      for (int c = 0; c < 3; ++c) CHECK(e(c) == Approx(morphage::kPi * L(c)).epsilon(1e-6));
      for (const float m : {0.05f, 0.3f, 0.9f}) {
        const Eigen::Vector3f s = env.specular(n, m);
        for (int c = 0; c < 3; ++c) CHECK(s(c) == Approx(L(c)).epsilon(1e-5));
      }
    }
  }
}

TEST_CASE("EnvironmentLight: SH irradiance agrees with brute-force integration to 1%", "[render][env]") {
  const int W = 128, H = 64;
  const morphage::Image<float> map = envTestSmoothMap(W, H);
  const morphage::EnvironmentLight env(map.view());
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  double worst = 0;
  for (int k = 0; k < 60; ++k) {
    const Eigen::Vector3d n = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    // Brute force: each texel's radiance times integral of max(0, n.w) over the texel,
    // by 4 x 4 sub-texel midpoints with exact sub-solid angles.
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    for (int j = 0; j < H; ++j)
      for (int sj = 0; sj < 4; ++sj) {
        const double t0 = (j + sj / 4.0) / H, t1 = (j + (sj + 1) / 4.0) / H;
        const double dw = 2 * morphage::kPi / (4.0 * W) * (std::cos(morphage::kPi * t0) - std::cos(morphage::kPi * t1));
        for (int i = 0; i < W; ++i)
          for (int si = 0; si < 4; ++si) {
            const double c = n.dot(envTestDirection((i + (si + 0.5) / 4.0) / W, 0.5 * (t0 + t1)));
            if (c > 0)
              for (int ch = 0; ch < 3; ++ch) e(ch) += c * dw * map(std::size_t(i), std::size_t(j), std::size_t(ch));
          }
      }
    const Eigen::Vector3f sh = env.irradiance(n.cast<float>());
    for (int ch = 0; ch < 3; ++ch) worst = std::max(worst, std::abs(sh(ch) - e(ch)) / e(ch));
    // The class's own reference agrees with this one too.
    CHECK((env.irradianceBruteForce(n) - e).norm() < 1e-3 * e.norm());
  }
  INFO("worst relative SH error " << worst);
  CHECK(worst < 0.01);
  CHECK(worst > 1e-6);  // SH is an approximation here, not the same sum
}

TEST_CASE("EnvironmentLight: map orientation (+y top row, u = 0 at azimuth -pi from -z towards +x)", "[render][env]") {
  // Bright only in the top row: irradiance is largest for n = +y.
  morphage::Image<float> top(16, 8, 3, 0.0f);
  for (std::size_t i = 0; i < 16; ++i)
    for (std::size_t c = 0; c < 3; ++c) top(i, 0, c) = 1.0f;
  const morphage::EnvironmentLight et(top.view());
  CHECK(et.irradiance({0, 1, 0})(0) > 10 * et.irradiance({0, -1, 0})(0) + 1e-6f);
  // Bright column at u = 0.75 (azimuth pi/2 = +x); u = 0.5 is -z.
  morphage::Image<float> col(16, 8, 3, 0.0f);
  for (std::size_t j = 0; j < 8; ++j)
    for (std::size_t c = 0; c < 3; ++c) col(12, j, c) = 1.0f;
  const morphage::EnvironmentLight ec(col.view());
  CHECK(ec.irradiance({1, 0, 0})(0) > ec.irradiance({-1, 0, 0})(0));
  CHECK(ec.irradiance({1, 0, 0})(0) > ec.irradiance({0, 0, -1})(0));
  CHECK(ec.radiance({1, 0, 0})(0) > 0.4f);
  CHECK(ec.radiance({0, 0, -1})(0) == 0.0f);
  CHECK_THROWS_WITH(morphage::EnvironmentLight(morphage::Image<float>(4, 2, 1).view()), Catch::Contains("W x H x 3"));
}

