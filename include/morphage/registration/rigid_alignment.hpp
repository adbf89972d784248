/// \file rigid_alignment.hpp
/// Rigid and similarity alignment: the closed form of Umeyama (1991) from point pairs, and rigid
/// ICP (point-to-point, trimmed) as the start for non-rigid registration.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/geometry/closest_point.hpp"

namespace morphage {

/// x -> scale * R x + t.
template <class S>
struct SimilarityTransform {
  Eigen::Matrix<S, 3, 3> rotation = Eigen::Matrix<S, 3, 3>::Identity();  ///< proper rotation (det +1)
  Eigen::Matrix<S, 3, 1> translation = Eigen::Matrix<S, 3, 1>::Zero();
  S scale = S(1);

  Eigen::Matrix<S, 3, 1> apply(const Eigen::Matrix<S, 3, 1>& x) const { return scale * (rotation * x) + translation; }
  /// Applies the transform to every row of a #N by 3 matrix.
  PointMatrix<S> apply(const PointMatrix<S>& P) const {
    PointMatrix<S> out(P.rows(), 3);
    for (Eigen::Index i = 0; i < P.rows(); ++i) out.row(i) = apply(Eigen::Matrix<S, 3, 1>(P.row(i).transpose())).transpose();
    return out;
  }
  /// 4 x 4 homogeneous matrix.
  Eigen::Matrix<S, 4, 4> matrix() const {
    Eigen::Matrix<S, 4, 4> M = Eigen::Matrix<S, 4, 4>::Identity();
    M.template topLeftCorner<3, 3>() = scale * rotation;
    M.template topRightCorner<3, 1>() = translation;
    return M;
  }
  /// this after `first`: x -> this(first(x)).
  SimilarityTransform compose(const SimilarityTransform& first) const {
    SimilarityTransform r;
    r.rotation = rotation * first.rotation;
    r.scale = scale * first.scale;
    r.translation = scale * (rotation * first.translation) + translation;
    return r;
  }
};

/// Least-squares similarity (withScale) or rigid transform mapping rows of `source` onto rows
/// of `target` (both #N by 3, N >= 3 non-collinear for a unique rotation), optionally weighted
/// (#N non-negative weights). Umeyama's closed form via the SVD of the cross-covariance, with
/// the reflection fix. Throws InvalidArgument for mismatched sizes, too few points or
/// non-finite input.
template <class S>
SimilarityTransform<S> umeyamaTransform(const PointMatrix<S>& source, const PointMatrix<S>& target, bool withScale,
                               const Eigen::Matrix<S, Eigen::Dynamic, 1>& weights = Eigen::Matrix<S, Eigen::Dynamic, 1>()) {
  if (source.rows() != target.rows())
    throw InvalidArgument("umeyamaTransform: " + std::to_string(source.rows()) + " source points but " +
                          std::to_string(target.rows()) + " target points");
  if (source.rows() < 3) throw InvalidArgument("umeyamaTransform: needs at least 3 point pairs, got " + std::to_string(source.rows()));
  if (weights.size() != 0 && weights.size() != source.rows())
    throw InvalidArgument("umeyamaTransform: " + std::to_string(weights.size()) + " weights for " + std::to_string(source.rows()) + " pairs");
  morphage::requireFinite(source, "umeyamaTransform source");
  morphage::requireFinite(target, "umeyamaTransform target");
  using V3 = Eigen::Matrix<double, 3, 1>;
  const Eigen::Index n = source.rows();
  Eigen::VectorXd w = weights.size() ? Eigen::VectorXd(weights.template cast<double>()) : Eigen::VectorXd::Ones(n);
  if ((w.array() < 0).any() || !(w.sum() > 0)) throw InvalidArgument("umeyamaTransform: weights must be non-negative with a positive sum");
  w /= w.sum();
  V3 ms = V3::Zero(), mt = V3::Zero();
  for (Eigen::Index i = 0; i < n; ++i) {
    ms += w(i) * source.row(i).transpose().template cast<double>();
    mt += w(i) * target.row(i).transpose().template cast<double>();
  }
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  double varS = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const V3 a = source.row(i).transpose().template cast<double>() - ms;
    const V3 b = target.row(i).transpose().template cast<double>() - mt;
    C += w(i) * b * a.transpose();
    varS += w(i) * a.squaredNorm();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d d(1, 1, 1);
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) d(2) = -1;
  const Eigen::Matrix3d R = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
  const double s = withScale ? (varS > 0 ? svd.singularValues().dot(d) / varS : 1.0) : 1.0;
  SimilarityTransform<S> T;
  T.rotation = R.cast<S>();
  T.scale = S(s);
  T.translation = (mt - s * R * ms).cast<S>();
  return T;
}

