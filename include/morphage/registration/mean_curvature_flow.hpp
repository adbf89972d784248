/// \file mean_curvature_flow.hpp
/// Mean curvature flow of a depth map's graph with missing data (thesis 2.2.1, eq. 2.1-2.2):
///
///   dU/dt = Q div(grad U / Q),   Q = sqrt(1 + |grad U|^2),
///
/// and the conversion of the smoothed depths back to 3D points.
///
/// Scheme (semi-implicit, coefficients frozen at the old time level, as Deckelnick and Dziuk):
///
///   U_p^{n+1} / Q_p + tau/h^2 sum_{q ~ p} g_pq (U_p^{n+1} - U_q^{n+1}) = U_p^n / Q_p,
///   g_pq = 2 / (Q_p + Q_q),
///
/// over the 4-neighbours q of p that are valid too (missing pixels neither move nor exchange
/// flux: zero-flux boundary at holes). Q_p uses central differences where both neighbours are
/// valid and one-sided ones otherwise. Each step is a symmetric positive definite M-matrix
/// system, solved by Jacobi-preconditioned CG. Why semi-implicit: depth units are arbitrary (mm
/// depth over a pixel grid makes |grad U| large or small), and the explicit scheme is stable only
/// for tau <= h^2 / 4 (more precisely h^2 min Q / 4); the frozen-coefficient scheme is stable for
/// every step (a discrete maximum principle holds: values stay within their old range), so the
/// thesis's 100 steps of 0.02 are stable for any spacing.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/image/image.hpp"

