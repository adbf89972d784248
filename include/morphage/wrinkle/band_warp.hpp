/// \file band_warp.hpp
/// Band warping (thesis 5.5.3): a texture-space map around a wrinkle is warped into the straight
/// band representation, a `length x width` image whose columns run along the curve (arc-length
/// fraction u) and whose rows run across it (v), and back. As in the thesis, the band mesh of the
/// `BezierBand` (`bandMesh`) is rasterised: into the band image with its band coordinates as
/// positions and its texture coordinates as the interpolated attribute (texture to band), and
/// into the texture with the two swapped (band to texture). Both directions use the same
/// piecewise-linear map, so a round trip differs from the input only by the two bilinear
/// resamplings.
///
/// Conventions: curve points are in texture pixels with pixel (x, y) centred at (x + 0.5,
/// y + 0.5), y down (the labeled-curves convention); band pixel (i, j) is centred at
/// u = (i + 0.5) / length, v = (j + 0.5) / width, row j = 0 on the side v = 0 of the band
/// (p_tex(u, 0) = s - (width / 2) n, see BezierBand). Maps have any channel count, float or
/// double. Every result carries a coverage mask: 1 where the sample was taken inside the source
/// (between its outermost pixel centres) and, for band to texture, where the band covers the
/// texel; 0 (value 0) elsewhere. Where a band folds over itself (curvature radius below half its
/// width) several band triangles cover a texel and the last one drawn wins.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/geometry/triangle_rasterizer.hpp"
#include "morphage/image/image.hpp"
#include "morphage/wrinkle/bezier_band.hpp"

namespace morphage {

/// A warped map and where it is defined.
template <class T>
struct WarpedMap {
  Image<T> values;
  Image<std::uint8_t> mask;  ///< 1 where `values` holds a sample, 0 elsewhere
};

/// Warps maps between texture space and the straight band of one wrinkle curve.
class BandWarp {
public:
  /// `band`: the curve and its width in texture pixels; the band image is `length x width`
  /// pixels (0: the band's rounded arc length, resp. width, at least 2). The band mesh has about
  /// one vertex column per `meshSpacing` pixels of arc length and enough rows to follow the
  /// normal across the width.
  explicit BandWarp(const BezierBand<double>& band, std::size_t length = 0, std::size_t width = 0, double meshSpacing = 1.0) {
    if (!(band.length() > 1e-6)) throw InvalidArgument("BandWarp: the curve has zero length (below 1e-6 px)");
    if (!(band.width() > 0)) throw InvalidArgument("BandWarp: the band has zero width");
    if (!(meshSpacing > 0) || !std::isfinite(meshSpacing))
      throw InvalidArgument("BandWarp: meshSpacing must be positive, got " + std::to_string(meshSpacing));
    L_ = length ? length : std::max<std::size_t>(2, std::size_t(std::lround(band.length())));
    Wd_ = width ? width : std::max<std::size_t>(2, std::size_t(std::lround(band.width())));
    if (L_ > 65536 || Wd_ > 65536)
      throw InvalidArgument("BandWarp: band image " + std::to_string(L_) + " x " + std::to_string(Wd_) + " is absurdly large");
    const int nu = std::max(2, int(std::ceil(band.length() / meshSpacing)));
    const int nv = std::max(2, int(std::ceil(band.width() / std::max(meshSpacing, 1.0) / 2.0)));
    mesh_ = band.bandMesh(nu, nv);
  }

  std::size_t length() const noexcept { return L_; }  ///< band image columns (along the curve)
  std::size_t width() const noexcept { return Wd_; }  ///< band image rows (across the curve)

  /// Texture (any W x H x C map) to the `length x width x C` band image.
  template <class TT>
  WarpedMap<std::remove_const_t<TT>> toBand(ImageView<TT> texture) const {
    using T = std::remove_const_t<TT>;
    static_assert(std::is_floating_point<T>::value, "BandWarp works on float or double maps");
    requireNonEmpty(texture.width(), texture.height(), "texture");
    requireFiniteMap(ImageView<const T>(texture), "texture");
    WarpedMap<T> out{Image<T>(L_, Wd_, texture.channels(), T(0)), Image<std::uint8_t>(L_, Wd_, 1, 0)};
    // positions: band raster coordinates; attribute: texture point (pixels)
    draw(
        [&](Eigen::Index v) { return Eigen::Vector2d(mesh_.vertices(v, 0) * double(L_) - 0.5, mesh_.vertices(v, 1) * double(Wd_) - 0.5); },
        [&](Eigen::Index v) { return Eigen::Vector2d(mesh_.uvs(v, 0) - 0.5, mesh_.uvs(v, 1) - 0.5); }, int(L_), int(Wd_),
        ImageView<const T>(texture), out);
    return out;
  }

