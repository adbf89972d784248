/// \file bvh.hpp
/// Bounding volume hierarchy over triangles for ray casting: closest hit (visibility, picking,
/// texture extraction) and any hit (shadow rays). Built top-down with the binned surface-area
/// heuristic, stored as a flat depth-first node array; queries are const, allocation-free and
/// safe to run from many threads at once.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "morphage/core/parallel_for.hpp"
#include "morphage/geometry/mesh_arrays.hpp"

namespace morphage {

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
  /// intersectBruteForce exactly. Triangles are two-sided; edges and corners count as inside.
  RayHit<S> intersect(const Ray<S>& ray) const { return traverse<false>(ray); }

  /// True when anything is hit in (tMin, tMax] (stops at the first hit: shadow and visibility
  /// rays). For a shadow ray from a surface point set tMin to a small epsilon.
  bool occluded(const Ray<S>& ray) const { return traverse<true>(ray).hit(); }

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

  template <bool AnyHit>
  RayHit<S> traverse(const Ray<S>& ray) const {
    checkRay(ray);
    RayHit<S> best;
    best.t = ray.tMax;
    if (nodes_.empty()) {
      best.t = std::numeric_limits<S>::infinity();
      return best;
    }
    S inv[3];
    int neg[3];
    for (int k = 0; k < 3; ++k) {
      inv[k] = S(1) / ray.direction(k);  // +-inf for axis-parallel rays; NaN slabs are ignored below
      neg[k] = ray.direction(k) < S(0) ? 1 : 0;
    }
    std::int32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
      const Node& n = nodes_[std::size_t(stack[--sp])];
      if (!hitBox(n, ray, inv, best.t)) continue;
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

  /// Slab test against (tMin, tBest]; comparisons are arranged so NaN (0 * inf on a slab
  /// boundary) never rejects a box.
  static bool hitBox(const Node& n, const Ray<S>& ray, const S* inv, S tBest) {
    S t0 = ray.tMin, t1 = tBest;
    for (int k = 0; k < 3; ++k) {
      S a = (n.lo[k] - ray.origin(k)) * inv[k];
      S b = (n.hi[k] - ray.origin(k)) * inv[k];
      if (a > b) std::swap(a, b);
      if (a > t0) t0 = a;
      if (b < t1) t1 = b;
    }
    // Widen slightly: boxes are exact but the triangle test rounds differently.
    return t0 <= t1 * (S(1) + S(4) * std::numeric_limits<S>::epsilon()) + std::numeric_limits<S>::min();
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
      tris_[i] = Tri{a, b - a, c - a};
      order_[i] = f;
    }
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
  std::vector<Tri> tris_;
  std::vector<std::int32_t> order_;
  int depth_ = 0;
};

}  // namespace morphage