namespace morphage {

/// Options of meanCurvatureFlow.
struct MeanCurvatureFlowOptions {
  int iterations = 100;      ///< time steps (thesis: 100)
  double step = 0.02;        ///< tau (thesis: 0.02), in the time unit of eq. 2.2
  double spacing = 1.0;      ///< grid spacing h, in depth units
  double tolerance = 1e-10;  ///< CG: relative residual per step
  int maxCGIterations = 1000;///< CG iterations per step at most
};

/// What meanCurvatureFlow did.
struct MeanCurvatureFlowReport {
  int iterations = 0;         ///< time steps done
  long cgIterations = 0;      ///< CG iterations over all steps
  double maxResidual = 0;     ///< largest final relative CG residual of any step
  bool converged = true;      ///< every step's CG reached the tolerance
};

namespace detail {
/// Q = sqrt(1 + |grad U|^2) per valid pixel (central or one-sided differences over valid neighbours).
inline std::vector<double> mcfQ(const std::vector<double>& U, const std::vector<std::uint8_t>& valid, int w, int h, double sp) {
  std::vector<double> Q(U.size(), 1.0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
      if (!valid[p]) continue;
      auto diff = [&](bool hasM, std::size_t m, bool hasP, std::size_t pp) {
        if (hasM && hasP) return (U[pp] - U[m]) / (2 * sp);
        if (hasP) return (U[pp] - U[p]) / sp;
        if (hasM) return (U[p] - U[m]) / sp;
        return 0.0;
      };
      const bool l = x > 0 && valid[p - 1], r = x + 1 < w && valid[p + 1];
      const bool u = y > 0 && valid[p - std::size_t(w)], d = y + 1 < h && valid[p + std::size_t(w)];
      const double gx = diff(l, p - 1, r, p + 1);
      const double gy = diff(u, p - std::size_t(w), d, p + std::size_t(w));
      Q[p] = std::sqrt(1.0 + gx * gx + gy * gy);
    }
  return Q;
}
}  // namespace detail

/// One or more mean-curvature-flow steps on `depth` (1 channel, W x H, in place); `mask`
/// (W x H, nonzero = valid) marks the data; missing pixels keep their values. Throws
/// InvalidArgument for mismatched sizes, bad options or non-finite valid depths.
template <class S>
MeanCurvatureFlowReport meanCurvatureFlow(ImageView<S> depth, ImageView<const std::uint8_t> mask,
                                          const MeanCurvatureFlowOptions& options = {},
                                          const ProgressCallback& progress = {}) {
  if (depth.channels() != 1) throw InvalidArgument("meanCurvatureFlow: depth must have 1 channel, got " + std::to_string(depth.channels()));
  if (mask.channels() != 1 || mask.width() != depth.width() || mask.height() != depth.height())
    throw InvalidArgument("meanCurvatureFlow: mask is " + std::to_string(mask.width()) + "x" + std::to_string(mask.height()) + "x" +
                          std::to_string(mask.channels()) + ", expected " + std::to_string(depth.width()) + "x" +
                          std::to_string(depth.height()) + "x1");
  if (options.iterations < 0) throw InvalidArgument("meanCurvatureFlow: iterations must be >= 0");
  if (!(options.step > 0) || !std::isfinite(options.step)) throw InvalidArgument("meanCurvatureFlow: step must be positive");
  if (!(options.spacing > 0) || !std::isfinite(options.spacing)) throw InvalidArgument("meanCurvatureFlow: spacing must be positive");
  const int w = int(depth.width()), h = int(depth.height());
  const std::size_t n = std::size_t(w) * std::size_t(h);
  std::vector<double> U(n);
  std::vector<std::uint8_t> valid(n);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
      valid[p] = mask(std::size_t(x), std::size_t(y)) != 0;
      U[p] = double(depth(std::size_t(x), std::size_t(y)));
      if (valid[p] && !std::isfinite(U[p]))
        throw InvalidArgument("meanCurvatureFlow: non-finite depth at valid pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")");
    }
  MeanCurvatureFlowReport rep;
  const double c = options.step / (options.spacing * options.spacing);
  std::vector<double> diag(n), right(n, 0.0), down(n, 0.0), b(n), r(n), z(n), pv(n), Ap(n), X(n);
  auto apply = [&](const std::vector<double>& v, std::vector<double>& out) {
    parallel_for<int>(0, h, [&](int y) {
      for (int x = 0; x < w; ++x) {
        const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
        if (!valid[p]) {
          out[p] = 0;
          continue;
        }
        double s = diag[p] * v[p];
        if (x + 1 < w) s -= right[p] * v[p + 1];
        if (x > 0) s -= right[p - 1] * v[p - 1];
        if (y + 1 < h) s -= down[p] * v[p + std::size_t(w)];
        if (y > 0) s -= down[p - std::size_t(w)] * v[p - std::size_t(w)];
        out[p] = s;
      }
    }, 16);
  };
  auto dot = [&](const std::vector<double>& a, const std::vector<double>& bb) {
    double s = 0;
    for (std::size_t p = 0; p < n; ++p) s += a[p] * bb[p];
    return s;
  };
  for (int it = 0; it < options.iterations; ++it) {
    reportProgress(progress, "mean curvature flow", std::size_t(it), std::size_t(options.iterations));
    const std::vector<double> Q = detail::mcfQ(U, valid, w, h, options.spacing);
    for (std::size_t p = 0; p < n; ++p) diag[p] = valid[p] ? 1.0 / Q[p] : 1.0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
        right[p] = down[p] = 0;
        if (!valid[p]) continue;
        if (x + 1 < w && valid[p + 1]) {
          const double g = c * 2.0 / (Q[p] + Q[p + 1]);
          right[p] = g;
          diag[p] += g;
          diag[p + 1] += g;
        }
        if (y + 1 < h && valid[p + std::size_t(w)]) {
          const double g = c * 2.0 / (Q[p] + Q[p + std::size_t(w)]);
          down[p] = g;
          diag[p] += g;
          diag[p + std::size_t(w)] += g;
        }
      }
    for (std::size_t p = 0; p < n; ++p) b[p] = valid[p] ? U[p] / Q[p] : 0.0;
    // Jacobi-preconditioned CG, warm-started at U^n
    X = U;
    for (std::size_t p = 0; p < n; ++p)
      if (!valid[p]) X[p] = 0;
    apply(X, Ap);
    for (std::size_t p = 0; p < n; ++p) r[p] = b[p] - Ap[p];
    const double bn = std::sqrt(std::max(dot(b, b), 1e-300));
    for (std::size_t p = 0; p < n; ++p) z[p] = r[p] / diag[p];
    pv = z;
    double rz = dot(r, z), rel = std::sqrt(dot(r, r)) / bn;
    int k = 0;
    for (; k < options.maxCGIterations && rel > options.tolerance; ++k) {
      apply(pv, Ap);
      const double pAp = dot(pv, Ap);
      if (!(pAp > 0)) break;
      const double a = rz / pAp;
      for (std::size_t p = 0; p < n; ++p) {
        X[p] += a * pv[p];
        r[p] -= a * Ap[p];
      }
      for (std::size_t p = 0; p < n; ++p) z[p] = r[p] / diag[p];
      const double rzNew = dot(r, z);
      const double beta = rzNew / rz;
      rz = rzNew;
      for (std::size_t p = 0; p < n; ++p) pv[p] = z[p] + beta * pv[p];
      rel = std::sqrt(dot(r, r)) / bn;
    }
    rep.cgIterations += k;
    rep.maxResidual = std::max(rep.maxResidual, rel);
    if (rel > options.tolerance) rep.converged = false;
    for (std::size_t p = 0; p < n; ++p)
      if (valid[p]) U[p] = X[p];
    rep.iterations = it + 1;
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t p = std::size_t(y) * std::size_t(w) + std::size_t(x);
      if (valid[p]) depth(std::size_t(x), std::size_t(y)) = S(U[p]);
    }
  return rep;
}

