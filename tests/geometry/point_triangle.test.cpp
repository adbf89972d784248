// closestPointOnTriangle against an independent reference (plane projection, clamped segment
// projections), every Voronoi region, Eigen expressions and degenerate triangles.
#include <morphage/core/random.hpp>
#include <morphage/geometry/point_triangle.hpp>

#include <Eigen/Geometry>  // cross products in the reference

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "geometry/geometry_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using morphage_test::V3;

namespace {

/// Independent reference: project onto the plane; inside -> that point; else the best of the
/// three segments (each by clamped projection).
template <class S>
double referenceDistance2(const V3<S>& p, const V3<S>& a, const V3<S>& b, const V3<S>& c) {
  const Eigen::Vector3d P = p.template cast<double>(), A = a.template cast<double>(), B = b.template cast<double>(),
                        C = c.template cast<double>();
  const auto seg = [&](const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
    const Eigen::Vector3d d = y - x;
    const double l2 = d.squaredNorm();
    const double t = l2 > 0 ? std::clamp((P - x).dot(d) / l2, 0.0, 1.0) : 0.0;
    return (P - (x + t * d)).squaredNorm();
  };
  double best = std::min({seg(A, B), seg(B, C), seg(C, A)});
  const Eigen::Vector3d n = (B - A).cross(C - A);
  if (n.squaredNorm() > 1e-24) {
    const Eigen::Vector3d q = P - n * ((P - A).dot(n) / n.squaredNorm());
    const double s0 = (B - A).cross(q - A).dot(n), s1 = (C - B).cross(q - B).dot(n), s2 = (A - C).cross(q - C).dot(n);
    if (s0 >= 0 && s1 >= 0 && s2 >= 0) best = std::min(best, (P - q).squaredNorm());
  }
  return best;
}

template <class S>
V3<S> randomPoint(Random& r, double s = 1.0) {
  return V3<S>(S(r.uniform(-s, s)), S(r.uniform(-s, s)), S(r.uniform(-s, s)));
}

}  // namespace

TEMPLATE_TEST_CASE("closestPointOnTriangle matches an independent reference", "[geometry][point_triangle]", float,
                   double) {
  using S = TestType;
  Random rng(7);
  const double tol = std::is_same<S, float>::value ? 2e-5 : 1e-12;
  int regions[7] = {0, 0, 0, 0, 0, 0, 0};
  for (int it = 0; it < 4000; ++it) {
    const V3<S> a = randomPoint<S>(rng), b = randomPoint<S>(rng), c = randomPoint<S>(rng), p = randomPoint<S>(rng, 2.0);
    const auto r = closestPointOnTriangle(p, a, b, c);
    ++regions[int(r.region)];
    const double ref = referenceDistance2(p, a, b, c);
    REQUIRE(double(r.squaredDistance) == Approx(ref).margin(tol).epsilon(tol));
    // The point is the barycentric combination, the weights a partition of unity.
    REQUIRE(r.barycentric.minCoeff() >= S(0));
    REQUIRE(double(r.barycentric.sum()) == Approx(1.0).margin(tol));
    const V3<S> q = r.barycentric(0) * a + r.barycentric(1) * b + r.barycentric(2) * c;
    REQUIRE((q - r.point).norm() <= S(10 * tol + 1e-6));
    REQUIRE(double((p - r.point).squaredNorm()) == Approx(double(r.squaredDistance)).margin(tol));
  }
  // Random configurations reach every Voronoi region.
  for (int k = 0; k < 7; ++k) CHECK(regions[k] > 0);
}

TEST_CASE("closestPointOnTriangle: regions, exact cases and degenerate triangles", "[geometry][point_triangle]") {
  using V = Eigen::Vector3d;
  const V a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  auto r = closestPointOnTriangle(V(0.25, 0.25, 2.0), a, b, c);
  CHECK(r.region == TriangleRegion::Face);
  CHECK(r.squaredDistance == Approx(4.0));
  CHECK(r.barycentric.isApprox(V(0.5, 0.25, 0.25)));
  r = closestPointOnTriangle(V(-1, -1, 0), a, b, c);
  CHECK(r.region == TriangleRegion::VertexA);
  CHECK(r.squaredDistance == Approx(2.0));
  r = closestPointOnTriangle(V(2, -1, 0), a, b, c);
  CHECK(r.region == TriangleRegion::VertexB);
  r = closestPointOnTriangle(V(-0.5, 3, 1), a, b, c);
  CHECK(r.region == TriangleRegion::VertexC);
  r = closestPointOnTriangle(V(0.5, -2, 0), a, b, c);
  CHECK(r.region == TriangleRegion::EdgeAB);
  CHECK(r.point.isApprox(V(0.5, 0, 0)));
  r = closestPointOnTriangle(V(-3, 0.5, 0), a, b, c);
  CHECK(r.region == TriangleRegion::EdgeCA);
  CHECK(r.barycentric.isApprox(V(0.5, 0, 0.5)));
  r = closestPointOnTriangle(V(1, 1, 0), a, b, c);
  CHECK(r.region == TriangleRegion::EdgeBC);
  CHECK(r.squaredDistance == Approx(0.5));

  // Eigen expressions (rows of a vertex matrix) go through the MatrixBase overload.
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> P(4, 3);
  P << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0.25, 0.25, 2.0;
  const auto rx = closestPointOnTriangle(P.row(3).transpose(), P.row(0).transpose(), P.row(1).transpose(),
                                         P.row(2).transpose());
  CHECK(rx.squaredDistance == Approx(4.0));
  CHECK(rx.region == TriangleRegion::Face);

  // Degenerate: collinear and coincident corners give finite, exact segment/point distances.
  const auto d = closestPointOnTriangle(V(0.5, 1, 0), V(0, 0, 0), V(1, 0, 0), V(2, 0, 0));
  CHECK(std::isfinite(d.squaredDistance));
  CHECK(d.squaredDistance == Approx(1.0));
  CHECK(d.barycentric.allFinite());
  CHECK(d.point.isApprox(V(0.5, 0, 0)));
  const auto e = closestPointOnTriangle(V(1, 2, 2), V(1, 1, 1), V(1, 1, 1), V(1, 1, 1));
  CHECK(e.squaredDistance == Approx(2.0));
  CHECK(e.point.isApprox(V(1, 1, 1)));
  CHECK(e.barycentric.sum() == Approx(1.0));
}
