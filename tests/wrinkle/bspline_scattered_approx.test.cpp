// BezierBand, ParzenMap3D and BSplineScatteredApprox against analytic values, brute force and
// finite differences.
#include <morphage/core/random.hpp>
#include <morphage/wrinkle/bezier_band.hpp>
#include <morphage/wrinkle/bspline_scattered_approx.hpp>
#include <morphage/wrinkle/parzen_map3d.hpp>

#include <cmath>

#include "support/test_support.hpp"

using namespace morphage;
using Band = BezierBand<double>;
static const double kPi = 3.14159265358979323846;

static Band::Points pts(std::initializer_list<std::pair<double, double>> l) {
  Band::Points p;
  for (auto& q : l) p.emplace_back(q.first, q.second);
  return p;
}

TEST_CASE("BezierBand evaluates eq. 5.1-5.3 and its derivative matches finite differences", "[wrinkle][bezier]") {
  const Band b(pts({{0, 0}, {10, 20}, {30, 20}, {40, 0}, {50, -20}, {70, -10}, {80, 5}}), 6.0);
  REQUIRE(b.segments() == 2);
  REQUIRE(b.isC1(1e-12));
  // eq. 5.1 by hand on segment 0 at t = 0.3
  const double t = 0.3, u = 1 - t;
  const Eigen::Vector2d e = u * u * u * Eigen::Vector2d(0, 0) + 3 * u * u * t * Eigen::Vector2d(10, 20) +
                            3 * u * t * t * Eigen::Vector2d(30, 20) + t * t * t * Eigen::Vector2d(40, 0);
  REQUIRE((b.point(0.3) - e).norm() < 1e-12);
  REQUIRE((b.point(2.0) - Eigen::Vector2d(80, 5)).norm() < 1e-12);
  Random rng(11);
  for (int k = 0; k < 50; ++k) {
    const double s = 0.01 + 1.98 * rng.uniform();
    const double h = 1e-6;
    const Eigen::Vector2d fd = (b.point(s + h) - b.point(s - h)) / (2 * h);
    REQUIRE((fd - b.derivative(s)).norm() < 1e-5 * (1 + fd.norm()));
    const Eigen::Vector2d n = b.normal(s);
    REQUIRE(std::abs(n.norm() - 1) < 1e-12);
    REQUIRE(std::abs(n.dot(b.derivative(s))) < 1e-9 * b.derivative(s).norm());
    const double a = b.angle(s);
    REQUIRE(a >= 0);
    REQUIRE(a < kPi);
    const Eigen::Vector2d d = b.derivative(s);
    REQUIRE(std::abs(std::sin(a) * d.x() - std::cos(a) * d.y()) < 1e-9 * d.norm());  // parallel
  }
}

TEST_CASE("BezierBand arc length and equidistant resampling", "[wrinkle][bezier]") {
  // Straight line with uneven control points: length = chord, yet the parameter is not uniform.
  const Band line(pts({{0, 0}, {1, 0}, {2, 0}, {30, 0}}));
  REQUIRE(line.length() == Approx(30).epsilon(1e-10));
  const auto r = line.resample(7);
  for (int i = 0; i < 7; ++i) REQUIRE(r[std::size_t(i)].x() == Approx(5.0 * i).margin(1e-8));
  // A quarter circle of radius 100 from the standard Bezier approximation (error 2.7e-4 R).
  const double k = 0.5522847498 * 100;
  const Band arc(pts({{100, 0}, {100, k}, {k, 100}, {0, 100}}));
  REQUIRE(arc.length() == Approx(kPi / 2 * 100).epsilon(3e-4));
  // Dense polyline sum as an independent length
  double poly = 0;
  Eigen::Vector2d prev = arc.point(0);
  for (int i = 1; i <= 200000; ++i) {
    const Eigen::Vector2d p = arc.point(double(i) / 200000);
    poly += (p - prev).norm();
    prev = p;
  }
  REQUIRE(arc.length() == Approx(poly).epsilon(1e-9));
  const auto ts = arc.resampleParameters(11);
  for (int i = 0; i < 11; ++i) REQUIRE(arc.arcLength(ts[std::size_t(i)]) == Approx(arc.length() * i / 10).margin(1e-7));
}

