/// \file constellation_picture.hpp
/// Pictures of wrinkle constellations as thesis Figures 5.10 and 6.8: curves in green over a
/// background, with their occupied areas (radius separation * M_d / 2) shaded green, and
/// false-colour pictures of scalar maps (distance, length).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "morphage/core/colour_map.hpp"
#include "morphage/core/error.hpp"
#include "morphage/image/image.hpp"
#include "morphage/wrinkle/bezier_band.hpp"
#include "morphage/wrinkle/wrinkle_maps.hpp"

namespace morphage {

/// Draws onto an RGB image of the texture size. `areas`: shade the occupied area of each curve
/// (points within separation * M_d(p) / 2 of its points p) with `areaAlpha` of green; curves are
/// drawn `lineWidth` pixels wide in bright green.
class ConstellationPicture {
public:
  /// Grey background from an occurrence map's density summed over angle (gamma 0.5).
  template <class Map>
  static Image<std::uint8_t> densityBackground(const Map& m) {
    Image<std::uint8_t> img(std::size_t(m.width()), std::size_t(m.height()), 3);
    std::vector<double> s(std::size_t(m.width()) * std::size_t(m.height()), 0.0);
    double mx = 0;
    for (int i = 0; i < m.width(); ++i)
      for (int j = 0; j < m.height(); ++j) {
        double a = 0;
        for (int l = 0; l < m.angles(); ++l) a += double(m(i, j, l));
        s[std::size_t(j) * std::size_t(m.width()) + std::size_t(i)] = a;
        mx = std::max(mx, a);
      }
    for (int j = 0; j < m.height(); ++j)
      for (int i = 0; i < m.width(); ++i) {
        const double v = mx > 0 ? std::sqrt(s[std::size_t(j) * std::size_t(m.width()) + std::size_t(i)] / mx) : 0;
        const auto g = std::uint8_t(std::lround(40 + 150 * v));
        for (int c = 0; c < 3; ++c) img(std::size_t(i), std::size_t(j), std::size_t(c)) = g;
      }
    return img;
  }

  /// A W x H map ([i][j] storage) in a blue-to-yellow colour ramp between its min and max.
  static Image<std::uint8_t> mapPicture(const std::vector<float>& map, int W, int H) {
    if (map.size() != std::size_t(W) * std::size_t(H))
      throw InvalidArgument("ConstellationPicture::mapPicture: map size does not match W x H");
    Image<std::uint8_t> img(std::size_t(W), std::size_t(H), 3);
    float lo = map.empty() ? 0.f : *std::min_element(map.begin(), map.end());
    float hi = map.empty() ? 1.f : *std::max_element(map.begin(), map.end());
    if (!(hi > lo)) hi = lo + 1;
    for (int i = 0; i < W; ++i)
      for (int j = 0; j < H; ++j) {
        const double t = (map[std::size_t(i) * std::size_t(H) + std::size_t(j)] - lo) / (hi - lo);
        const Eigen::Vector3d c = viridis(t);
        for (int k = 0; k < 3; ++k) img(std::size_t(i), std::size_t(j), std::size_t(k)) = std::uint8_t(std::lround(255 * c(k)));
      }
    return img;
  }

  /// Draws curves (and optionally their occupied areas) onto `img` (RGB, texture size).
  static void draw(Image<std::uint8_t>& img, const std::vector<BezierBand<double>>& curves, const WrinkleMaps* maps,
                   double separation = 1.0, double areaAlpha = 0.35, double lineWidth = 1.5,
                   const std::uint8_t* colour = nullptr) {
    if (img.channels() < 3) throw InvalidArgument("ConstellationPicture::draw: need an RGB image");
    static const std::uint8_t green[3] = {40, 255, 60};
    const std::uint8_t* col = colour ? colour : green;
    const int W = int(img.width()), H = int(img.height());
    if (maps) {
      std::vector<std::uint8_t> mask(std::size_t(W) * std::size_t(H), 0);
      for (const auto& c : curves) {
        const int n = std::max(2, int(std::ceil(c.length())) + 1);
        for (const auto& p : c.resample(n)) {
          const double r = separation * 0.5 * maps->distanceAt(p.x(), p.y());
          stamp(mask, W, H, p.x(), p.y(), r);
        }
      }
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
          if (mask[std::size_t(y) * std::size_t(W) + std::size_t(x)])
            for (int k = 0; k < 3; ++k) {
              auto& v = img(std::size_t(x), std::size_t(y), std::size_t(k));
              v = std::uint8_t(std::lround((1 - areaAlpha) * v + areaAlpha * (k == 1 ? 200 : 40)));
            }
    }
    std::vector<std::uint8_t> line(std::size_t(W) * std::size_t(H), 0);
    for (const auto& c : curves) {
      const int n = std::max(2, int(std::ceil(2 * c.length())) + 1);
      for (const auto& p : c.resample(n)) stamp(line, W, H, p.x(), p.y(), 0.5 * lineWidth);
    }
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        if (line[std::size_t(y) * std::size_t(W) + std::size_t(x)])
          for (int k = 0; k < 3; ++k) img(std::size_t(x), std::size_t(y), std::size_t(k)) = col[k];
  }

private:
  static void stamp(std::vector<std::uint8_t>& mask, int W, int H, double cx, double cy, double r) {
    r = std::max(r, 0.5);
    const int x0 = std::max(0, int(std::floor(cx - r))), x1 = std::min(W - 1, int(std::ceil(cx + r)));
    const int y0 = std::max(0, int(std::floor(cy - r))), y1 = std::min(H - 1, int(std::ceil(cy + r)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double dx = x + 0.5 - cx, dy = y + 0.5 - cy;
        if (dx * dx + dy * dy <= r * r) mask[std::size_t(y) * std::size_t(W) + std::size_t(x)] = 1;
      }
  }
};

}  // namespace morphage
