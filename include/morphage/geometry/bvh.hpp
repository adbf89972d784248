/// \file bvh.hpp
/// Bounding volume hierarchy over triangles for ray casting: closest hit (visibility, picking,
/// texture extraction) and any hit (shadow rays). Built top-down with the binned surface-area
/// heuristic, stored as a flat depth-first node array, then collapsed into four-wide nodes whose
/// child boxes are single precision (rounded outwards) so one node visit tests four boxes in a
/// few vector instructions; triangles stay in the scalar type S, and the float box test is made
/// conservative (see traverseWide), so results equal the brute-force answer exactly. Queries are
/// const, allocation-free and safe to run from many threads at once.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "morphage/core/parallel_for.hpp"
#include "morphage/geometry/mesh_arrays.hpp"

namespace morphage {

namespace detail {

/// Four floats with the few lane-wise operations the wide BVH needs: SSE where the target has it,
/// plain arrays elsewhere (same results: every operation is a single IEEE operation per lane).
struct BVHFloat4 {
#if defined(__SSE2__)
  __m128 v;
  static BVHFloat4 load(const float* p) { return {_mm_load_ps(p)}; }
  static BVHFloat4 all(float x) { return {_mm_set1_ps(x)}; }
  friend BVHFloat4 operator+(BVHFloat4 a, BVHFloat4 b) { return {_mm_add_ps(a.v, b.v)}; }
  friend BVHFloat4 operator-(BVHFloat4 a, BVHFloat4 b) { return {_mm_sub_ps(a.v, b.v)}; }
  friend BVHFloat4 operator*(BVHFloat4 a, BVHFloat4 b) { return {_mm_mul_ps(a.v, b.v)}; }
  BVHFloat4 abs() const { return {_mm_andnot_ps(_mm_set1_ps(-0.0f), v)}; }
  /// Each lane times the sign of the matching lane of s (sign-bit transfer).
  BVHFloat4 withSignOf(BVHFloat4 s) const { return {_mm_xor_ps(v, _mm_and_ps(s.v, _mm_set1_ps(-0.0f)))}; }
  /// Bit c set where lane c of a < b (false for NaN).
  friend int lessMask(BVHFloat4 a, BVHFloat4 b) { return _mm_movemask_ps(_mm_cmplt_ps(a.v, b.v)); }
  friend int lessEqualMask(BVHFloat4 a, BVHFloat4 b) { return _mm_movemask_ps(_mm_cmple_ps(a.v, b.v)); }
  /// Lane-wise max(a, b) and min(a, b) that return b where a is NaN.
  friend BVHFloat4 maxKeep(BVHFloat4 a, BVHFloat4 b) { return {_mm_max_ps(a.v, b.v)}; }
  friend BVHFloat4 minKeep(BVHFloat4 a, BVHFloat4 b) { return {_mm_min_ps(a.v, b.v)}; }
  void store(float* p) const { _mm_store_ps(p, v); }
#else
  float v[4];
  template <class Op>
  static BVHFloat4 map(BVHFloat4 a, BVHFloat4 b, Op op) {
    BVHFloat4 r;
    for (int c = 0; c < 4; ++c) r.v[c] = op(a.v[c], b.v[c]);
    return r;
  }
  static BVHFloat4 load(const float* p) { return {{p[0], p[1], p[2], p[3]}}; }
  static BVHFloat4 all(float x) { return {{x, x, x, x}}; }
  friend BVHFloat4 operator+(BVHFloat4 a, BVHFloat4 b) { return map(a, b, [](float x, float y) { return x + y; }); }
  friend BVHFloat4 operator-(BVHFloat4 a, BVHFloat4 b) { return map(a, b, [](float x, float y) { return x - y; }); }
  friend BVHFloat4 operator*(BVHFloat4 a, BVHFloat4 b) { return map(a, b, [](float x, float y) { return x * y; }); }
  BVHFloat4 abs() const { return map(*this, *this, [](float x, float) { return std::fabs(x); }); }
  BVHFloat4 withSignOf(BVHFloat4 s) const {
    return map(*this, s, [](float x, float y) { return std::signbit(y) ? -x : x; });
  }
  friend int lessMask(BVHFloat4 a, BVHFloat4 b) {
    int m = 0;
    for (int c = 0; c < 4; ++c) m |= (a.v[c] < b.v[c] ? 1 : 0) << c;
    return m;
  }
  friend int lessEqualMask(BVHFloat4 a, BVHFloat4 b) {
    int m = 0;
    for (int c = 0; c < 4; ++c) m |= (a.v[c] <= b.v[c] ? 1 : 0) << c;
    return m;
  }
  friend BVHFloat4 maxKeep(BVHFloat4 a, BVHFloat4 b) { return map(a, b, [](float x, float y) { return x > y ? x : y; }); }
  friend BVHFloat4 minKeep(BVHFloat4 a, BVHFloat4 b) { return map(a, b, [](float x, float y) { return x < y ? x : y; }); }
  void store(float* p) const {
    for (int c = 0; c < 4; ++c) p[c] = v[c];
  }
#endif
};

}  // namespace detail

/// A ray origin + t * direction, accepting hits with tMin < t <= tMax (t in units of |direction|).
template <class S>
struct Ray {
  Eigen::Matrix<S, 3, 1> origin = Eigen::Matrix<S, 3, 1>::Zero();
  Eigen::Matrix<S, 3, 1> direction = Eigen::Matrix<S, 3, 1>::UnitZ();  ///< need not be unit length
  S tMin = S(0);
  S tMax = std::numeric_limits<S>::infinity();
};

/// Result of a closest-hit query.
template <class S>
struct RayHit {
  S t = std::numeric_limits<S>::infinity();  ///< ray parameter of the hit
  std::int32_t face = -1;                    ///< original face index, -1 for a miss
  S u = S(0);                                ///< barycentric weight of corner 1
  S v = S(0);                                ///< barycentric weight of corner 2
  bool hit() const noexcept { return face >= 0; }
  /// (w0, w1, w2) = (1 - u - v, u, v).
  Eigen::Matrix<S, 3, 1> barycentric() const { return {S(1) - u - v, u, v}; }
};

/// Build parameters.
struct BVHOptions {
  int maxLeafSize = 4;  ///< leaves hold at most this many triangles unless splitting cannot help
  int bins = 16;        ///< SAH bins per axis
};

/// BVH over the triangles of a mesh (positions copied at construction; rebuild after moving
/// vertices). Build O(#F log #F); a query visits O(log #F) nodes on typical meshes.
template <class S>
class BVH {
public:
  using Vec3 = Eigen::Matrix<S, 3, 1>;