TEST_CASE("BezierBand band coordinates and band mesh (eq. 5.4)", "[wrinkle][bezier]") {
  const Band b(pts({{10, 10}, {30, 40}, {60, 40}, {90, 10}}), 8.0);
  for (double u : {0.0, 0.25, 0.5, 0.8, 1.0}) {
    const double t = b.parameterAtLength(u * b.length());
    REQUIRE((b.bandPoint(u, 0.5) - b.point(t)).norm() < 1e-9);
    REQUIRE((b.bandPoint(u, 1.0) - b.point(t)).norm() == Approx(4.0).epsilon(1e-9));
    REQUIRE((b.bandPoint(u, 1.0) - b.point(t)).dot(b.normal(t)) == Approx(4.0).epsilon(1e-9));
    REQUIRE((b.bandPoint(u, 0.0) - b.point(t)).dot(b.normal(t)) == Approx(-4.0).epsilon(1e-9));
  }
  const auto m = b.bandMesh(10, 4);
  REQUIRE(m.numVertices() == 55);
  REQUIRE(m.numFaces() == 80);
  m.validate();
  for (Eigen::Index i = 0; i < m.vertices.rows(); ++i) {
    const Eigen::Vector2d p = b.bandPoint(m.vertices(i, 0), m.vertices(i, 1));
    REQUIRE((p - Eigen::Vector2d(m.uvs(i, 0), m.uvs(i, 1))).norm() < 1e-9);
  }
  // Triangles keep one orientation in texture space (the band does not fold for this width).
  int pos = 0, neg = 0;
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
    const Eigen::Vector2d a = m.uvs.row(m.faces(f, 0)).transpose(), c1 = m.uvs.row(m.faces(f, 1)).transpose(),
                          c2 = m.uvs.row(m.faces(f, 2)).transpose();
    const double cr = (c1 - a).x() * (c2 - a).y() - (c1 - a).y() * (c2 - a).x();
    (cr > 0 ? pos : neg)++;
  }
  REQUIRE((pos == 0 || neg == 0));
}

TEST_CASE("BezierBand fits a C1 spline to a traced polyline", "[wrinkle][bezier]") {
  const Band truth(pts({{0, 0}, {20, 30}, {50, 30}, {70, 10}, {90, -10}, {110, 0}, {130, 20}}));
  const auto ts = truth.resampleParameters(60);
  Band::Points poly;
  for (double t : ts) poly.push_back(truth.point(t));
  const Band fit = Band::fitPolyline(poly, 2);
  REQUIRE(fit.segments() == 2);
  REQUIRE(fit.isC1(1e-9));
  REQUIRE((fit.point(0) - poly.front()).norm() < 1e-9);
  REQUIRE((fit.point(2) - poly.back()).norm() < 1e-9);
  double worst = 0;
  for (const auto& p : poly) {
    double best = 1e9;
    for (const auto& q : fit.resample(2000)) best = std::min(best, (p - q).norm());
    worst = std::max(worst, best);
  }
  REQUIRE(worst < 2.0);  // pixels, on a 150-pixel curve (chord-length vs the truth's parameter)
  REQUIRE(fit.length() == Approx(truth.length()).epsilon(0.01));
  // Degenerate inputs
  REQUIRE_THROWS_AS(Band::fitPolyline(Band::Points{Eigen::Vector2d(1, 1)}, 1), InvalidArgument);
  REQUIRE_THROWS_AS(Band(pts({{0, 0}, {1, 1}, {2, 2}})), InvalidArgument);
  REQUIRE_THROWS_AS(Band(pts({{0, 0}, {1, 1}, {2, 2}, {NAN, 3}})), InvalidArgument);
}

// ------------------------------------------------------------------------------------------
using Map = ParzenMap3D<float>;

static std::vector<Map::Sample> clusterSamples(int n, int W, int H, std::uint64_t seed) {
  Random rng(seed);
  std::vector<Map::Sample> s;
  for (int i = 0; i < n; ++i) {
    // a few clusters with coherent angles, some near the borders and near phi = 0 / pi
    const int c = int(rng.uniformInt(4));
    const double cu[4] = {0.25 * W, 0.6 * W, 0.05 * W, 0.8 * W}, cv[4] = {0.3 * H, 0.7 * H, 0.5 * H, 0.1 * H};
    const double cp[4] = {0.1, 1.2, 3.1, 2.0};
    s.push_back({cu[c] + rng.normal(0, 0.08 * W), cv[c] + rng.normal(0, 0.05 * H), cp[c] + rng.normal(0, 0.2)});
  }
  return s;
}

