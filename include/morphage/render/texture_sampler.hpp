/// \file texture_sampler.hpp
/// Float textures with a mipmap pyramid, sampled bilinearly (clamp to edge) with linear
/// interpolation between levels (trilinear). Used for albedo textures and normal maps.
///
/// Texture-domain convention (as the rasterizer and the OBJ format): texture coordinates
/// (u, v) in [0, 1]^2, texture row 0 at v = 1 (the top of the image), column 0 at u = 0;
/// texel (x, y) has its centre at u = (x + 0.5) / W, v = 1 - (y + 0.5) / H.
/// Level k + 1 is the 2 x 2 box average of level k (odd sizes: the last row or column is
/// averaged with itself), down to 1 x 1.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/image/image.hpp"

namespace morphage {

/// sRGB transfer function: encoded value in [0, 1] to linear, and back.
inline float srgbToLinear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}
inline float linearToSrgb(float c) {
  c = std::min(1.0f, std::max(0.0f, c));
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

/// A mipmapped float texture with 1..4 channels.
class TextureSampler {
public:
  TextureSampler() = default;

  /// From float texels, row-major, row 0 at the top: data[(y * width + x) * channels + c].
  TextureSampler(const float* data, std::size_t width, std::size_t height, std::size_t channels,
                 bool buildMipmaps = true) {
    if (width == 0 || height == 0) throw InvalidArgument("TextureSampler: empty texture");
    if (channels < 1 || channels > 4)
      throw InvalidArgument("TextureSampler: need 1..4 channels, got " + std::to_string(channels));
    channels_ = channels;
    Level l0;
    l0.w = width;
    l0.h = height;
    l0.texels.assign(data, data + width * height * channels);
    requireFinite(l0.texels.data(), l0.texels.size(), "TextureSampler: texels");
    levels_.push_back(std::move(l0));
    if (buildMipmaps) build();
  }

  /// From an 8-bit image (1, 3 or 4 channels; alpha kept as a channel), decoding sRGB to
  /// linear when `srgb` (alpha is never decoded), else value / 255.
  static TextureSampler fromImage(const ImageView<const std::uint8_t>& img, bool srgb = true, bool buildMipmaps = true) {
    if (img.empty()) throw InvalidArgument("TextureSampler::fromImage: empty image");
    const std::size_t w = img.width(), h = img.height(), ch = img.channels();
    float lut[256];
    for (int i = 0; i < 256; ++i) lut[i] = srgb ? srgbToLinear(float(i) / 255.0f) : float(i) / 255.0f;
    std::vector<float> data(w * h * ch);
    for (std::size_t y = 0; y < h; ++y)
      for (std::size_t x = 0; x < w; ++x)
        for (std::size_t c = 0; c < ch; ++c) {
          const std::uint8_t b = img(x, y, c);
          data[(y * w + x) * ch + c] = (ch == 4 && c == 3) ? float(b) / 255.0f : lut[b];
        }
    return TextureSampler(data.data(), w, h, ch, buildMipmaps);
  }

  bool empty() const noexcept { return levels_.empty(); }
  std::size_t width() const noexcept { return levels_.empty() ? 0 : levels_[0].w; }
  std::size_t height() const noexcept { return levels_.empty() ? 0 : levels_[0].h; }
  std::size_t channels() const noexcept { return channels_; }
  std::size_t levels() const noexcept { return levels_.size(); }
  std::size_t levelWidth(std::size_t k) const { return levels_.at(k).w; }
  std::size_t levelHeight(std::size_t k) const { return levels_.at(k).h; }
  /// Texel c of (x, y) at level k (no bounds check).
  float texel(std::size_t k, std::size_t x, std::size_t y, std::size_t c) const noexcept {
    const Level& L = levels_[k];
    return L.texels[(y * L.w + x) * channels_ + c];
  }

  /// Bilinear sample of level k at (u, v) into out[0..channels).
  void sampleLevel(std::size_t k, float u, float v, float* out) const noexcept {
    const Level& L = levels_[std::min(k, levels_.size() - 1)];
    const float fx = u * float(L.w) - 0.5f, fy = (1.0f - v) * float(L.h) - 0.5f;
    const float x0f = std::floor(fx), y0f = std::floor(fy);
    const float ax = fx - x0f, ay = fy - y0f;
    const auto clampi = [](float i, std::size_t n) {
      return std::size_t(std::min(std::max(i, 0.0f), float(n - 1)));
    };
    const std::size_t x0 = clampi(x0f, L.w), x1 = clampi(x0f + 1, L.w);
    const std::size_t y0 = clampi(y0f, L.h), y1 = clampi(y0f + 1, L.h);
    const float* r0 = L.texels.data() + y0 * L.w * channels_;
    const float* r1 = L.texels.data() + y1 * L.w * channels_;
    const float w00 = (1 - ax) * (1 - ay), w10 = ax * (1 - ay), w01 = (1 - ax) * ay, w11 = ax * ay;
    for (std::size_t c = 0; c < channels_; ++c)
      out[c] = w00 * r0[x0 * channels_ + c] + w10 * r0[x1 * channels_ + c] + w01 * r1[x0 * channels_ + c] +
               w11 * r1[x1 * channels_ + c];
  }

  /// Trilinear sample at level-of-detail `lod` (0 = full resolution; clamped to the pyramid).
  void sample(float u, float v, float lod, float* out) const noexcept {
    const float maxLod = float(levels_.size() - 1);
    lod = std::min(std::max(lod, 0.0f), maxLod);
    const std::size_t k = std::size_t(lod);
    const float t = lod - float(k);
    if (t <= 0.0f || k + 1 >= levels_.size()) {
      sampleLevel(k, u, v, out);
      return;
    }
    float a[4], b[4];
    sampleLevel(k, u, v, a);
    sampleLevel(k + 1, u, v, b);
    for (std::size_t c = 0; c < channels_; ++c) out[c] = (1 - t) * a[c] + t * b[c];
  }

private:
  struct Level {
    std::size_t w = 0, h = 0;
    LargeVector<float> texels;
  };

  void build() {
    while (levels_.back().w > 1 || levels_.back().h > 1) {
      const Level& p = levels_.back();
      Level q;
      q.w = std::max<std::size_t>(1, p.w / 2);
      q.h = std::max<std::size_t>(1, p.h / 2);
      q.texels.assign(q.w * q.h * channels_, 0.0f);
      const std::size_t ch = channels_;
      parallel_for(std::size_t(0), q.h, [&](std::size_t y) {
        const std::size_t ya = std::min(2 * y, p.h - 1), yb = std::min(2 * y + 1, p.h - 1);
        for (std::size_t x = 0; x < q.w; ++x) {
          const std::size_t xa = std::min(2 * x, p.w - 1), xb = std::min(2 * x + 1, p.w - 1);
          for (std::size_t c = 0; c < ch; ++c)
            q.texels[(y * q.w + x) * ch + c] =
                0.25f * (p.texels[(ya * p.w + xa) * ch + c] + p.texels[(ya * p.w + xb) * ch + c] +
                         p.texels[(yb * p.w + xa) * ch + c] + p.texels[(yb * p.w + xb) * ch + c]);
        }
      });
      levels_.push_back(std::move(q));
    }
  }

  std::size_t channels_ = 0;
  std::vector<Level> levels_;
};

}  // namespace morphage
