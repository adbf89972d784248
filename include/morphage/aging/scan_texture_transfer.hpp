/// \file scan_texture_transfer.hpp
/// Carries a change given in the template's texture (UV) layout (the aged texture minus the
/// start texture: colour aging and wrinkle shading) into the scan's own texture, through the
/// same correspondence as ScanTransfer: each covered texel of the scan's texture is placed in 3D
/// by the scan's geometry map (capture/geometry_map.hpp), matched to its closest point on the
/// registered template, weighted by the same border and distance bands, and takes that point's
/// change, sampled bilinearly at its template UV. Texels with weight 0 (hair, shoulders, the
/// back of the head) are copied unchanged.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "morphage/aging/scan_transfer.hpp"
#include "morphage/capture/geometry_map.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/geometry/triangle_mesh.hpp"
#include "morphage/image/image.hpp"

namespace morphage {

/// The scan's texels matched to the template once (see the file comment).
class ScanTextureTransfer {
public:
  /// `registered` must have one UV per vertex (the template's layout); `scan` its own UVs; the
  /// scan's texture is width x height.
  ScanTextureTransfer(const TriangleMesh<double>& registered, const TriangleMesh<double>& scan, int width, int height,
                      ScanTransferOptions options = {})
      : width_(width), height_(height) {
    if (!registered.hasPerVertexUVs())
      throw InvalidArgument("ScanTextureTransfer: the template needs one texture coordinate per vertex");
    if (!scan.hasUVs()) throw InvalidArgument("ScanTextureTransfer: the scan has no texture coordinates");
    if (width < 1 || height < 1 || width > 16384 || height > 16384)
      throw InvalidArgument("ScanTextureTransfer: texture size " + std::to_string(width) + "x" + std::to_string(height) + " out of range");
    const GeometryMap<double> gm = computeGeometryMap<double>(scan, width, height);
    if (gm.coveredTexels == 0)
      throw InvalidArgument("ScanTextureTransfer: the scan's UVs cover no texel of its " + std::to_string(width) + "x" +
                            std::to_string(height) + " texture (are they inside [0, 1]^2?)");
    PointMatrix<double> P(Eigen::Index(gm.coveredTexels), 3);
    for (int y = 0, k = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        if (gm.covered(x, y)) {
          texel_.push_back(std::size_t(y) * std::size_t(width) + std::size_t(x));
          P.row(k++) = gm.position(x, y).transpose();
        }
    const ScanTransfer match(registered, P, options);
    weight_ = match.weights();
    uv_.resize(P.rows(), 2);
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      const std::int32_t f = match.matchedFaces()[std::size_t(i)];
      Eigen::RowVector2d uv = Eigen::RowVector2d::Zero();
      if (f >= 0)
        for (int c = 0; c < 3; ++c) uv += match.barycentrics()(i, c) * registered.uvs.row(registered.faces(f, c));
      uv_.row(i) = uv;
      if (f < 0) weight_(i) = 0;
    }
  }

  /// `scanTexture` (width x height, 8-bit, 3 or 4 channels, sRGB) plus the weighted change
  /// `delta` (S x S x 3 floats in [-1, 1], sRGB units, the template's UV layout with row 0 at
  /// v = 1, as the age progression's maps), clamped to [0, 255]; alpha and untouched texels kept.
  Image<std::uint8_t> apply(const Image<std::uint8_t>& scanTexture, const Image<float>& delta) const {
    if (int(scanTexture.width()) != width_ || int(scanTexture.height()) != height_ || scanTexture.channels() < 3)
      throw InvalidArgument("ScanTextureTransfer::apply: the scan texture is " + std::to_string(scanTexture.width()) + "x" +
                            std::to_string(scanTexture.height()) + "x" + std::to_string(scanTexture.channels()) + ", expected " +
                            std::to_string(width_) + "x" + std::to_string(height_) + " with 3 or 4 channels");
    if (delta.channels() != 3 || delta.width() < 2 || delta.height() < 2)
      throw InvalidArgument("ScanTextureTransfer::apply: the change must be an RGB float map of at least 2 x 2");
    Image<std::uint8_t> out = scanTexture;
    const std::size_t C = out.channels();
    const double S = double(delta.width()), T = double(delta.height());
    parallel_for<std::size_t>(0, texel_.size(), [&](std::size_t i) {
      const double w = weight_(Eigen::Index(i));
      if (w == 0) return;
      // bilinear at the texel centre convention: pixel x covers [x, x + 1) / S
      const double fx = std::clamp(uv_(Eigen::Index(i), 0) * S - 0.5, 0.0, S - 1.0);
      const double fy = std::clamp((1.0 - uv_(Eigen::Index(i), 1)) * T - 0.5, 0.0, T - 1.0);
      const std::size_t x0 = std::min(std::size_t(fx), delta.width() - 2), y0 = std::min(std::size_t(fy), delta.height() - 2);
      const double ax = fx - double(x0), ay = fy - double(y0);
      std::uint8_t* px = out.data() + texel_[i] * C;
      for (std::size_t c = 0; c < 3; ++c) {
        const double d = (1 - ay) * ((1 - ax) * delta(x0, y0, c) + ax * delta(x0 + 1, y0, c)) +
                         ay * ((1 - ax) * delta(x0, y0 + 1, c) + ax * delta(x0 + 1, y0 + 1, c));
        px[c] = std::uint8_t(std::lround(std::clamp(double(px[c]) + 255.0 * w * d, 0.0, 255.0)));
      }
    }, std::size_t(4096));
    return out;
  }

  /// Covered texels and the ones that change.
  std::size_t coveredTexels() const noexcept { return texel_.size(); }
  std::size_t affectedTexels() const { return std::size_t((weight_.array() > 0).count()); }

private:
  int width_, height_;
  std::vector<std::size_t> texel_;  ///< y * width + x of each covered texel
  Eigen::VectorXd weight_;
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv_;
};

}  // namespace morphage
