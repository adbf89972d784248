/// \file closest_point.hpp
/// Closest points on a triangle mesh (exact point-to-triangle projection) or on a point cloud,
/// with the normal and a boundary flag at the answer, as non-rigid ICP needs them.
///
/// Mesh queries: a nanoflann k-d tree over triangle centroids proposes candidates; the exact
/// distance to the best of the nearest few gives an upper bound d, and every triangle whose
/// centroid lies within d + R (R = largest centroid-to-corner distance of any triangle) is then
/// projected exactly, so the answer is the true closest point, not an approximation.
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include <nanoflann.hpp>

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/geometry/adjacency.hpp"
#include "morphage/geometry/mesh_arrays.hpp"
#include "morphage/geometry/normals.hpp"
#include "morphage/geometry/point_cloud_normals.hpp"
#include "morphage/geometry/point_triangle.hpp"

namespace morphage {

/// One closest-point answer.
template <class S>
struct ClosestPoint {
  Eigen::Matrix<S, 3, 1> point = Eigen::Matrix<S, 3, 1>::Zero();   ///< closest point on the target
  Eigen::Matrix<S, 3, 1> normal = Eigen::Matrix<S, 3, 1>::Zero();  ///< unit normal there (interpolated vertex normals; oriented PCA normal for clouds)
  Eigen::Matrix<S, 3, 1> barycentric = Eigen::Matrix<S, 3, 1>::Zero();  ///< in `face` (clouds: (1,0,0))
  S squaredDistance = std::numeric_limits<S>::infinity();           ///< squared distance to the query
  std::int32_t face = -1;     ///< triangle index, or the point index for clouds; -1 when none found
  bool onBoundary = false;    ///< the point lies on a boundary edge or boundary vertex of the mesh
  bool valid() const noexcept { return face >= 0; }
};


/// Closest-point queries against a fixed target (a triangle mesh, or a point cloud when it has
/// no faces). Build once, query from many threads (queries are const and thread-safe).
template <class S>
class ClosestPointQuery {
public:
  using Vec3 = Eigen::Matrix<S, 3, 1>;

  /// Builds the search structure. `F` may be empty (point cloud; normals and boundary flags by
  /// estimatePointCloudNormals with `cloudNormalNeighbours` neighbours).
  /// Throws InvalidArgument for bad input.
  ClosestPointQuery(const PointMatrix<S>& V, const TriangleMatrix& F, int cloudNormalNeighbours = 16)
      : ClosestPointQuery(V, F, PointMatrix<S>(), cloudNormalNeighbours) {}

  /// As above, with the normals the scan came with (#V by 3, e.g. from its PLY or OBJ file; they
  /// know which side the sensor saw) used for a point cloud instead of estimated ones; empty:
  /// estimate. Zero or non-finite given normals are an error.
  ClosestPointQuery(const PointMatrix<S>& V, const TriangleMatrix& F, const PointMatrix<S>& givenNormals,
                    int cloudNormalNeighbours = 16)
      : V_(V), F_(F), given_(givenNormals) {
    if (given_.rows() != 0) {
      if (given_.rows() != V.rows())
        throw InvalidArgument("ClosestPointQuery: " + std::to_string(given_.rows()) + " normals for " +
                              std::to_string(V.rows()) + " points");
      morphage::requireFinite(given_, "ClosestPointQuery given normals");
      for (Eigen::Index i = 0; i < given_.rows(); ++i) {
        const S len = given_.row(i).norm();
        if (!(len > S(0))) throw InvalidArgument("ClosestPointQuery: given normal " + std::to_string(i) + " is zero");
        given_.row(i) /= len;
      }
    }
    if (V_.rows() == 0) throw InvalidArgument("ClosestPointQuery: the target has no vertices");
    morphage::requireFinite(V_, "ClosestPointQuery target vertices");
    requireIndicesInRange(F_, V_.rows(), "ClosestPointQuery");
    if (F_.rows() > 0) buildMesh();
    else buildCloud(cloudNormalNeighbours);
  }
  ClosestPointQuery(const ClosestPointQuery&) = delete;

