/// \file point_triangle.hpp
/// Exact closest point on one triangle to a query point (Ericson, "Real-Time Collision
/// Detection", 5.1.5): Voronoi-region tests on the vertices, then edges, then the face, with no
/// square roots and no projection onto the plane first. Degenerate (zero-area) triangles fall back
/// to the closest point on their three edges, so the result is always finite for finite input.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <type_traits>

namespace morphage {

/// Which feature of the triangle (a, b, c) the closest point lies on.
enum class TriangleRegion : std::uint8_t {
  VertexA,  ///< barycentric (1, 0, 0)
  VertexB,  ///< barycentric (0, 1, 0)
  VertexC,  ///< barycentric (0, 0, 1)
  EdgeAB,   ///< on the open edge a-b (w_c = 0)
  EdgeBC,   ///< on the open edge b-c (w_a = 0)
  EdgeCA,   ///< on the open edge c-a (w_b = 0)
  Face      ///< strictly inside the triangle
};

/// Result of closestPointOnTriangle.
template <class S>
struct TriangleClosestPoint {
  Eigen::Matrix<S, 3, 1> point;        ///< the closest point q on the triangle
  Eigen::Matrix<S, 3, 1> barycentric;  ///< (w_a, w_b, w_c), non-negative, summing to 1: q = w_a a + w_b b + w_c c
  S squaredDistance;                   ///< |p - q|^2, in squared input units
  TriangleRegion region;               ///< the feature q lies on
};

/// Parameter t in [0, 1] from a of the point on segment a-b closest to p. Degenerate segments
/// (a == b) give 0.
template <class S>
inline S closestParamOnSegment(const Eigen::Matrix<S, 3, 1>& p, const Eigen::Matrix<S, 3, 1>& a,
                               const Eigen::Matrix<S, 3, 1>& b) {
  const Eigen::Matrix<S, 3, 1> ab = b - a;
  const S len2 = ab.squaredNorm();
  if (!(len2 > S(0))) return S(0);
  S t = (p - a).dot(ab) / len2;
  if (t < S(0)) t = S(0);
  if (t > S(1)) t = S(1);
  return t;
}

namespace detail {

/// Fallback for zero-area triangles: the best of the three edges.
template <class S>
TriangleClosestPoint<S> closestPointOnDegenerateTriangle(const Eigen::Matrix<S, 3, 1>& p,
                                                         const Eigen::Matrix<S, 3, 1>& a,
                                                         const Eigen::Matrix<S, 3, 1>& b,
                                                         const Eigen::Matrix<S, 3, 1>& c) {
  using V = Eigen::Matrix<S, 3, 1>;
  const S t0 = closestParamOnSegment(p, a, b), t1 = closestParamOnSegment(p, b, c),
          t2 = closestParamOnSegment(p, c, a);
  const V w[3] = {V(S(1) - t0, t0, S(0)), V(S(0), S(1) - t1, t1), V(t2, S(0), S(1) - t2)};
  TriangleClosestPoint<S> best{};
  for (int k = 0; k < 3; ++k) {
    const V q = w[k](0) * a + w[k](1) * b + w[k](2) * c;
    const S d2 = (p - q).squaredNorm();
    if (k == 0 || d2 < best.squaredDistance) best = {q, w[k], d2, TriangleRegion::Face};
  }
  // Name the feature from the weights (an end point is a vertex).
  const V& bw = best.barycentric;
  if (bw(0) == S(1)) best.region = TriangleRegion::VertexA;
  else if (bw(1) == S(1)) best.region = TriangleRegion::VertexB;
  else if (bw(2) == S(1)) best.region = TriangleRegion::VertexC;
  else if (bw(2) == S(0)) best.region = TriangleRegion::EdgeAB;
  else if (bw(0) == S(0)) best.region = TriangleRegion::EdgeBC;
  else best.region = TriangleRegion::EdgeCA;
  return best;
}
}  // namespace detail

/// Exact closest point on triangle (a, b, c) to p, with its barycentric coordinates, squared
/// distance and Voronoi region. O(1), no allocation, thread-safe. All inputs are 3-vectors in the
/// same units; the caller guarantees they are finite (the mesh-level entry points validate).
template <class S>
TriangleClosestPoint<S> closestPointOnTriangle(const Eigen::Matrix<S, 3, 1>& p, const Eigen::Matrix<S, 3, 1>& a,
                                               const Eigen::Matrix<S, 3, 1>& b, const Eigen::Matrix<S, 3, 1>& c) {
  using V = Eigen::Matrix<S, 3, 1>;
  const V ab = b - a, ac = c - a, ap = p - a;
  const auto make = [&p](const V& q, S wa, S wb, S wc, TriangleRegion r) {
    return TriangleClosestPoint<S>{q, V(wa, wb, wc), (p - q).squaredNorm(), r};
  };

  // Vertex region A.
  const S d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= S(0) && d2 <= S(0)) return make(a, S(1), S(0), S(0), TriangleRegion::VertexA);