  /// Flattened node: children of an inner node are at index+1 and `offset`; a leaf holds
  /// triangles [offset, offset + count) of the BVH order.
  struct Node {
    S lo[3], hi[3];
    std::int32_t offset = 0;
    std::int32_t count = 0;  ///< 0 for inner nodes
    std::int32_t axis = 0;   ///< split axis of inner nodes (traversal order)
  };

  BVH() = default;

  /// Builds over any adapted mesh. Throws InvalidArgument for bad indices or non-finite vertices.
  template <class M, class = std::enable_if_t<is_mesh_v<M>>>
  explicit BVH(const M& mesh, const BVHOptions& options = {}) {
    const auto V = validatedVertices(mesh, "BVH");
    const auto F = validatedFaces(mesh, std::size_t(V.rows()), "BVH");
    build(V.template cast<S>(), F, options);
  }

  /// Builds from #V by 3 positions and #F by 3 indices (validated).
  BVH(const PointMatrix<S>& V, const TriangleMatrix& F, const BVHOptions& options = {}) {
    morphage::requireFinite(V, "BVH vertices");
    requireIndicesInRange(F, V.rows(), "BVH");
    build(V, F, options);
  }

  std::size_t numTriangles() const noexcept { return tris_.size(); }
  std::size_t numNodes() const noexcept { return nodes_.size(); }
  const std::vector<Node>& nodes() const noexcept { return nodes_; }
  /// Original face index of the i-th triangle in BVH order.
  const std::vector<std::int32_t>& triangleOrder() const noexcept { return order_; }
  /// Depth of the tree (1 for a single leaf, 0 when empty).
  int depth() const noexcept { return depth_; }
  /// Bounds of all triangles (empty box for an empty BVH).
  Eigen::AlignedBox<S, 3> bounds() const {
    Eigen::AlignedBox<S, 3> b;
    if (!nodes_.empty()) b = Eigen::AlignedBox<S, 3>(Vec3(nodes_[0].lo[0], nodes_[0].lo[1], nodes_[0].lo[2]),
                                                     Vec3(nodes_[0].hi[0], nodes_[0].hi[1], nodes_[0].hi[2]));
    return b;
  }

  /// Closest hit in (tMin, tMax]; ties in t go to the lower face index, so the result equals
  /// intersectBruteForce exactly. Triangles are two-sided; edges and corners count as inside;
  /// degenerate triangles (area below the rounding noise of their edges) are never hit.
  RayHit<S> intersect(const Ray<S>& ray) const { return traverseWide<false>(ray); }

  /// True when anything is hit in (tMin, tMax] (stops at the first hit: shadow and visibility
  /// rays). For a shadow ray from a surface point set tMin to a small epsilon.
  bool occluded(const Ray<S>& ray) const { return traverseWide<true>(ray).hit(); }

  /// The same queries through the binary tree in the scalar type S (the path taken when
  /// coordinates leave the single-precision range); kept public as a second reference.
  RayHit<S> intersectBinary(const Ray<S>& ray) const { return traverse<false>(ray); }
  bool occludedBinary(const Ray<S>& ray) const { return traverse<true>(ray).hit(); }

  /// Number of four-wide traversal nodes.
  std::size_t numWideNodes() const noexcept { return wide_.size(); }

