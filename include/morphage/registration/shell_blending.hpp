/// \file shell_blending.hpp
/// Geometry blending of overlapping scanner shells (thesis 2.2.2): per geometry-map entry a
/// logistic weight of the distance to missing data (eq. 2.3, from an exact Euclidean distance
/// transform), the normal map by finite differences (2.4), the normal-to-view weight (2.5), their
/// combination (2.6), and after registration the weighted blend of the shells' vertices (2.7).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/geometry/mesh_arrays.hpp"
#include "morphage/image/distance_transform.hpp"
#include "morphage/image/image.hpp"

namespace morphage {

/// Eq. 2.3: a = 1 / (1 + exp(-(d - o) s)) for every entry of a distance map (pixels).
inline Image<double> logisticBorderWeight(const Image<double>& distance, double offset, double slope) {
  if (!std::isfinite(offset) || !std::isfinite(slope)) throw InvalidArgument("logisticBorderWeight: offset and slope must be finite");
  Image<double> a(distance.width(), distance.height(), 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = distance.pixels()[i];
    a.pixels()[i] = d == std::numeric_limits<double>::infinity() ? 1.0 : 1.0 / (1.0 + std::exp(-(d - offset) * slope));
  }
  return a;
}

/// Distance of every entry to the nearest missing entry (mask == 0) or the map's edge, in
/// pixels (0 on missing entries): the "distance from the border of the valid geometry map".
inline Image<double> borderDistance(ImageView<const std::uint8_t> mask) {
  Image<std::uint8_t> missing(mask.width(), mask.height(), 1, 0);
  for (std::size_t y = 0; y < mask.height(); ++y)
    for (std::size_t x = 0; x < mask.width(); ++x) missing(x, y) = mask(x, y) ? 0 : 1;
  return distanceTransform(missing.view(), true);
}

/// Eq. 2.4: unit normals of a geometry map (W x H x 3) from finite-difference gradients (central
/// where both neighbours are valid, one-sided otherwise); zero where undefined. The sign follows
/// grad_u x grad_v (u along x, v along y).
template <class S>
Image<double> geometryNormalMap(ImageView<const S> geometry, ImageView<const std::uint8_t> mask) {
  if (geometry.channels() != 3 || mask.width() != geometry.width() || mask.height() != geometry.height())
    throw InvalidArgument("geometryNormalMap: geometry must be W x H x 3 and the mask W x H");
  const std::size_t W = geometry.width(), H = geometry.height();
  Image<double> N(W, H, 3, 0.0);
  auto P = [&](std::size_t x, std::size_t y) {
    return Eigen::Vector3d(double(geometry(x, y, 0)), double(geometry(x, y, 1)), double(geometry(x, y, 2)));
  };
  auto ok = [&](long x, long y) { return x >= 0 && y >= 0 && x < long(W) && y < long(H) && mask(std::size_t(x), std::size_t(y)); };
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) {
      if (!mask(x, y)) continue;
      auto grad = [&](long dx, long dy) -> Eigen::Vector3d {
        const long xm = long(x) - dx, ym = long(y) - dy, xp = long(x) + dx, yp = long(y) + dy;
        if (ok(xm, ym) && ok(xp, yp)) return 0.5 * (P(std::size_t(xp), std::size_t(yp)) - P(std::size_t(xm), std::size_t(ym)));
        if (ok(xp, yp)) return P(std::size_t(xp), std::size_t(yp)) - P(x, y);
        if (ok(xm, ym)) return P(x, y) - P(std::size_t(xm), std::size_t(ym));
        return Eigen::Vector3d::Zero();
      };
      const Eigen::Vector3d n = grad(1, 0).cross(grad(0, 1));
      const double len = n.norm();
      if (len > 0)
        for (int k = 0; k < 3; ++k) N(x, y, std::size_t(k)) = n(k) / len;
    }
  return N;
}