/// How depths relate to 3D points: camera-frame z is the depth; points are
/// rotation^T * (camera-frame point) + center.
struct DepthCamera {
  bool perspective = false;  ///< pinhole (fx, fy, cx, cy) or orthographic (spacing per pixel)
  double fx = 1, fy = 1, cx = 0, cy = 0;  ///< pinhole intrinsics in pixels
  double spacing = 1;        ///< orthographic: world units per pixel; pixel (x, y) -> (x*spacing, y*spacing)
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< world -> camera
  Eigen::Vector3d center = Eigen::Vector3d::Zero();        ///< camera position in world units
};

/// Back-projects a depth map to a geometry map (W x H x 3, world coordinates); missing pixels
/// get NaN. Pinhole: camera point = z ((x - cx)/fx, (y - cy)/fy, 1); orthographic:
/// (x spacing, y spacing, z).
template <class S>
Image<S> depthToGeometryMap(ImageView<const S> depth, ImageView<const std::uint8_t> mask, const DepthCamera& camera) {
  if (depth.channels() != 1 || mask.width() != depth.width() || mask.height() != depth.height() || mask.channels() != 1)
    throw InvalidArgument("depthToGeometryMap: depth and mask must be W x H x 1 of the same size");
  if (camera.perspective && (!(camera.fx != 0) || !(camera.fy != 0)))
    throw InvalidArgument("depthToGeometryMap: focal lengths must be non-zero");
  Image<S> out(depth.width(), depth.height(), 3, std::numeric_limits<S>::quiet_NaN());
  for (std::size_t y = 0; y < depth.height(); ++y)
    for (std::size_t x = 0; x < depth.width(); ++x) {
      if (!mask(x, y)) continue;
      const double z = double(depth(x, y));
      Eigen::Vector3d pc = camera.perspective ? Eigen::Vector3d(z * (double(x) - camera.cx) / camera.fx, z * (double(y) - camera.cy) / camera.fy, z)
                                              : Eigen::Vector3d(double(x) * camera.spacing, double(y) * camera.spacing, z);
      const Eigen::Vector3d pw = camera.rotation.transpose() * pc + camera.center;
      for (int k = 0; k < 3; ++k) out(x, y, std::size_t(k)) = S(pw(k));
    }
  return out;
}

/// Depth (camera-frame z) of every valid pixel of a geometry map (W x H x 3 world points).
template <class S>
Image<S> geometryMapToDepth(ImageView<const S> geometry, ImageView<const std::uint8_t> mask, const DepthCamera& camera) {
  if (geometry.channels() != 3 || mask.width() != geometry.width() || mask.height() != geometry.height())
    throw InvalidArgument("geometryMapToDepth: geometry must be W x H x 3 and the mask W x H");
  Image<S> out(geometry.width(), geometry.height(), 1, S(0));
  for (std::size_t y = 0; y < geometry.height(); ++y)
    for (std::size_t x = 0; x < geometry.width(); ++x) {
      if (!mask(x, y)) continue;
      const Eigen::Vector3d pw(double(geometry(x, y, 0)), double(geometry(x, y, 1)), double(geometry(x, y, 2)));
      out(x, y) = S((camera.rotation * (pw - camera.center)).z());
    }
  return out;
}

/// Moves the points of a geometry map to new depths along their viewing rays (perspective: the
/// ray through the camera centre; orthographic: the camera's z axis), keeping their pixels:
/// the "conversion back to the original three-dimensional representation" after smoothing.
template <class S>
void applyDepthToGeometryMap(ImageView<S> geometry, ImageView<const S> newDepth, ImageView<const std::uint8_t> mask,
                             const DepthCamera& camera) {
  if (geometry.channels() != 3 || newDepth.width() != geometry.width() || newDepth.height() != geometry.height() ||
      mask.width() != geometry.width() || mask.height() != geometry.height())
    throw InvalidArgument("applyDepthToGeometryMap: geometry (W x H x 3), depth and mask (W x H) must match");
  for (std::size_t y = 0; y < geometry.height(); ++y)
    for (std::size_t x = 0; x < geometry.width(); ++x) {
      if (!mask(x, y)) continue;
      const Eigen::Vector3d pw(double(geometry(x, y, 0)), double(geometry(x, y, 1)), double(geometry(x, y, 2)));
      Eigen::Vector3d pc = camera.rotation * (pw - camera.center);
      const double z = double(newDepth(x, y));
      if (camera.perspective) {
        if (pc.z() == 0) throw InvalidArgument("applyDepthToGeometryMap: a point lies in the camera plane (depth 0)");
        pc *= z / pc.z();
      } else {
        pc.z() = z;
      }
      const Eigen::Vector3d out = camera.rotation.transpose() * pc + camera.center;
      for (int k = 0; k < 3; ++k) geometry(x, y, std::size_t(k)) = S(out(k));
    }
}

}  // namespace morphage