  /// For a point cloud whose normals were estimated (none given): flips every connected part of
  /// the neighbour graph whose normals mostly disagree with those of a reference surface roughly
  /// aligned with the cloud (e.g. a registration template placed by its landmarks), judged at
  /// each point by the nearest reference point. The estimate orients each part outwards from the
  /// centroid, which is a guess: right for closed scans, wrong for many open patches. Returns the
  /// number of parts flipped; 0 (and nothing changed) for meshes and for given normals.
  int orientEstimatedNormals(const PointMatrix<S>& refPoints, const PointMatrix<S>& refNormals) {
    if (F_.rows() > 0 || given_.rows() > 0 || component_.empty()) return 0;
    require(refPoints.rows() > 0 && refNormals.rows() == refPoints.rows(),
            "ClosestPointQuery::orientEstimatedNormals: need as many reference normals as points (got " +
                std::to_string(refNormals.rows()) + " and " + std::to_string(refPoints.rows()) + ")");
    morphage::requireFinite(refPoints, "orientEstimatedNormals reference points");
    detail::RowCloud<S> ref;
    ref.rows = &refPoints;
    Tree refTree(3, ref, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    refTree.buildIndex();
    const std::int32_t parts = *std::max_element(component_.begin(), component_.end()) + 1;
    std::vector<double> vote(static_cast<std::size_t>(parts), 0.0);
    std::vector<double> agreement(static_cast<std::size_t>(V_.rows()), 0.0);
    parallel_for<Eigen::Index>(0, V_.rows(), [&](Eigen::Index i) {
      std::uint32_t j = 0;
      S d2 = 0;
      const Vec3 p = V_.row(i).transpose();
      if (refTree.knnSearch(p.data(), 1, &j, &d2) == 1) agreement[std::size_t(i)] = double(N_.row(i).dot(refNormals.row(Eigen::Index(j))));
    }, Eigen::Index(1024));
    for (Eigen::Index i = 0; i < V_.rows(); ++i) vote[std::size_t(component_[std::size_t(i)])] += agreement[std::size_t(i)];
    int flipped = 0;
    for (std::int32_t c = 0; c < parts; ++c) flipped += vote[std::size_t(c)] < 0 ? 1 : 0;
    if (flipped > 0)
      for (Eigen::Index i = 0; i < V_.rows(); ++i)
        if (vote[std::size_t(component_[std::size_t(i)])] < 0) N_.row(i) *= S(-1);
    return flipped;
  }
  ClosestPointQuery& operator=(const ClosestPointQuery&) = delete;

  /// True when the target is a point cloud.
  bool isPointCloud() const noexcept { return F_.rows() == 0; }
  /// Target vertices (#V by 3) and faces (#F by 3, empty for clouds).
  const PointMatrix<S>& vertices() const noexcept { return V_; }
  const TriangleMatrix& faces() const noexcept { return F_; }
  /// Unit vertex normals of the target (#V by 3; PCA normals for clouds).
  const PointMatrix<S>& vertexNormals() const noexcept { return N_; }

  /// The exact closest point to p on the mesh; for clouds, the projection onto the tangent plane
  /// of the nearest point (its tangential offset limited to the local spacing).
  ClosestPoint<S> closest(const Vec3& p) const {
    if (isPointCloud()) {
      std::uint32_t idx = 0;
      S d2 = 0;
      tree_->knnSearch(p.data(), 1, &idx, &d2);
      return pointAnswer(p, std::int32_t(idx));
    }
    // Upper bound from the few nearest centroids, then every triangle that may beat it.
    constexpr std::size_t k0 = 4;
    std::uint32_t idx[k0];
    S d2[k0];
    const std::size_t found = tree_->knnSearch(p.data(), std::min<std::size_t>(k0, std::size_t(F_.rows())), idx, d2);
    ClosestPoint<S> best;
    for (std::size_t i = 0; i < found; ++i) consider(p, std::int32_t(idx[i]), best);
    const S bound = std::sqrt(best.squaredDistance) + maxRadius_;
    std::vector<std::pair<std::uint32_t, S>> hits;
    nanoflann::SearchParams params;
    params.sorted = false;
    tree_->radiusSearch(p.data(), bound * bound, hits, params);
    for (const auto& h : hits) consider(p, std::int32_t(h.first), best);
    finish(best);
    return best;
  }

  /// The closest *compatible* point: the nearest candidate whose normal is within the angle
  /// of `normal` (cos >= minCos), which is not
  /// on the target boundary when `rejectBoundary`, and which is closer than maxDistance. Checks
  /// the exact closest point first, then the `candidates` nearest triangles (or points). Returns
  /// an invalid answer (face = -1) when none qualifies.
  ClosestPoint<S> closestCompatible(const Vec3& p, const Vec3& normal, S minCos, bool rejectBoundary,
                                    S maxDistance = std::numeric_limits<S>::infinity(), int candidates = 16) const {
    const S max2 = maxDistance < std::numeric_limits<S>::infinity() ? maxDistance * maxDistance : maxDistance;
    ClosestPoint<S> c = closest(p);
    if (compatible(c, normal, minCos, rejectBoundary, max2)) return c;
    const std::size_t k = std::size_t(std::max(1, candidates));
    std::vector<std::uint32_t> idx(k);
    std::vector<S> d2(k);
    const std::size_t n = isPointCloud() ? std::size_t(V_.rows()) : std::size_t(F_.rows());
    const std::size_t found = tree_->knnSearch(p.data(), std::min(k, n), idx.data(), d2.data());
    ClosestPoint<S> best;
    for (std::size_t i = 0; i < found; ++i) {
      ClosestPoint<S> a;
      if (isPointCloud()) {
        a = pointAnswer(p, std::int32_t(idx[i]));
      } else {
        consider(p, std::int32_t(idx[i]), a);
        finish(a);
      }
      if (a.squaredDistance < best.squaredDistance && compatible(a, normal, minCos, rejectBoundary, max2)) best = a;
    }
    return best;
  }

private:
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<S, detail::RowCloud<S>>,
                                                   detail::RowCloud<S>, 3, std::uint32_t>;

  bool compatible(const ClosestPoint<S>& c, const Vec3& normal, S minCos, bool rejectBoundary, S max2) const {
    if (!c.valid() || c.squaredDistance > max2) return false;
    if (rejectBoundary && c.onBoundary) return false;
    if (normal.squaredNorm() == S(0) || c.normal.squaredNorm() == S(0)) return true;  // nothing to compare
    const S cosine = normal.dot(c.normal);
    return cosine >= minCos;
  }

  /// Cloud answer: the projection of p onto the tangent plane of point i, its tangential offset
  /// limited to the local sample spacing (so a sparse cloud acts like a smooth surface instead
  /// of snapping to the samples).
  ClosestPoint<S> pointAnswer(const Vec3& p, std::int32_t i) const {
    ClosestPoint<S> c;
    c.face = i;
    const Vec3 q = V_.row(i).transpose(), n = N_.row(i).transpose();
    const Vec3 d = p - q;
    Vec3 t = d - d.dot(n) * n;
    const S tl = t.norm(), r = spacing_[std::size_t(i)];
    if (tl > r && tl > S(0)) t *= r / tl;
    c.point = q + t;
    c.normal = N_.row(i).transpose();
    c.barycentric = Vec3(S(1), S(0), S(0));
    c.squaredDistance = (p - c.point).squaredNorm();
    c.onBoundary = boundaryVertex_[std::size_t(i)] != 0;
    return c;
  }

  void consider(const Vec3& p, std::int32_t f, ClosestPoint<S>& best) const {
    const Vec3 a = V_.row(F_(f, 0)).transpose(), b = V_.row(F_(f, 1)).transpose(), c = V_.row(F_(f, 2)).transpose();
    const TriangleClosestPoint<S> t = closestPointOnTriangle<S>(p, a, b, c);
    if (t.squaredDistance < best.squaredDistance) {
      best.point = t.point;
      best.barycentric = t.barycentric;
      best.squaredDistance = t.squaredDistance;
      best.face = f;
      best.onBoundary = regionOnBoundary(f, t.region);
    }
  }

  void finish(ClosestPoint<S>& c) const {
    if (!c.valid()) return;
    Vec3 n = Vec3::Zero();
    for (int k = 0; k < 3; ++k) n += c.barycentric(k) * N_.row(F_(c.face, k)).transpose();
    const S len = n.norm();
    c.normal = len > S(0) ? Vec3(n / len) : Vec3(FN_.row(c.face).transpose());
  }

  bool regionOnBoundary(std::int32_t f, TriangleRegion r) const {
    switch (r) {
      case TriangleRegion::VertexA: return boundaryVertex_[std::size_t(F_(f, 0))] != 0;
      case TriangleRegion::VertexB: return boundaryVertex_[std::size_t(F_(f, 1))] != 0;
      case TriangleRegion::VertexC: return boundaryVertex_[std::size_t(F_(f, 2))] != 0;
      case TriangleRegion::EdgeAB: return (boundaryEdgeMask_[std::size_t(f)] & 1) != 0;
      case TriangleRegion::EdgeBC: return (boundaryEdgeMask_[std::size_t(f)] & 2) != 0;
      case TriangleRegion::EdgeCA: return (boundaryEdgeMask_[std::size_t(f)] & 4) != 0;
      case TriangleRegion::Face: return false;
    }
    return false;
  }

  void buildMesh() {
    FN_ = ::morphage::faceNormals(V_, F_);
    N_ = ::morphage::vertexNormals(V_, F_, NormalWeighting::Area);
    centroids_.resize(F_.rows(), 3);
    maxRadius_ = 0;
    for (Eigen::Index f = 0; f < F_.rows(); ++f) {
      const Vec3 a = V_.row(F_(f, 0)).transpose(), b = V_.row(F_(f, 1)).transpose(), c = V_.row(F_(f, 2)).transpose();
      const Vec3 m = (a + b + c) / S(3);
      centroids_.row(f) = m.transpose();
      maxRadius_ = std::max({maxRadius_, (a - m).norm(), (b - m).norm(), (c - m).norm()});
    }
    maxRadius_ *= S(1) + S(16) * std::numeric_limits<S>::epsilon();  // rounding of the bound
    // Boundary features: edges used by one face (corner k to k+1 is bit k), their vertices.
    const MeshEdges E = detail::meshEdgesOf(F_);
    boundaryEdgeMask_.assign(std::size_t(F_.rows()), 0);
    boundaryVertex_.assign(std::size_t(V_.rows()), 0);
    for (Eigen::Index f = 0; f < F_.rows(); ++f)
      for (int k = 0; k < 3; ++k) {
        const std::int32_t e = E.faceEdges(f, k);
        if (e >= 0 && E.isBoundary(e)) {
          boundaryEdgeMask_[std::size_t(f)] = std::uint8_t(boundaryEdgeMask_[std::size_t(f)] | (1u << k));
          boundaryVertex_[std::size_t(F_(f, k))] = 1;
          boundaryVertex_[std::size_t(F_(f, (k + 1) % 3))] = 1;
        }
      }
    cloud_.rows = &centroids_;
    tree_ = std::make_unique<Tree>(3, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree_->buildIndex();
  }

  void buildCloud(int neighbours) {
    PointCloudNormalOptions opt;
    opt.neighbours = std::max(3, neighbours);
    PointCloudNormals<S> est = estimatePointCloudNormals(V_, opt);
    N_ = given_.rows() ? given_ : std::move(est.normals);
    boundaryVertex_ = std::move(est.boundary);
    spacing_ = std::move(est.spacing);
    if (given_.rows() == 0) component_ = std::move(est.component);
    cloud_.rows = &V_;
    tree_ = std::make_unique<Tree>(3, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree_->buildIndex();
  }

  PointMatrix<S> V_;
  TriangleMatrix F_;
  PointMatrix<S> given_;  // normals that came with a point cloud (unit), or empty
  std::vector<std::int32_t> component_;  // estimated cloud normals: neighbour-graph part of each point
  PointMatrix<S> N_, FN_, centroids_;
  S maxRadius_ = 0;
  std::vector<std::uint8_t> boundaryEdgeMask_, boundaryVertex_;
  std::vector<S> spacing_;  // clouds: half the mean neighbour distance per point
  detail::RowCloud<S> cloud_;
  std::unique_ptr<Tree> tree_;
};

/// Exact closest point on a mesh (any adapted type) to each row of P (#P by 3); a convenience
/// for one-off queries (build a ClosestPointQuery to query repeatedly).
template <class M>
std::vector<ClosestPoint<mesh_scalar_t<M>>> closestPoints(const M& target, const PointMatrix<mesh_scalar_t<M>>& P) {
  using S = mesh_scalar_t<M>;
  const PointMatrix<S> V = validatedVertices(target, "closestPoints target");
  const TriangleMatrix F = validatedFaces(target, std::size_t(V.rows()), "closestPoints target");
  morphage::requireFinite(P, "closestPoints queries");
  ClosestPointQuery<S> q(V, F);
  std::vector<ClosestPoint<S>> out(std::size_t(P.rows()));
  parallel_for<Eigen::Index>(0, P.rows(), [&](Eigen::Index i) { out[std::size_t(i)] = q.closest(P.row(i).transpose()); },
                             Eigen::Index(256));
  return out;
}

}  // namespace morphage