  /// Batch closest hits, in parallel (results independent of the thread count).
  std::vector<RayHit<S>> intersect(const std::vector<Ray<S>>& rays) const {
    std::vector<RayHit<S>> out(rays.size());
    parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) { out[i] = intersect(rays[i]); }, std::size_t(256));
    return out;
  }

  /// Batch any-hit tests, in parallel.
  std::vector<char> occluded(const std::vector<Ray<S>>& rays) const {
    std::vector<char> out(rays.size());
    parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) { out[i] = occluded(rays[i]) ? 1 : 0; },
                 std::size_t(256));
    return out;
  }

  /// Reference: tests every triangle (O(#F) per ray), same arithmetic and tie rule as intersect.
  RayHit<S> intersectBruteForce(const Ray<S>& ray) const {
    checkRay(ray);
    RayHit<S> best;
    best.t = ray.tMax;
    for (std::size_t i = 0; i < tris_.size(); ++i) testTriangle(ray, std::int32_t(i), best);
    if (best.face < 0) best.t = std::numeric_limits<S>::infinity();
    return best;
  }

private:
  struct Tri {
    Vec3 v0, e1, e2;
  };

  static void checkRay(const Ray<S>& ray) {
    if (!ray.origin.allFinite() || !ray.direction.allFinite())
      throw InvalidArgument("BVH: ray origin and direction must be finite");
    if (ray.direction.squaredNorm() == S(0)) throw InvalidArgument("BVH: ray direction is zero");
  }

  /// Möller-Trumbore, two-sided, closed triangle. Updates `best` (holding the current t bound)
  /// on a nearer hit or an equally near hit on a lower face index.
  void testTriangle(const Ray<S>& ray, std::int32_t i, RayHit<S>& best) const {
    const Tri& tri = tris_[std::size_t(i)];
    const Vec3 pvec = ray.direction.cross(tri.e2);
    const S det = tri.e1.dot(pvec);
    if (det == S(0) || !std::isfinite(det)) return;  // parallel ray or degenerate triangle
    const S inv = S(1) / det;
    const Vec3 tvec = ray.origin - tri.v0;
    const S u = tvec.dot(pvec) * inv;
    if (!(u >= S(0) && u <= S(1))) return;
    const Vec3 qvec = tvec.cross(tri.e1);
    const S v = ray.direction.dot(qvec) * inv;
    if (!(v >= S(0) && u + v <= S(1))) return;
    const S t = tri.e2.dot(qvec) * inv;
    if (!(t > ray.tMin)) return;
    const std::int32_t face = order_[std::size_t(i)];
    if (t < best.t || (t == best.t && (best.face < 0 || face < best.face))) {
      best.t = t;
      best.face = face;
      best.u = u;
      best.v = v;
    }
  }

  /// Four-wide traversal node: child boxes in float, rounded outwards, stored per bound and axis
  /// (b[0..2] = lower x, y, z, b[3..5] = upper) so the four slab tests vectorise. Empty slots have
  /// lower +inf and upper -inf and are never entered.
  struct alignas(32) WideNode {
    float b[6][4];
    std::int32_t child[4];  ///< wide node index (count 0) or first LeafPacket of a leaf (count > 0)
    std::int32_t count[4];  ///< triangles of a leaf child, 0 for an inner child, -1 for an empty slot
  };

  /// Stack entry of the wide traversal: a child slot and its entry distance.
  struct WideEntry {
    std::int32_t child, count;
    float tNear;
  };

  /// The float box test is conservative: with the direction scaled to max-norm 1 and components
  /// below 1e-30 flushed to zero, every rounding in (plane - origin) * (1 / direction) moves a
  /// slab end by at most ~5 float ulps of (|plane| + |origin|) in space; widening every box by
  /// margin = 16 ulp * (scene bound + |origin|) therefore gives a float slab interval containing
  /// the exact one, and the ray interval is rounded outwards too. No box a triangle hit lies in
  /// is skipped, and triangles are tested in S exactly as intersectBruteForce tests them.
  template <bool AnyHit>
  RayHit<S> traverseWide(const Ray<S>& ray) const {
    checkRay(ray);
    RayHit<S> best;
    best.t = ray.tMax;
    if (wide_.empty()) {
      best.t = std::numeric_limits<S>::infinity();
      return best;
    }
    const double dmax = std::max({std::abs(double(ray.direction(0))), std::abs(double(ray.direction(1))),
                                  std::abs(double(ray.direction(2)))});
    double omax = 0;
    for (int k = 0; k < 3; ++k) omax = std::max(omax, std::abs(double(ray.origin(k))));
    // Outside these ranges float would overflow or reach subnormals: take the S-precision path.
    if (!(wideBound_ + omax < 1e30) || !(wideBound_ + omax > 1e-20) || !(dmax > 1e-300) || !(dmax < 1e300))
      return traverse<AnyHit>(ray);
    const double margin = 16.0 * double(std::numeric_limits<float>::epsilon()) * (wideBound_ + omax);
    float inv[3], oNear[3], oFar[3], dirF[3];
    int nearIdx[3], farIdx[3];
    for (int k = 0; k < 3; ++k) {
      double d = double(ray.direction(k)) / dmax;
      if (std::abs(d) < 1e-30) d = std::signbit(d) ? -0.0 : 0.0;
      const float df = float(d);
      dirF[k] = df;
      const bool neg = std::signbit(df);
      inv[k] = 1.0f / df;  // +-inf for (flushed) zero components: the slab is all or nothing
      const double o = double(ray.origin(k));
      oNear[k] = roundFloat(neg ? o - margin : o + margin, !neg);
      oFar[k] = roundFloat(neg ? o + margin : o - margin, neg);
      nearIdx[k] = neg ? 3 + k : k;
      farIdx[k] = neg ? k : 3 + k;
    }
    // t in units of the scaled direction = t * dmax.
    const float tMinF = roundFloat(double(ray.tMin) * dmax, false);
    float tBestF = roundFloat(double(best.t) * dmax, true);

    WideEntry stack[3 * 101 + 8];  // each level adds at most 3 entries; the build caps the depth at 101
    int sp = 0;
    stack[sp++] = WideEntry{0, 0, tMinF};
    while (sp > 0) {
      const WideEntry e = stack[--sp];
      if (e.tNear > tBestF) continue;  // a nearer hit was found after this entry was pushed
      if (e.count > 0) {
        const std::int32_t packetEnd = e.child + (e.count + 3) / 4;
        for (std::int32_t p = e.child; p < packetEnd; ++p) {
          const LeafPacket& P = packets_[std::size_t(p)];
          int candidates = packetCandidates(P, ray, dirF, tMinF, tBestF);
          while (candidates) {
            const int c = lowestBit(candidates);
            candidates &= candidates - 1;
            const S tBefore = best.t;
            const std::int32_t faceBefore = best.face;
            testTriangle(ray, P.first + c, best);
            if (AnyHit && best.face >= 0) return best;
            if (best.t != tBefore || best.face != faceBefore) tBestF = roundFloat(double(best.t) * dmax, true);
          }
        }
        continue;
      }
      const WideNode& n = wide_[std::size_t(e.child)];
      using F4 = detail::BVHFloat4;
      F4 vn = F4::all(tMinF), vf = F4::all(tBestF);
      for (int k = 0; k < 3; ++k) {
        const F4 a = (F4::load(n.b[nearIdx[k]]) - F4::all(oNear[k])) * F4::all(inv[k]);
        const F4 b = (F4::load(n.b[farIdx[k]]) - F4::all(oFar[k])) * F4::all(inv[k]);
        vn = maxKeep(a, vn);  // NaN (0 * inf on a slab plane) never tightens the interval
        vf = minKeep(b, vf);
      }
      const int entered = lessEqualMask(vn, vf);  // bit c: child c's box meets the ray interval
      alignas(16) float tn[4];
      vn.store(tn);
      // Closest hit: push the entered children far to near, so the nearest is visited first. Any
      // hit: any order finds a blocker, and the sort's unpredictable branches cost more than the
      // occasional extra visit (measured: shadow rays 1.2-1.4x faster unsorted).
      int order[4], m = 0;
      for (int c = 0; c < 4; ++c)
        if ((entered >> c & 1) && n.count[c] >= 0) order[m++] = c;
      if (!AnyHit)
        for (int i = 1; i < m; ++i)
          for (int j = i; j > 0 && tn[order[j]] > tn[order[j - 1]]; --j) std::swap(order[j], order[j - 1]);
      for (int i = 0; i < m; ++i) {
        const int c = order[i];
        stack[sp++] = WideEntry{n.child[c], n.count[c], tn[c]};
        prefetchChild(n.child[c], n.count[c]);
      }
    }
    if (best.face < 0) best.t = std::numeric_limits<S>::infinity();
    return best;
  }

  /// Up to four triangles of a leaf in float, relative to a centre c: the conservative prefilter
  /// of the exact test (see packetCandidates).
  struct alignas(16) LeafPacket {
    float v0[3][4], e1[3][4], e2[3][4];  ///< per axis and lane: v0 - c, e1, e2
    double c[3];
    float r = 0;             ///< bound: |v0 - c|, |e1| / 2, |e2| / 2 (max norm) of every lane
    std::int32_t first = 0;  ///< BVH-order index of lane 0's triangle
    std::int32_t lanes = 0;  ///< valid lanes, 1..4
  };

  static int lowestBit(int m) {
    int c = 0;
    while (!(m >> c & 1)) ++c;
    return c;
  }

  /// Lanes whose triangle the exact Moller-Trumbore test in S might accept. The same test runs in
  /// float on the packet's local coordinates; every quantity X of it (det, U = tvec.pvec,
  /// V = d.qvec, T = e2.qvec, det - U - V) is within g * |X|abs of the exact value, where |X|abs
  /// is X evaluated on absolute values bounded through r and the local origin (Higham's forward
  /// bound, about 9 roundings deep; g = 16 float epsilons also covers the S-precision test's own
  /// rounding and its divisions). A lane is dropped only when a condition fails by more than that;
  /// a near-zero det or any NaN keeps it.
  int packetCandidates(const LeafPacket& P, const Ray<S>& ray, const float* dirF, float tMinF, float tBestF) const {
    using F4 = detail::BVHFloat4;
    float o[3];
    float ob = 0;
    for (int k = 0; k < 3; ++k) {
      o[k] = float(double(ray.origin(k)) - P.c[k]);
      ob = std::max(ob, std::fabs(o[k]));
    }
    const float r = P.r, tm = ob + r;
    // Below this size the bounds (up to tm r^2) could be subnormal: every lane goes to the exact test.
    if (!(r >= 1e-10f)) return (1 << P.lanes) - 1;
    const float g = 16.0f * std::numeric_limits<float>::epsilon();
    const F4 tolDet = F4::all(g * 24.0f * r * r), tolUV = F4::all(g * 12.0f * tm * r), tolT = F4::all(g * 24.0f * tm * r * r);
    const F4 dx = F4::all(dirF[0]), dy = F4::all(dirF[1]), dz = F4::all(dirF[2]);
    const F4 e1x = F4::load(P.e1[0]), e1y = F4::load(P.e1[1]), e1z = F4::load(P.e1[2]);
    const F4 e2x = F4::load(P.e2[0]), e2y = F4::load(P.e2[1]), e2z = F4::load(P.e2[2]);
    const F4 tx = F4::all(o[0]) - F4::load(P.v0[0]), ty = F4::all(o[1]) - F4::load(P.v0[1]), tz = F4::all(o[2]) - F4::load(P.v0[2]);
    const F4 px = dy * e2z - dz * e2y, py = dz * e2x - dx * e2z, pz = dx * e2y - dy * e2x;
    const F4 det = e1x * px + e1y * py + e1z * pz;
    const F4 U = tx * px + ty * py + tz * pz;
    const F4 qx = ty * e1z - tz * e1y, qy = tz * e1x - tx * e1z, qz = tx * e1y - ty * e1x;
    const F4 V = dx * qx + dy * qy + dz * qz;
    const F4 T = e2x * qx + e2y * qy + e2z * qz;
    const F4 adet = det.abs(), eps4 = F4::all(4.0f * std::numeric_limits<float>::epsilon());
    const F4 sU = U.withSignOf(det), sV = V.withSignOf(det), sW = (det - U - V).withSignOf(det);
    const F4 zero = F4::all(0.0f);
    int reject = lessMask(sU, zero - tolUV) | lessMask(sV, zero - tolUV) |
                 lessMask(sW, zero - (tolDet + tolUV + tolUV + eps4 * adet));
    // t = T / det against (tMin, tBest]: sign-corrected T - t0 det, with the bound's growth in t0.
    const F4 tMin = F4::all(tMinF), tBest = F4::all(tBestF);
    const F4 aMin = F4::all(std::fabs(tMinF)), aBest = F4::all(std::fabs(tBestF));
    reject |= lessMask((T - tMin * det).withSignOf(det), zero - (tolT + aMin * tolDet + eps4 * aMin * adet));
    reject |= lessMask(tolT + aBest * tolDet + eps4 * aBest * adet, (T - tBest * det).withSignOf(det));
    const int sure = lessMask(tolDet, adet);  // det's sign is certain
    return ((1 << P.lanes) - 1) & ~(reject & sure);
  }

  /// Starts loading a pushed child: its entries are cache misses on big meshes, and issuing them
  /// together overlaps their latency.
  void prefetchChild(std::int32_t child, std::int32_t count) const {
#if defined(__GNUC__)
    const char* p = count > 0 ? reinterpret_cast<const char*>(&packets_[std::size_t(child)])
                              : reinterpret_cast<const char*>(&wide_[std::size_t(child)]);
    const int bytes = count > 0 ? int(sizeof(LeafPacket)) : int(sizeof(WideNode));
    for (int b = 0; b < bytes; b += 64) __builtin_prefetch(p + b);
#else
    (void)child;
    (void)count;
#endif
  }

  /// x rounded to float towards +inf (up) or -inf (down).
  static float roundFloat(double x, bool up) {
    const float f = float(x);
    if (up ? !(double(f) < x) : !(double(f) > x)) return f;  // exact, or already on the right side (or NaN)
    return nextFloat(f, up);
  }

  /// The neighbouring float of a finite f towards +inf (up) or -inf (down), without a libm call.
  static float nextFloat(float f, bool up) {
    if (f == 0.0f) return up ? std::numeric_limits<float>::denorm_min() : -std::numeric_limits<float>::denorm_min();
    std::uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    const bool awayFromZero = (f > 0.0f) == up;
    bits = awayFromZero ? bits + 1u : bits - 1u;  // the largest finite float steps to inf, as nextafter does
    std::memcpy(&f, &bits, sizeof bits);
    return f;
  }

  /// Packets of a binary leaf's triangles; returns the first packet's index.
  std::int32_t makePackets(const Node& leaf) {
    const std::int32_t first = std::int32_t(packets_.size());
    for (std::int32_t i0 = leaf.offset; i0 < leaf.offset + leaf.count; i0 += 4) {
      LeafPacket P;
      P.first = i0;
      P.lanes = std::min(4, leaf.offset + leaf.count - i0);
      for (int k = 0; k < 3; ++k) P.c[k] = 0.5 * (double(leaf.lo[k]) + double(leaf.hi[k]));
      double r = 0;
      for (int c = 0; c < 4; ++c) {
        // Padding lanes repeat lane 0 (masked out by `lanes`).
        const Tri& t = tris_[std::size_t(i0 + (c < P.lanes ? c : 0))];
        for (int k = 0; k < 3; ++k) {
          const double v0 = double(t.v0(k)) - P.c[k];
          P.v0[k][c] = float(v0);
          P.e1[k][c] = float(t.e1(k));
          P.e2[k][c] = float(t.e2(k));
          r = std::max({r, std::abs(v0), 0.5 * std::abs(double(t.e1(k))), 0.5 * std::abs(double(t.e2(k)))});
        }
      }
      P.r = roundFloat(r, true);
      packets_.push_back(P);
    }
    return first;
  }

  /// Collapses the binary subtree at `b` into wide nodes (children opened largest area first);
  /// returns the wide index.
  std::int32_t collapse(std::int32_t b) {
    const std::int32_t index = std::int32_t(wide_.size());
    wide_.emplace_back();
    std::int32_t slots[4];
    int m = 0;
    const Node& root = nodes_[std::size_t(b)];
    if (root.count > 0) slots[m++] = b;
    else {
      slots[m++] = b + 1;
      slots[m++] = root.offset;
    }
    while (m < 4) {
      int open = -1;
      S area = S(-1);
      for (int i = 0; i < m; ++i) {
        const Node& n = nodes_[std::size_t(slots[i])];
        if (n.count > 0) continue;
        const S a = halfArea(Vec3(n.lo[0], n.lo[1], n.lo[2]), Vec3(n.hi[0], n.hi[1], n.hi[2]));
        if (a > area) {
          area = a;
          open = i;
        }
      }
      if (open < 0) break;
      const Node& n = nodes_[std::size_t(slots[open])];
      const std::int32_t right = n.offset;
      slots[open] = slots[open] + 1;
      slots[m++] = right;
    }
    WideNode w;
    for (int c = 0; c < 4; ++c) {
      for (int k = 0; k < 3; ++k) {
        w.b[k][c] = std::numeric_limits<float>::infinity();
        w.b[3 + k][c] = -std::numeric_limits<float>::infinity();
      }
      w.child[c] = 0;
      w.count[c] = -1;
    }
    for (int c = 0; c < m; ++c) {
      const Node& n = nodes_[std::size_t(slots[c])];
      for (int k = 0; k < 3; ++k) {
        w.b[k][c] = roundFloat(double(n.lo[k]), false);
        w.b[3 + k][c] = roundFloat(double(n.hi[k]), true);
      }
      if (n.count > 0) {
        w.child[c] = makePackets(n);
        w.count[c] = n.count;
      } else {
        w.child[c] = collapse(slots[c]);  // may reallocate wide_: w is a local copy
        w.count[c] = 0;
      }
    }
    wide_[std::size_t(index)] = w;
    return index;
  }

  template <bool AnyHit>
  RayHit<S> traverse(const Ray<S>& ray) const {
    checkRay(ray);
    RayHit<S> best;
    best.t = ray.tMax;
    if (nodes_.empty()) {
      best.t = std::numeric_limits<S>::infinity();
      return best;
    }
    // Boxes widened in space by the margin traverseWide uses, 16 float ulps of (scene bound +
    // |origin|): far more than the rounding of (plane - origin) / direction, so a ray through a
    // box's corner or edge (a triangle's shared vertex) always enters it, and also more than the
    // rounding of the exact test's t away from grazing angles, so a hit it reports just outside
    // the box is still found. An infinite margin only makes every box entered.
    S omax = S(0), bound = S(0);
    for (int k = 0; k < 3; ++k) {
      omax = std::max(omax, std::abs(ray.origin(k)));
      bound = std::max({bound, std::abs(nodes_[0].lo[k]), std::abs(nodes_[0].hi[k])});
    }
    const S margin = S(16) * S(std::numeric_limits<float>::epsilon()) * (bound + omax);
    S inv[3], oNear[3], oFar[3];
    int neg[3];
    for (int k = 0; k < 3; ++k) {
      inv[k] = S(1) / ray.direction(k);  // +-inf for axis-parallel rays; NaN slabs are ignored below
      neg[k] = std::signbit(inv[k]) ? 1 : 0;
      oNear[k] = neg[k] ? ray.origin(k) - margin : ray.origin(k) + margin;
      oFar[k] = neg[k] ? ray.origin(k) + margin : ray.origin(k) - margin;
    }
    std::int32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
      const Node& n = nodes_[std::size_t(stack[--sp])];
      if (!hitBox(n, ray.tMin, best.t, inv, neg, oNear, oFar)) continue;
      if (n.count > 0) {
        for (std::int32_t i = n.offset; i < n.offset + n.count; ++i) {
          testTriangle(ray, i, best);
          if (AnyHit && best.face >= 0) return best;
        }
      } else {
        const std::int32_t self = std::int32_t(&n - nodes_.data());
        // Visit the child on the ray's near side first (pushed last).
        if (neg[n.axis]) {
          stack[sp++] = self + 1;
          stack[sp++] = n.offset;
        } else {
          stack[sp++] = n.offset;
          stack[sp++] = self + 1;
        }
      }
    }
    if (best.face < 0) best.t = std::numeric_limits<S>::infinity();
    return best;
  }

  /// Slab test of the widened box against (tMin, tBest]; NaN (0 * inf on a slab plane) never
  /// rejects a box.
  static bool hitBox(const Node& n, S tMin, S tBest, const S* inv, const int* neg, const S* oNear, const S* oFar) {
    S t0 = tMin, t1 = tBest;
    for (int k = 0; k < 3; ++k) {
      const S a = ((neg[k] ? n.hi[k] : n.lo[k]) - oNear[k]) * inv[k];
      const S b = ((neg[k] ? n.lo[k] : n.hi[k]) - oFar[k]) * inv[k];
      if (a > t0) t0 = a;
      if (b < t1) t1 = b;
    }
    return t0 <= t1;
  }

  struct BuildRef {
    Vec3 lo, hi, centroid;
    std::int32_t face;
  };

  void build(const PointMatrix<S>& V, const TriangleMatrix& F, const BVHOptions& opt) {
    if (opt.maxLeafSize < 1 || opt.bins < 2)
      throw InvalidArgument("BVHOptions: maxLeafSize must be >= 1 and bins >= 2, got " +
                            std::to_string(opt.maxLeafSize) + " and " + std::to_string(opt.bins));
    nodes_.clear();
    wide_.clear();
    packets_.clear();
    wideBound_ = 0;
    tris_.clear();
    order_.clear();
    depth_ = 0;
    const Eigen::Index nf = F.rows();
    if (nf == 0) return;
    std::vector<BuildRef> refs(static_cast<std::size_t>(nf));
    for (Eigen::Index f = 0; f < nf; ++f) {
      const Vec3 a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(), c = V.row(F(f, 2)).transpose();
      BuildRef& r = refs[std::size_t(f)];
      r.lo = a.cwiseMin(b).cwiseMin(c);
      r.hi = a.cwiseMax(b).cwiseMax(c);
      r.centroid = (r.lo + r.hi) * S(0.5);
      r.face = std::int32_t(f);
    }
    nodes_.reserve(std::size_t(2 * nf));
    buildNode(refs, 0, std::int32_t(nf), 1, opt);
    tris_.resize(refs.size());
    order_.resize(refs.size());
    for (std::size_t i = 0; i < refs.size(); ++i) {
      const std::int32_t f = refs[i].face;
      const Vec3 a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(), c = V.row(F(f, 2)).transpose();
      Tri t{a, b - a, c - a};
      // A triangle whose area is below the rounding noise of its edges (coincident corners,
      // collinear corners) has a det that is noise: Moller-Trumbore would report hits far from
      // it. It is stored with zero edges so every test rejects it (det == 0).
      const S noise = S(8) * std::numeric_limits<S>::epsilon() * t.e1.norm() * t.e2.norm();
      if (!(t.e1.cross(t.e2).norm() > noise)) t.e1.setZero(), t.e2.setZero();
      tris_[i] = t;
      order_[i] = f;
    }
    wide_.reserve(nodes_.size() / 3 + 1);
    packets_.reserve(std::size_t(nf) / 2 + 1);
    collapse(0);
    wideBound_ = 0;
    for (int k = 0; k < 3; ++k)
      wideBound_ = std::max({wideBound_, std::abs(double(nodes_[0].lo[k])), std::abs(double(nodes_[0].hi[k]))});
  }

  static S halfArea(const Vec3& lo, const Vec3& hi) {
    const Vec3 d = (hi - lo).cwiseMax(Vec3::Zero());
    return d(0) * d(1) + d(1) * d(2) + d(2) * d(0);
  }

  std::int32_t buildNode(std::vector<BuildRef>& refs, std::int32_t begin, std::int32_t end, int depth,
                         const BVHOptions& opt) {
    depth_ = std::max(depth_, depth);
    const std::int32_t index = std::int32_t(nodes_.size());
    nodes_.emplace_back();
    Vec3 lo = refs[std::size_t(begin)].lo, hi = refs[std::size_t(begin)].hi;
    Vec3 clo = refs[std::size_t(begin)].centroid, chi = clo;
    for (std::int32_t i = begin + 1; i < end; ++i) {
      const BuildRef& r = refs[std::size_t(i)];
      lo = lo.cwiseMin(r.lo);
      hi = hi.cwiseMax(r.hi);
      clo = clo.cwiseMin(r.centroid);
      chi = chi.cwiseMax(r.centroid);
    }
    for (int k = 0; k < 3; ++k) {
      nodes_[std::size_t(index)].lo[k] = lo(k);
      nodes_[std::size_t(index)].hi[k] = hi(k);
    }
    const std::int32_t count = end - begin;
    const auto makeLeaf = [&]() {
      nodes_[std::size_t(index)].offset = begin;
      nodes_[std::size_t(index)].count = count;
      return index;
    };
    if (count <= opt.maxLeafSize) return makeLeaf();

    // Binned SAH over all three axes.
    const int nb = opt.bins;
    int bestAxis = -1, bestSplit = -1;
    S bestCost = std::numeric_limits<S>::infinity();
    std::vector<std::int32_t> binCount(static_cast<std::size_t>(nb));
    std::vector<Vec3> binLo(static_cast<std::size_t>(nb)), binHi(static_cast<std::size_t>(nb));
    std::vector<S> rightCost(static_cast<std::size_t>(nb));
    for (int axis = 0; axis < 3; ++axis) {
      const S extent = chi(axis) - clo(axis);
      // A subnormal extent would make the bin scale infinite (and 0 * inf a NaN bin index).
      if (!(extent > S(0)) || !std::isfinite(S(nb) / extent)) continue;
      std::fill(binCount.begin(), binCount.end(), 0);
      for (int b = 0; b < nb; ++b) {
        binLo[std::size_t(b)].setConstant(std::numeric_limits<S>::max());
        binHi[std::size_t(b)].setConstant(std::numeric_limits<S>::lowest());
      }
      const S scale = S(nb) / extent;
      for (std::int32_t i = begin; i < end; ++i) {
        const BuildRef& r = refs[std::size_t(i)];
        const int b = std::min(nb - 1, int((r.centroid(axis) - clo(axis)) * scale));
        ++binCount[std::size_t(b)];
        binLo[std::size_t(b)] = binLo[std::size_t(b)].cwiseMin(r.lo);
        binHi[std::size_t(b)] = binHi[std::size_t(b)].cwiseMax(r.hi);
      }
      // Sweep from the right, then from the left; split after bin s.
      Vec3 rlo = Vec3::Constant(std::numeric_limits<S>::max()), rhi = Vec3::Constant(std::numeric_limits<S>::lowest());
      std::int32_t rn = 0;
      for (int b = nb - 1; b > 0; --b) {
        rn += binCount[std::size_t(b)];
        if (binCount[std::size_t(b)]) {
          rlo = rlo.cwiseMin(binLo[std::size_t(b)]);
          rhi = rhi.cwiseMax(binHi[std::size_t(b)]);
        }
        rightCost[std::size_t(b)] = rn ? S(rn) * halfArea(rlo, rhi) : S(0);
      }
      Vec3 llo = Vec3::Constant(std::numeric_limits<S>::max()), lhi = Vec3::Constant(std::numeric_limits<S>::lowest());
      std::int32_t ln = 0;
      for (int s = 0; s < nb - 1; ++s) {
        ln += binCount[std::size_t(s)];
        if (binCount[std::size_t(s)]) {
          llo = llo.cwiseMin(binLo[std::size_t(s)]);
          lhi = lhi.cwiseMax(binHi[std::size_t(s)]);
        }
        if (ln == 0 || ln == count) continue;
        const S cost = S(ln) * halfArea(llo, lhi) + rightCost[std::size_t(s + 1)];
        if (cost < bestCost) {
          bestCost = cost;
          bestAxis = axis;
          bestSplit = s;
        }
      }
    }
    std::int32_t mid = -1;
    const S parentArea = halfArea(lo, hi);
    if (bestAxis >= 0) {
      // Relative SAH cost: traversal step = 1 triangle test; leaf cost = count.
      const S splitCost = S(1) + (parentArea > S(0) ? bestCost / parentArea : S(count) * S(0.5));
      if (splitCost >= S(count) && count <= 4 * opt.maxLeafSize) return makeLeaf();
      const S extent = chi(bestAxis) - clo(bestAxis);
      const S scale = S(nb) / extent;
      const S c0 = clo(bestAxis);
      const int axis = bestAxis, split = bestSplit;
      auto it = std::partition(refs.begin() + begin, refs.begin() + end, [&](const BuildRef& r) {
        return std::min(nb - 1, int((r.centroid(axis) - c0) * scale)) <= split;
      });
      mid = std::int32_t(it - refs.begin());
      nodes_[std::size_t(index)].axis = bestAxis;
    }
    if (mid <= begin || mid >= end) {
      // All centroids coincide (or binning failed): split the range in half by face order.
      if (count <= 4 * opt.maxLeafSize) return makeLeaf();
      mid = begin + count / 2;
      Vec3 ext = chi - clo;
      int axis = 0;
      ext.maxCoeff(&axis);
      nodes_[std::size_t(index)].axis = axis;
      std::nth_element(refs.begin() + begin, refs.begin() + mid, refs.begin() + end,
                       [axis](const BuildRef& a, const BuildRef& b) {
                         if (a.centroid(axis) != b.centroid(axis)) return a.centroid(axis) < b.centroid(axis);
                         return a.face < b.face;
                       });
    }
    if (depth >= 100) return makeLeaf();  // keeps the traversal stack bounded
    buildNode(refs, begin, mid, depth + 1, opt);
    const std::int32_t right = buildNode(refs, mid, end, depth + 1, opt);
    nodes_[std::size_t(index)].offset = right;
    nodes_[std::size_t(index)].count = 0;
    return index;
  }

  std::vector<Node> nodes_;
  std::vector<WideNode> wide_;
  std::vector<LeafPacket> packets_;
  double wideBound_ = 0;  ///< max |coordinate| of the scene box (the float path's margin scale)
  std::vector<Tri> tris_;
  std::vector<std::int32_t> order_;
  int depth_ = 0;
};

}  // namespace morphage
