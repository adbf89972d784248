// BezierBand (thesis 5.1-5.4) against hand-evaluated points, finite differences, a dense polyline
// length, band coordinates, and a C1 fit to a traced polyline.
#include <morphage/core/constants.hpp>
#include <morphage/core/random.hpp>
#include <morphage/wrinkle/bezier_band.hpp>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <utility>

#include "support/test_support.hpp"

using namespace morphage;

namespace {

using Band = BezierBand<double>;

Band::Points pts(std::initializer_list<std::pair<double, double>> l) {
  Band::Points p;
  for (auto& q : l) p.emplace_back(q.first, q.second);
  return p;
}

}  // namespace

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
