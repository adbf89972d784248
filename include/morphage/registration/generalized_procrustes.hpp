/// \file generalized_procrustes.hpp
/// Generalized Procrustes alignment of shapes in correspondence (Gower 1975): every shape is
/// aligned rigidly (optionally with scale) to the mean of all, the mean is recomputed, and the
/// two steps repeat until the mean stops moving. The result is the shapes in one frame, ready to
/// be stacked into data vectors (thesis 2.6) for a PCA model; the first shape fixes the frame
/// (position, orientation and, with scale, size of the mean).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/geometry/mesh_arrays.hpp"
#include "morphage/registration/rigid_alignment.hpp"

namespace morphage {

/// Settings of generalizedProcrustes().
struct GeneralizedProcrustesOptions {
  bool withScale = false;      ///< similarity instead of rigid transforms
  int maxIterations = 100;     ///< safety net; the report says whether the tolerance was met
  double tolerance = 1e-10;    ///< stop when the mean moves less than this, relative to its RMS radius
};

/// Result of generalizedProcrustes(): aligned shapes, their transforms and the report.
template <class S>
struct GeneralizedProcrustesResult {
  std::vector<PointMatrix<S>> aligned;             ///< shape k after transforms[k]
  std::vector<SimilarityTransform<S>> transforms;  ///< maps input shape k into the common frame
  PointMatrix<S> mean;                             ///< mean of the aligned shapes
  int iterations = 0;
  double meanChange = 0;  ///< last relative change of the mean
  bool converged = false;
};

/// Aligns `shapes` (each #V by 3, the same V, vertices in correspondence). Throws InvalidArgument
/// for fewer than 2 shapes, differing vertex counts, fewer than 3 vertices, non-finite values or
/// a degenerate first shape (all points coincident).
template <class S>
GeneralizedProcrustesResult<S> generalizedProcrustes(const std::vector<PointMatrix<S>>& shapes,
                                                     const GeneralizedProcrustesOptions& options = {},
                                                     const ProgressCallback& progress = {}) {
  require(shapes.size() >= 2, "generalizedProcrustes: needs at least 2 shapes, got " + std::to_string(shapes.size()));
  require(options.maxIterations >= 1 && options.tolerance >= 0,
          "generalizedProcrustes: need maxIterations >= 1 and tolerance >= 0");
  const Eigen::Index n = shapes[0].rows();
  require(n >= 3, "generalizedProcrustes: shapes need at least 3 vertices, got " + std::to_string(n));
  for (std::size_t k = 0; k < shapes.size(); ++k) {
    require(shapes[k].rows() == n, "generalizedProcrustes: shape " + std::to_string(k) + " has " +
                                       std::to_string(shapes[k].rows()) + " vertices, shape 0 has " + std::to_string(n));
    requireFinite(shapes[k], "generalizedProcrustes: shape " + std::to_string(k));
  }
  auto rmsRadius = [](const PointMatrix<S>& P) {
    const Eigen::Matrix<S, 1, 3> c = P.colwise().mean();
    return std::sqrt(double((P.rowwise() - c).squaredNorm()) / double(P.rows()));
  };
  const double r0 = rmsRadius(shapes[0]);
  require(r0 > 0, "generalizedProcrustes: shape 0 is degenerate (all vertices coincide)");

  GeneralizedProcrustesResult<S> res;
  res.aligned = shapes;
  res.transforms.assign(shapes.size(), SimilarityTransform<S>());
  PointMatrix<S> mean = shapes[0];
  for (int it = 0; it < options.maxIterations; ++it) {
    reportProgress(progress, "Procrustes", std::size_t(it), std::size_t(options.maxIterations));
    for (std::size_t k = 0; k < shapes.size(); ++k) {
      res.transforms[k] = umeyamaTransform(shapes[k], mean, options.withScale);
      res.aligned[k] = res.transforms[k].apply(shapes[k]);
    }
    PointMatrix<S> next = PointMatrix<S>::Zero(n, 3);
    for (const auto& a : res.aligned) next += a;
    next /= S(shapes.size());
    // Keep the frame of shape 0: re-align the new mean to it (otherwise the mean drifts and, with
    // scale, shrinks towards a point).
    next = umeyamaTransform(next, shapes[0], options.withScale).apply(next);
    res.meanChange = std::sqrt(double((next - mean).squaredNorm()) / double(n)) / r0;
    mean = next;
    res.iterations = it + 1;
    if (res.meanChange <= options.tolerance) {
      res.converged = true;
      break;
    }
  }
  // Final alignment to the final mean, so aligned and transforms agree with it exactly.
  for (std::size_t k = 0; k < shapes.size(); ++k) {
    res.transforms[k] = umeyamaTransform(shapes[k], mean, options.withScale);
    res.aligned[k] = res.transforms[k].apply(shapes[k]);
  }
  res.mean = mean;
  reportProgress(progress, "Procrustes", std::size_t(options.maxIterations), std::size_t(options.maxIterations));
  return res;
}

}  // namespace morphage