  /// Band image (`length x width x C`) back into a `texWidth x texHeight x C` texture-space map:
  /// only texels the band covers get a value.
  template <class TT>
  WarpedMap<std::remove_const_t<TT>> toTexture(ImageView<TT> bandImage, std::size_t texWidth, std::size_t texHeight) const {
    using T = std::remove_const_t<TT>;
    static_assert(std::is_floating_point<T>::value, "BandWarp works on float or double maps");
    if (bandImage.width() != L_ || bandImage.height() != Wd_)
      throw InvalidArgument("BandWarp::toTexture: the band image is " + std::to_string(bandImage.width()) + " x " +
                            std::to_string(bandImage.height()) + ", expected " + std::to_string(L_) + " x " + std::to_string(Wd_));
    requireNonEmpty(texWidth, texHeight, "target texture");
    requireFiniteMap(ImageView<const T>(bandImage), "band image");
    if (texWidth > 65536 || texHeight > 65536)
      throw InvalidArgument("BandWarp::toTexture: texture " + std::to_string(texWidth) + " x " + std::to_string(texHeight) +
                            " is absurdly large");
    WarpedMap<T> out{Image<T>(texWidth, texHeight, bandImage.channels(), T(0)), Image<std::uint8_t>(texWidth, texHeight, 1, 0)};
    draw([&](Eigen::Index v) { return Eigen::Vector2d(mesh_.uvs(v, 0) - 0.5, mesh_.uvs(v, 1) - 0.5); },
         [&](Eigen::Index v) { return Eigen::Vector2d(mesh_.vertices(v, 0) * double(L_) - 0.5, mesh_.vertices(v, 1) * double(Wd_) - 0.5); },
         int(texWidth), int(texHeight), ImageView<const T>(bandImage), out);
    return out;
  }

private:
  template <class T>
  static void requireFiniteMap(ImageView<const T> m, const char* what) {
    for (std::size_t y = 0; y < m.height(); ++y)
      for (std::size_t x = 0; x < m.width() * m.channels(); ++x)
        if (!std::isfinite(double(m.row(y)[x])))
          throw InvalidArgument(std::string("BandWarp: the ") + what + " has a non-finite value at pixel (" +
                                std::to_string(x / m.channels()) + ", " + std::to_string(y) + ")");
  }
  static void requireNonEmpty(std::size_t w, std::size_t h, const char* what) {
    if (w == 0 || h == 0) throw InvalidArgument(std::string("BandWarp: the ") + what + " is empty");
  }

  /// Rasterises every band triangle at `position(vertex)` (raster coordinates of the output) and
  /// samples `source` bilinearly at the interpolated `attribute(vertex)` (index coordinates of
  /// the source, pixel centres at integers). Rows are split into bands drawn in parallel; each
  /// output pixel is written by the triangles covering it in mesh order, so the result does not
  /// depend on the thread count.
  template <class T, class Pos, class Attr>
  void draw(Pos&& position, Attr&& attribute, int outW, int outH, ImageView<const T> source, WarpedMap<T>& out) const {
    const Eigen::Index nf = mesh_.faces.rows();
    const std::size_t C = source.channels();
    const double sx = double(source.width()) - 1.0, sy = double(source.height()) - 1.0;
    constexpr int rowsPerBand = 16;
    const int bands = (outH + rowsPerBand - 1) / rowsPerBand;
    parallel_for<int>(0, bands, [&](int band) {
      const int r0 = band * rowsPerBand, r1 = std::min(outH, r0 + rowsPerBand);
      for (Eigen::Index f = 0; f < nf; ++f) {
        const Eigen::Index i0 = mesh_.faces(f, 0), i1 = mesh_.faces(f, 1), i2 = mesh_.faces(f, 2);
        const Eigen::Vector2d a0 = attribute(i0), a1 = attribute(i1), a2 = attribute(i2);
        rasterizeTriangle(position(i0), position(i1), position(i2), outW, r0, r1, [&](int x, int y, double b0, double b1, double b2) {
          Eigen::Vector2d q = b0 * a0 + b1 * a1 + b2 * a2;
          T* o = &out.values(std::size_t(x), std::size_t(y), 0);
          // Samples on the outermost pixel centres (band borders through texel centres) land
          // there up to rounding: a 1e-6 px tolerance, then clamped.
          constexpr double eps = 1e-6;
          if (!(q.x() >= -eps && q.y() >= -eps && q.x() <= sx + eps && q.y() <= sy + eps)) {
            for (std::size_t c = 0; c < C; ++c) o[c] = T(0);
            out.mask(std::size_t(x), std::size_t(y)) = 0;
            return;
          }
          q = q.cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(Eigen::Vector2d(sx, sy));
          const std::size_t x0 = std::min(std::size_t(q.x()), source.width() - 1), y0 = std::min(std::size_t(q.y()), source.height() - 1);
          const std::size_t x1 = std::min(x0 + 1, source.width() - 1), y1 = std::min(y0 + 1, source.height() - 1);
          const double fx = q.x() - double(x0), fy = q.y() - double(y0);
          for (std::size_t c = 0; c < C; ++c)
            o[c] = T((1 - fy) * ((1 - fx) * double(source(x0, y0, c)) + fx * double(source(x1, y0, c))) +
                     fy * ((1 - fx) * double(source(x0, y1, c)) + fx * double(source(x1, y1, c))));
          out.mask(std::size_t(x), std::size_t(y)) = 1;
        });
      }
    }, 1);
  }

  std::size_t L_ = 0, Wd_ = 0;
  TriangleMesh<double> mesh_;
};

}  // namespace morphage
