/// \file point_cloud_normals.hpp
/// Normals of an unstructured point cloud: PCA of each point's k nearest neighbours (the normal
/// is the direction of least variance), oriented consistently over the neighbour graph (Hoppe et
/// al. 1992), with a boundary flag and the local point spacing. Scans that come with normals
/// should use those instead (they know the sensor side); this is for clouds that do not.
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <nanoflann.hpp>

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/geometry/mesh_arrays.hpp"

namespace morphage {

namespace detail {
/// nanoflann dataset over the rows of a #N by 3 row-major matrix (held by pointer: the owner
/// keeps the matrix alive for the tree's whole life).
template <class S>
struct RowCloud {
  const PointMatrix<S>* rows = nullptr;
  std::size_t kdtree_get_point_count() const { return std::size_t(rows->rows()); }
  S kdtree_get_pt(std::size_t i, std::size_t d) const { return (*rows)(Eigen::Index(i), Eigen::Index(d)); }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const { return false; }
};
}  // namespace detail

/// Settings of estimatePointCloudNormals().
struct PointCloudNormalOptions {
  int neighbours = 16;                 ///< k nearest points (the point itself included), >= 3
  double boundaryGap = 0.8 * kPi;      ///< a point is on the boundary when its neighbours leave an
                                       ///< empty sector wider than this (radians) in the tangent plane
};

/// Result of estimatePointCloudNormals().
template <class S>
struct PointCloudNormals {
  PointMatrix<S> normals;              ///< #V by 3 unit normals (zero rows when k < 3 points exist)
  std::vector<std::uint8_t> boundary;  ///< #V flags: 1 on the cloud's boundary
  std::vector<S> spacing;              ///< #V: half the mean distance to the neighbours
  /// #V: the connected part of the neighbour graph each point belongs to (0, 1, ...). Each part
  /// is oriented consistently; its global sign is a guess that a caller with better knowledge
  /// (a roughly aligned reference surface, the sensor position) may flip part by part.
  std::vector<std::int32_t> component;
};

/// Estimates oriented normals of the cloud V (#V by 3). Orientation: every connected part of the
/// k-nearest-neighbour graph is grown as a tree, always taking the neighbour whose normal is most
/// parallel next, and each normal is flipped to agree with its parent; a part starts at its point
/// farthest from the centroid, oriented away from the centroid (outwards for closed scans and for
/// open, mask-like ones). O(#V k log #V). Throws InvalidArgument for non-finite points or k < 3.
template <class S>
PointCloudNormals<S> estimatePointCloudNormals(const PointMatrix<S>& V, const PointCloudNormalOptions& options = {}) {
  using Vec3 = Eigen::Matrix<S, 3, 1>;
  require(options.neighbours >= 3, "estimatePointCloudNormals: neighbours must be >= 3, got " +
                                       std::to_string(options.neighbours));
  requireFinite(V, "estimatePointCloudNormals points");
  const Eigen::Index n = V.rows();
  PointCloudNormals<S> out;
  out.normals.setZero(n, 3);
  out.boundary.assign(std::size_t(n), 0);
  out.spacing.assign(std::size_t(n), S(0));
  out.component.assign(std::size_t(n), 0);
  const std::size_t k = std::min<std::size_t>(std::size_t(options.neighbours), std::size_t(n));
  if (k < 3) return out;

  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<S, detail::RowCloud<S>>,
                                                   detail::RowCloud<S>, 3, std::uint32_t>;
  detail::RowCloud<S> cloud;
  cloud.rows = &V;
  Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  tree.buildIndex();

  std::vector<std::uint32_t> knn(std::size_t(n) * k, 0);
  std::vector<std::uint8_t> count(std::size_t(n), 0);
  PointMatrix<S>& N = out.normals;
  parallel_for<Eigen::Index>(0, n, [&](Eigen::Index i) {
    std::uint32_t* idx = knn.data() + std::size_t(i) * k;
    std::vector<S> d2(k);
    const Vec3 p = V.row(i).transpose();
    const std::size_t got = tree.knnSearch(p.data(), k, idx, d2.data());
    count[std::size_t(i)] = std::uint8_t(got);
    // local spacing: half the mean distance to the neighbours (idx[0] is p itself)
    S sum = 0;
    for (std::size_t j = 1; j < got; ++j) sum += std::sqrt(d2[j]);
    out.spacing[std::size_t(i)] = got > 1 ? S(0.5) * sum / S(got - 1) : S(0);
    Vec3 mean = Vec3::Zero();
    for (std::size_t j = 0; j < got; ++j) mean += V.row(Eigen::Index(idx[j])).transpose();
    mean /= S(got);
    Eigen::Matrix<S, 3, 3> C = Eigen::Matrix<S, 3, 3>::Zero();
    for (std::size_t j = 0; j < got; ++j) {
      const Vec3 d = V.row(Eigen::Index(idx[j])).transpose() - mean;
      C += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<S, 3, 3>> es(C);
    N.row(i) = es.eigenvectors().col(0).normalized().transpose();  // smallest eigenvalue
    // Boundary: a wide empty sector around p among its neighbours, seen in the tangent plane.
    const Vec3 t1 = es.eigenvectors().col(2), t2 = es.eigenvectors().col(1);
    std::vector<double> angles;
    for (std::size_t j = 0; j < got; ++j) {
      const Vec3 d = V.row(Eigen::Index(idx[j])).transpose() - p;
      if (d.squaredNorm() > S(0)) angles.push_back(std::atan2(double(d.dot(t2)), double(d.dot(t1))));
    }
    std::sort(angles.begin(), angles.end());
    double gap = angles.empty() ? 7.0 : angles.front() + 2 * kPi - angles.back();
    for (std::size_t j = 1; j < angles.size(); ++j) gap = std::max(gap, angles[j] - angles[j - 1]);
    out.boundary[std::size_t(i)] = gap > options.boundaryGap ? 1 : 0;
  }, Eigen::Index(256));

  // Consistent orientation by minimum-spanning-tree-like propagation from the outermost points.
  const Vec3 centroid = V.colwise().mean().transpose();
  std::vector<std::int32_t> order(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) order[std::size_t(i)] = std::int32_t(i);
  std::vector<S> radius(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) radius[std::size_t(i)] = (V.row(i).transpose() - centroid).squaredNorm();
  std::sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
    return radius[std::size_t(a)] > radius[std::size_t(b)] || (radius[std::size_t(a)] == radius[std::size_t(b)] && a < b);
  });
  std::vector<std::uint8_t> done(static_cast<std::size_t>(n), 0);
  using Item = std::pair<S, std::pair<std::int32_t, std::int32_t>>;  // (cost, (node, parent))
  std::vector<Item> heap;
  const auto cmp = [](const Item& a, const Item& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); };
  std::int32_t part = -1;
  for (std::int32_t seed : order) {
    if (done[std::size_t(seed)]) continue;
    ++part;
    const Vec3 outwards = V.row(seed).transpose() - centroid;
    if (N.row(seed).dot(outwards.transpose()) < S(0)) N.row(seed) *= S(-1);
    heap.clear();
    heap.push_back({S(0), {seed, seed}});
    while (!heap.empty()) {
      std::pop_heap(heap.begin(), heap.end(), cmp);
      const Item it = heap.back();
      heap.pop_back();
      const std::int32_t i = it.second.first, parent = it.second.second;
      if (done[std::size_t(i)]) continue;
      done[std::size_t(i)] = 1;
      out.component[std::size_t(i)] = part;
      if (i != parent && N.row(i).dot(N.row(parent)) < S(0)) N.row(i) *= S(-1);
      for (std::size_t j = 0; j < count[std::size_t(i)]; ++j) {
        const std::int32_t q = std::int32_t(knn[std::size_t(i) * k + j]);
        if (done[std::size_t(q)]) continue;
        heap.push_back({S(1) - std::abs(N.row(i).dot(N.row(q))), {q, i}});
        std::push_heap(heap.begin(), heap.end(), cmp);
      }
    }
  }
  return out;
}

}  // namespace morphage
