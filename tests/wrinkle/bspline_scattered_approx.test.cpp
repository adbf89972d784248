// BSplineScatteredApprox (multilevel B-spline approximation): constants and smooth functions,
// refine-and-add against per-level fits, grid evaluation, derivatives by finite differences,
// vector values, weights, 3D and float.
#include <morphage/core/random.hpp>
#include <morphage/wrinkle/bspline_scattered_approx.hpp>

#include <Eigen/Core>

#include <cmath>

#include "support/test_support.hpp"

using namespace morphage;

namespace {

using BS2 = BSplineScatteredApprox<2, 1, double>;

double smooth(double x, double y) { return std::sin(x / 23.0) * std::cos(y / 31.0) + 0.002 * x; }

}  // namespace

TEST_CASE("BSplineScatteredApprox reproduces constants and fits smooth functions", "[wrinkle][bspline]") {
  Random rng(4);
  const int n = 4000;
  Eigen::MatrixXd P(n, 2), V(n, 1), C(n, 1);
  for (int i = 0; i < n; ++i) {
    P(i, 0) = 128 * rng.uniform();
    P(i, 1) = 96 * rng.uniform();
    V(i, 0) = smooth(P(i, 0), P(i, 1));
    C(i, 0) = 2.5;
  }
  // points exactly on the domain edges and corners (mba#21, #12)
  P.row(0) << 128, 96;
  P.row(1) << 0, 96;
  P.row(2) << 128, 0;
  P.row(3) << 64, 96;
  for (int i = 0; i < 4; ++i) V(i, 0) = smooth(P(i, 0), P(i, 1));
  BS2 c({0, 0}, {128, 96}, {1, 1}, 4);
  c.fit(P, C);
  // LWS levels are not exact for constants one by one; the multilevel residual vanishes
  REQUIRE(c.evaluate(Eigen::Vector2d(17, 33))[0] == Approx(2.5).margin(2e-3));
  REQUIRE(c.evaluate(Eigen::Vector2d(128, 96))[0] == Approx(2.5).margin(0.1));  // corner: few points reach it
  double prevRms = 1e9;
  for (int L : {2, 4, 6}) {
    BS2 b({0, 0}, {128, 96}, {1, 1}, L);
    const auto rep = b.fit(P, V);
    REQUIRE(rep.rmsPerLevel.size() == std::size_t(L));
    double se = 0;
    for (int k = 0; k < 500; ++k) {
      const double x = 128 * rng.uniform(), y = 96 * rng.uniform();
      const double e = b.evaluate(Eigen::Vector2d(x, y))[0] - smooth(x, y);
      se += e * e;
    }
    const double rms = std::sqrt(se / 500);
    INFO("levels " << L << " rms " << rms);
    REQUIRE(rms < prevRms);
    prevRms = rms;
  }
  REQUIRE(prevRms < 5e-3);
  BS2 b({0, 0}, {128, 96}, {1, 1}, 5);
  b.fit(P, V);
  REQUIRE(b.evaluate(Eigen::Vector2d(128, 96))[0] == Approx(smooth(128, 96)).margin(0.1));  // corner
  // outside by more than rounding is rejected
  Eigen::MatrixXd Q = P;
  Q(7, 0) = 128.5;
  REQUIRE_THROWS_AS(b.fit(Q, V), InvalidArgument);
  Q(7, 0) = 128 + 1e-12;  // rounding-level excess is clamped
  REQUIRE_NOTHROW(b.fit(Q, V));
}

TEST_CASE("BSplineScatteredApprox refine-and-add equals the sum of per-level fits", "[wrinkle][bspline]") {
  Random rng(8);
  const int n = 1500;
  Eigen::MatrixXd P(n, 2), V(n, 1);
  for (int i = 0; i < n; ++i) {
    P(i, 0) = 100 * rng.uniform();
    P(i, 1) = 60 * rng.uniform();
    V(i, 0) = smooth(P(i, 0), P(i, 1)) + 0.1 * rng.normal();
  }
  BS2 two({0, 0}, {100, 60}, {2, 1}, 2);
  two.fit(P, V);
  BS2 l0({0, 0}, {100, 60}, {2, 1}, 1), l1({0, 0}, {100, 60}, {4, 2}, 1);
  l0.fit(P, V);
  Eigen::MatrixXd R = V - l0.evaluate(P);
  l1.fit(P, R);
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector2d x(100 * rng.uniform(), 60 * rng.uniform());
    REQUIRE(two.evaluate(x)[0] == Approx(l0.evaluate(x)[0] + l1.evaluate(x)[0]).margin(1e-12));
  }
  // grid evaluation equals point evaluation
  const auto g = two.evaluateGrid({20, 12}, {0.5, 0.25}, {5.0, 5.0});
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 12; ++j)
      REQUIRE(g[std::size_t(i * 12 + j)] == Approx(two.evaluate(Eigen::Vector2d(0.5 + 5 * i, 0.25 + 5 * j))[0]).margin(1e-12));
  // derivatives against finite differences
  for (int k = 0; k < 30; ++k) {
    const Eigen::Vector2d x(5 + 90 * rng.uniform(), 5 + 50 * rng.uniform());
    const double h = 1e-5;
    const auto gr = two.gradient(x);
    const double fx = (two.evaluate(Eigen::Vector2d(x.x() + h, x.y()))[0] - two.evaluate(Eigen::Vector2d(x.x() - h, x.y()))[0]) / (2 * h);
    const double fy = (two.evaluate(Eigen::Vector2d(x.x(), x.y() + h))[0] - two.evaluate(Eigen::Vector2d(x.x(), x.y() - h))[0]) / (2 * h);
    REQUIRE(gr(0, 0) == Approx(fx).margin(1e-6));
    REQUIRE(gr(1, 0) == Approx(fy).margin(1e-6));
    const double fxx = (two.evaluate(Eigen::Vector2d(x.x() + 1e-3, x.y()))[0] - 2 * two.evaluate(x)[0] +
                        two.evaluate(Eigen::Vector2d(x.x() - 1e-3, x.y()))[0]) / 1e-6;
    REQUIRE(two.derivative(x, {2, 0})[0] == Approx(fxx).margin(1e-4));
  }
}