/// Eq. 2.5: b = <n, c> with c the unit direction from the surface towards the scanner camera,
/// clamped at 0 (surfaces facing away get no trust).
inline Image<double> viewWeight(const Image<double>& normals, const Eigen::Vector3d& towardsCamera) {
  if (normals.channels() != 3) throw InvalidArgument("viewWeight: expected a 3-channel normal map");
  if (!(towardsCamera.norm() > 0)) throw InvalidArgument("viewWeight: the viewing direction is zero");
  const Eigen::Vector3d c = towardsCamera.normalized();
  Image<double> b(normals.width(), normals.height(), 1, 0.0);
  for (std::size_t y = 0; y < normals.height(); ++y)
    for (std::size_t x = 0; x < normals.width(); ++x)
      b(x, y) = std::max(0.0, normals(x, y, 0) * c(0) + normals(x, y, 1) * c(1) + normals(x, y, 2) * c(2));
  return b;
}

/// Parameters of shellWeights (eq. 2.3 and 2.6).
struct ShellWeightOptions {
  double offset = 5.0;  ///< o, pixels
  double slope = 1.0;   ///< s, 1/pixels
  double lambda1 = 1.0; ///< exponent of the border weight
  double lambda2 = 1.0; ///< exponent of the view weight
};

/// Eq. 2.6: w = a^lambda1 b^lambda2 per geometry-map entry (0 on missing entries).
template <class S>
Image<double> shellWeights(ImageView<const S> geometry, ImageView<const std::uint8_t> mask, const Eigen::Vector3d& towardsCamera,
                           const ShellWeightOptions& o = {}) {
  const Image<double> a = logisticBorderWeight(borderDistance(mask), o.offset, o.slope);
  const Image<double> b = viewWeight(geometryNormalMap(geometry, mask), towardsCamera);
  Image<double> w(a.width(), a.height(), 1, 0.0);
  for (std::size_t y = 0; y < w.height(); ++y)
    for (std::size_t x = 0; x < w.width(); ++x)
      w(x, y) = mask(x, y) ? std::pow(a(x, y), o.lambda1) * std::pow(b(x, y), o.lambda2) : 0.0;
  return w;
}

/// Eq. 2.7 after registration: shells j = 0..k-1 in the template's topology (#V by 3 each) with
/// weights w_ij (#V each; 0 where shell j has no data at vertex i). The thesis writes
/// v_i = 1/n sum_j w_ij v_ij, a convex combination only when the weights sum to n; we normalise
/// per vertex, v_i = sum_j w_ij v_ij / sum_j w_ij. Vertices without any weight keep `fallback`
/// (e.g. the registered template) when given, else NaN.
inline PointMatrix<double> blendShells(const std::vector<PointMatrix<double>>& shells, const std::vector<Eigen::VectorXd>& weights,
                                       const PointMatrix<double>* fallback = nullptr) {
  if (shells.empty() || shells.size() != weights.size())
    throw InvalidArgument("blendShells: " + std::to_string(shells.size()) + " shells and " + std::to_string(weights.size()) + " weight vectors");
  const Eigen::Index n = shells[0].rows();
  for (std::size_t j = 0; j < shells.size(); ++j) {
    if (shells[j].rows() != n || weights[j].size() != n)
      throw InvalidArgument("blendShells: shell " + std::to_string(j) + " has " + std::to_string(shells[j].rows()) + " vertices and " +
                            std::to_string(weights[j].size()) + " weights, expected " + std::to_string(n));
    if ((weights[j].array() < 0).any() || !weights[j].allFinite())
      throw InvalidArgument("blendShells: weights of shell " + std::to_string(j) + " must be finite and >= 0");
  }
  if (fallback && fallback->rows() != n) throw InvalidArgument("blendShells: fallback has the wrong number of vertices");
  PointMatrix<double> out(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::RowVector3d s = Eigen::RowVector3d::Zero();
    double sw = 0;
    for (std::size_t j = 0; j < shells.size(); ++j) {
      const double w = weights[j](i);
      if (w > 0) {
        s += w * shells[j].row(i);
        sw += w;
      }
    }
    if (sw > 0) out.row(i) = s / sw;
    else if (fallback) out.row(i) = fallback->row(i);
    else out.row(i).setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  return out;
}

}  // namespace morphage