/// Options of rigidICP.
struct RigidICPOptions {
  int maxIterations = 50;          ///< upper bound on iterations
  double tolerance = 1e-7;         ///< stop when the RMS change of the transformed points is below this (units of the data)
  double trimFraction = 0.9;       ///< use the closest this fraction of pairs (robust to partial overlap)
  bool withScale = false;          ///< estimate a similarity instead of a rigid motion
};

/// What rigidICP did.
template <class S>
struct RigidICPReport {
  SimilarityTransform<S> transform;  ///< maps the source onto the target
  int iterations = 0;
  double rmsDistance = 0;            ///< RMS of the kept pairs' distances at the end
  bool converged = false;
};

/// Rigid (or similarity) ICP of the points `source` (#N by 3) onto `target` (a ClosestPointQuery
/// over a mesh or point cloud), starting from `initial`. Point-to-point, exact closest points,
/// the `trimFraction` nearest pairs per iteration.
template <class S>
RigidICPReport<S> rigidICP(const PointMatrix<S>& source, const ClosestPointQuery<S>& target,
                           const SimilarityTransform<S>& initial = {}, const RigidICPOptions& options = {},
                           const ProgressCallback& progress = {}) {
  if (source.rows() < 3) throw InvalidArgument("rigidICP: needs at least 3 source points, got " + std::to_string(source.rows()));
  if (!(options.trimFraction > 0 && options.trimFraction <= 1))
    throw InvalidArgument("rigidICP: trimFraction must be in (0, 1], got " + std::to_string(options.trimFraction));
  morphage::requireFinite(source, "rigidICP source");
  RigidICPReport<S> rep;
  rep.transform = initial;
  PointMatrix<S> cur = initial.apply(source);
  const Eigen::Index n = source.rows();
  PointMatrix<S> match(n, 3);
  std::vector<S> d2(static_cast<std::size_t>(n));
  for (int it = 0; it < options.maxIterations; ++it) {
    reportProgress(progress, "rigid ICP", std::size_t(it), std::size_t(options.maxIterations));
    parallel_for<Eigen::Index>(0, n, [&](Eigen::Index i) {
      const ClosestPoint<S> c = target.closest(cur.row(i).transpose());
      match.row(i) = c.point.transpose();
      d2[std::size_t(i)] = c.squaredDistance;
    }, Eigen::Index(256));
    std::vector<S> sorted = d2;
    const std::size_t keep = std::max<std::size_t>(3, std::size_t(std::ceil(options.trimFraction * double(n))));
    std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(std::min(keep, sorted.size()) - 1), sorted.end());
    const S cutoff = sorted[std::min(keep, sorted.size()) - 1];
    Eigen::Matrix<S, Eigen::Dynamic, 1> w(n);
    double sum = 0;
    int used = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      w(i) = d2[std::size_t(i)] <= cutoff ? S(1) : S(0);
      if (w(i) > 0) {
        sum += double(d2[std::size_t(i)]);
        ++used;
      }
    }
    rep.rmsDistance = std::sqrt(sum / std::max(1, used));
    const SimilarityTransform<S> step = umeyamaTransform<S>(cur, match, options.withScale, w);
    const PointMatrix<S> next = step.apply(cur);
    const double change = std::sqrt((next - cur).squaredNorm() / double(n));
    cur = next;
    rep.transform = step.compose(rep.transform);
    rep.iterations = it + 1;
    if (change < options.tolerance) {
      rep.converged = true;
      break;
    }
  }
  return rep;
}

}  // namespace morphage