TEST_CASE("BSplineScatteredApprox: vector values, weights, 3D", "[wrinkle][bspline]") {
  Random rng(2);
  const int n = 800;
  Eigen::MatrixXd P(n, 2), V(n, 2);
  for (int i = 0; i < n; ++i) {
    P(i, 0) = 50 * rng.uniform();
    P(i, 1) = 50 * rng.uniform();
    V(i, 0) = smooth(P(i, 0), P(i, 1));
    V(i, 1) = std::cos(P(i, 0) / 9.0);
  }
  BSplineScatteredApprox<2, Eigen::Dynamic, double> vec({0, 0}, {50, 50}, {1, 1}, 4);
  vec.fit(P, V);
  BS2 a({0, 0}, {50, 50}, {1, 1}, 4), b({0, 0}, {50, 50}, {1, 1}, 4);
  a.fit(P, V.col(0));
  b.fit(P, V.col(1));
  const Eigen::Vector2d x(13.3, 41.7);
  REQUIRE(vec.channels() == 2);
  REQUIRE(vec.evaluate(x)[0] == Approx(a.evaluate(x)[0]).margin(1e-12));
  REQUIRE(vec.evaluate(x)[1] == Approx(b.evaluate(x)[0]).margin(1e-12));
  // A heavily weighted outlier pulls the surface further than an unweighted one.
  Eigen::MatrixXd W1 = V.col(0);
  W1(5, 0) += 3.0;
  Eigen::VectorXd w = Eigen::VectorXd::Ones(n);
  BS2 plain({0, 0}, {50, 50}, {1, 1}, 3), heavy({0, 0}, {50, 50}, {1, 1}, 3);
  plain.fit(P, W1);
  w[5] = 100;
  heavy.fit(P, W1, w);
  const Eigen::Vector2d p5 = P.row(5).transpose();
  REQUIRE(std::abs(heavy.evaluate(p5)[0] - W1(5, 0)) < std::abs(plain.evaluate(p5)[0] - W1(5, 0)));
  // 3D, scalar
  Eigen::MatrixXd P3(2000, 3), V3(2000, 1);
  for (int i = 0; i < 2000; ++i) {
    P3.row(i) << rng.uniform(), rng.uniform(), rng.uniform();
    V3(i, 0) = P3(i, 0) + 2 * P3(i, 1) * P3(i, 2);
  }
  P3.row(0) << 1, 1, 1;
  V3(0, 0) = 3;
  BSplineScatteredApprox<3, 1, double> b3({0, 0, 0}, {1, 1, 1}, {1, 1, 1}, 3);
  b3.fit(P3, V3);
  REQUIRE(b3.evaluate(Eigen::Vector3d(0.5, 0.5, 0.5))[0] == Approx(1.0).margin(0.05));
  const auto g3 = b3.evaluateGrid({3, 4, 5}, {0, 0, 0}, {0.5, 1.0 / 3, 0.25});
  REQUIRE(g3.size() == 60);
  REQUIRE(g3[std::size_t((1 * 4 + 2) * 5 + 3)] == Approx(b3.evaluate(Eigen::Vector3d(0.5, 2.0 / 3, 0.75))[0]).margin(1e-12));
  // float instantiation
  BSplineScatteredApprox<2, 1, float> bf({0.f, 0.f}, {50.f, 50.f}, {1, 1}, 3);
  bf.fit(P.cast<float>(), V.col(0).cast<float>());
  BS2 a3({0, 0}, {50, 50}, {1, 1}, 3);
  a3.fit(P, V.col(0));
  REQUIRE(double(bf.evaluate(Eigen::Vector2f(13.3f, 41.7f))[0]) == Approx(a3.evaluate(x)[0]).margin(1e-4));
  REQUIRE_THROWS_AS(BS2({0, 0}, {0, 1}, {1, 1}, 2), InvalidArgument);
  REQUIRE_THROWS_AS(BS2({0, 0}, {1, 1}, {0, 1}, 2), InvalidArgument);
}