TEST_CASE("ParzenMap3D exact grid equals the formula; symmetry, periodicity, normalisation", "[wrinkle][parzen]") {
  const int W = 40, H = 30, A = 12;
  const auto s = clusterSamples(60, W, H, 5);
  const Map ex = Map::build(s, W, H, A, 3.0, 1.5, Map::Method::Exact);
  Random rng(99);
  for (int k = 0; k < 200; ++k) {
    const int i = int(rng.uniformInt(W)), j = int(rng.uniformInt(H)), l = int(rng.uniformInt(A));
    const double ref = Map::evaluateExact(s, W, A, 3.0, 1.5, i + 0.5, j + 0.5, (l + 0.5) * kPi / A);
    REQUIRE(double(ex(i, j, l)) == Approx(ref).epsilon(1e-5).margin(1e-12));
    // mirror: (W - u, v, pi - phi) lands on cell (W-1-i, j, A-1-l)
    REQUIRE(double(ex(W - 1 - i, j, A - 1 - l)) == Approx(double(ex(i, j, l))).epsilon(1e-5).margin(1e-12));
  }
  // A single sample near phi = 0 spreads into the last bins (period pi).
  const Map one = Map::build({{20, 15, 0.01}}, W, H, A, 3.0, 1.5, Map::Method::Exact);
  REQUIRE(double(one(20, 15, A - 1)) > 0.3 * double(one(20, 15, 0)));
  // Integral over the grid (cell volume 1 x 1 x pi/A) is 1 for samples far from the borders.
  const Map mid = Map::build({{20, 15, 0.7}, {17, 14, 2.9}}, W, H, A, 2.0, 1.5, Map::Method::Fast);
  double sum = 0;
  for (float x : mid.data()) sum += double(x);
  REQUIRE(sum * kPi / A == Approx(1.0).epsilon(1e-4));
}

TEST_CASE("ParzenMap3D fast path equals the formula to 1e-3 of its maximum everywhere", "[wrinkle][parzen]") {
  const int W = 96, H = 80, A = 18;
  for (double sigmaS : {2.0, 4.0, 10.0}) {
    const auto s = clusterSamples(400, W, H, std::uint64_t(sigmaS * 7));
    const Map fast = Map::build(s, W, H, A, sigmaS, 2.0);
    const Map ex = Map::build(s, W, H, A, sigmaS, 2.0, Map::Method::Exact);
    const double mx = double(ex.maximum());
    REQUIRE(mx > 0);
    double worst = 0;
    for (std::size_t k = 0; k < ex.data().size(); ++k)
      worst = std::max(worst, std::abs(double(fast.data()[k]) - double(ex.data()[k])));
    INFO("sigma_s " << sigmaS << " spacing " << fast.fastSpacing() << " worst/max " << worst / mx);
    REQUIRE(worst <= 1e-3 * mx);
    REQUIRE(worst <= Map::fastErrorBound(sigmaS, fast.fastSpacing(), 2.0) * mx + 1e-6 * mx);  // float rounding
  }
}

TEST_CASE("ParzenMap3D interpolation, kernel subtraction and HSV picture", "[wrinkle][parzen]") {
  const int W = 50, H = 40, A = 12;
  const auto s = clusterSamples(100, W, H, 3);
  Map m = Map::build(s, W, H, A, 3.0, 1.5);
  for (int i : {0, 7, 49})
    for (int j : {0, 13, 39})
      for (int l : {0, 5, 11})
        REQUIRE(m.interpolate(i + 0.5, j + 0.5, (l + 0.5) * kPi / A) == Approx(double(m(i, j, l))).epsilon(1e-6).margin(1e-12));
  // periodic in phi
  REQUIRE(m.interpolate(20.3, 11.7, 0.05) == Approx(m.interpolate(20.3, 11.7, 0.05 + kPi)).epsilon(1e-9));
  // trilinear: midway between two cell centres along u is their mean
  REQUIRE(m.interpolate(11.0, 8.5, (3 + 0.5) * kPi / A) ==
          Approx(0.5 * (double(m(10, 8, 3)) + double(m(11, 8, 3)))).epsilon(1e-6));
  const double before = double(m(12, 12, 3));
  const float peak = m.maximum();
  m.subtractKernel(12.5, 12.5, (3 + 0.5) * kPi / A, 3.0, 1.5, double(peak) * 10);
  REQUIRE(double(m(12, 12, 3)) == 0.0);  // clamped
  for (float x : m.data()) REQUIRE(x >= 0.0f);
  Map z(W, H, A, 3.0, 1.5);
  z(5, 5, 2) = 1.0f;
  z.subtractKernel(5.5, 5.5, (2 + 0.5) * kPi / A, 3.0, 1.5, 0.25);
  REQUIRE(double(z(5, 5, 2)) == Approx(0.75).epsilon(1e-6));
  (void)before;
  const auto img = Map::build(s, W, H, A, 3.0, 1.5).hsvPicture();
  REQUIRE(img.width() == std::size_t(W));
  REQUIRE(img.height() == std::size_t(H));
  REQUIRE(img.channels() == 3);
  REQUIRE_THROWS_AS(Map::build({{NAN, 1, 1}}, W, H, A, 3, 1.5), InvalidArgument);
  REQUIRE_THROWS_AS(Map(0, 1, 1, 1, 1), InvalidArgument);
}

// ------------------------------------------------------------------------------------------
using BS2 = BSplineScatteredApprox<2, 1, double>;

static double smooth(double x, double y) { return std::sin(x / 23.0) * std::cos(y / 31.0) + 0.002 * x; }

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