  // Vertex region B.
  const V bp = p - b;
  const S d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= S(0) && d4 <= d3) return make(b, S(0), S(1), S(0), TriangleRegion::VertexB);

  // Edge region AB.
  const S vc = d1 * d4 - d3 * d2;
  if (vc <= S(0) && d1 >= S(0) && d3 <= S(0)) {
    const S den = d1 - d3;
    if (den > S(0)) {
      const S v = d1 / den;
      return make(a + v * ab, S(1) - v, v, S(0), TriangleRegion::EdgeAB);
    }
  }

  // Vertex region C.
  const V cp = p - c;
  const S d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= S(0) && d5 <= d6) return make(c, S(0), S(0), S(1), TriangleRegion::VertexC);

  // Edge region AC.
  const S vb = d5 * d2 - d1 * d6;
  if (vb <= S(0) && d2 >= S(0) && d6 <= S(0)) {
    const S den = d2 - d6;
    if (den > S(0)) {
      const S w = d2 / den;
      return make(a + w * ac, S(1) - w, S(0), w, TriangleRegion::EdgeCA);
    }
  }

  // Edge region BC.
  const S va = d3 * d6 - d5 * d4;
  if (va <= S(0) && (d4 - d3) >= S(0) && (d5 - d6) >= S(0)) {
    const S den = (d4 - d3) + (d5 - d6);
    if (den > S(0)) {
      const S w = (d4 - d3) / den;
      return make(b + w * (c - b), S(0), S(1) - w, w, TriangleRegion::EdgeBC);
    }
  }

  // Face region; va + vb + vc = |ab x ac|^2 * (something positive) vanishes only for degenerate
  // triangles, where the edge fallback is exact.
  const S sum = va + vb + vc;
  if (!(sum > S(0)) || !(va >= S(0) && vb >= S(0) && vc >= S(0)))
    return detail::closestPointOnDegenerateTriangle<S>(p, a, b, c);
  const S v = vb / sum, w = vc / sum;
  return make(a + ab * v + ac * w, S(1) - v - w, v, w, TriangleRegion::Face);
}

/// Overload for Eigen expressions (`V.row(i).transpose()`, `Map`s, blocks): evaluates the four
/// 3-vectors and calls the version above. All four must share one scalar type.
template <class DP, class DA, class DB, class DC>
TriangleClosestPoint<typename DP::Scalar> closestPointOnTriangle(const Eigen::MatrixBase<DP>& p,
                                                                 const Eigen::MatrixBase<DA>& a,
                                                                 const Eigen::MatrixBase<DB>& b,
                                                                 const Eigen::MatrixBase<DC>& c) {
  using S = typename DP::Scalar;
  static_assert(std::is_same<S, typename DA::Scalar>::value && std::is_same<S, typename DB::Scalar>::value &&
                    std::is_same<S, typename DC::Scalar>::value,
                "morphage::closestPointOnTriangle: p, a, b and c must have the same scalar type");
  using V = Eigen::Matrix<S, 3, 1>;
  return closestPointOnTriangle<S>(V(p), V(a), V(b), V(c));
}

/// Squared distance from p to triangle (a, b, c); see closestPointOnTriangle.
template <class S>
S pointTriangleSquaredDistance(const Eigen::Matrix<S, 3, 1>& p, const Eigen::Matrix<S, 3, 1>& a,
                               const Eigen::Matrix<S, 3, 1>& b, const Eigen::Matrix<S, 3, 1>& c) {
  return closestPointOnTriangle<S>(p, a, b, c).squaredDistance;
}

}  // namespace morphage
