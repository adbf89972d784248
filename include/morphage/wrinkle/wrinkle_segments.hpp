/// \file wrinkle_segments.hpp
/// Wrinkle segments (thesis 5.5.4, Figure 5.15, Table 5.1): an unwarped wrinkle (its band image,
/// see BandWarp) is cut into a length-dependent number of equally sized segments that overlap
/// their neighbours, so that shape and shading PCA models can be trained on segments of any
/// wrinkle and synthesised segments can be concatenated again with smooth transitions.
///
/// Layout: segments are `segmentLength x segmentWidth` pixels (thesis: 64 x 64), neighbours
/// overlapping by `overlap` pixels (thesis: 16), so n segments span a band of
/// n (segmentLength - overlap) + overlap pixels. A wrinkle of arc length L gets
/// n = max(1, round((L - overlap) / (segmentLength - overlap))) segments, and its band is warped
/// to exactly that length (`bandLength`), `segmentWidth` rows across. Training data adds every
/// segment mirrored four ways (as is, along, across, both: `mirrored`). Concatenation
/// cross-fades neighbours over their overlap with weights that sum to one (smoothstep), and
/// fades the first and last `overlap` pixels of the wrinkle towards the flat-skin value (0 for
/// displacement, 1 for a shading ratio), so a wrinkle has no visible ends.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/image/image.hpp"
#include "morphage/wrinkle/band_warp.hpp"
#include "morphage/wrinkle/bezier_band.hpp"

namespace morphage {

/// Cuts band images into overlapping segments and concatenates segments into band images.
class WrinkleSegmenter {
public:
  /// Sizes in band pixels; `overlap` must be smaller than `segmentLength`.
  explicit WrinkleSegmenter(std::size_t segmentLength = 64, std::size_t segmentWidth = 64, std::size_t overlap = 16)
      : S_(segmentLength), W_(segmentWidth), O_(overlap) {
    if (S_ < 2 || W_ < 1 || S_ > 4096 || W_ > 4096)
      throw InvalidArgument("WrinkleSegmenter: segment " + std::to_string(S_) + " x " + std::to_string(W_) +
                            " must be 2..4096 long and 1..4096 wide");
    if (O_ >= S_)
      throw InvalidArgument("WrinkleSegmenter: the overlap (" + std::to_string(O_) + ") must be smaller than the segment length (" +
                            std::to_string(S_) + ")");
  }

  std::size_t segmentLength() const noexcept { return S_; }
  std::size_t segmentWidth() const noexcept { return W_; }
  std::size_t overlap() const noexcept { return O_; }
  std::size_t stride() const noexcept { return S_ - O_; }

  /// Segments for a wrinkle of arc length `arcLength` (texture pixels): at least one.
  std::size_t segmentCount(double arcLength) const {
    if (!(arcLength >= 0) || !std::isfinite(arcLength))
      throw InvalidArgument("WrinkleSegmenter: arc length must be finite and >= 0, got " + std::to_string(arcLength));
    return std::max<std::size_t>(1, std::size_t(std::lround(std::max(0.0, arcLength - double(O_)) / double(stride()))));
  }
  /// Band length (pixels along the curve) that n segments span.
  std::size_t bandLength(std::size_t n) const { return n * stride() + O_; }

  /// The warp of `band` into the straight band these segments are cut from (the wrinkle's
  /// length-dependent number of segments, `segmentWidth` rows across its width).
  BandWarp bandWarp(const BezierBand<double>& band) const {
    return BandWarp(band, bandLength(segmentCount(band.length())), W_);
  }

  /// The n segments of a band image `bandLength(n) x segmentWidth x C`, in order along the curve.
  template <class TT>
  std::vector<Image<std::remove_const_t<TT>>> cut(ImageView<TT> band) const {
    using T = std::remove_const_t<TT>;
    const std::size_t n = segmentsIn(band.width(), band.height(), "WrinkleSegmenter::cut");
    std::vector<Image<T>> out;
    out.reserve(n);
    for (std::size_t k = 0; k < n; ++k) {
      Image<T> seg(S_, W_, band.channels());
      for (std::size_t y = 0; y < W_; ++y) {
        const T* src = band.row(y) + k * stride() * band.channels();
        std::copy(src, src + S_ * band.channels(), seg.row(y));
      }
      out.push_back(std::move(seg));
    }
    return out;
  }

  /// A segment as is, mirrored along the curve (u), across it (v), and both: the four training
  /// samples of one extracted segment (Table 5.1).
  template <class T>
  static std::array<Image<T>, 4> mirrored(const Image<T>& seg) {
    const std::size_t w = seg.width(), h = seg.height(), C = seg.channels();
    std::array<Image<T>, 4> out{seg, Image<T>(w, h, C), Image<T>(w, h, C), Image<T>(w, h, C)};
    for (std::size_t y = 0; y < h; ++y)
      for (std::size_t x = 0; x < w; ++x)
        for (std::size_t c = 0; c < C; ++c) {
          out[1](w - 1 - x, y, c) = seg(x, y, c);
          out[2](x, h - 1 - y, c) = seg(x, y, c);
          out[3](w - 1 - x, h - 1 - y, c) = seg(x, y, c);
        }
    return out;
  }

  /// Concatenates segments (each `segmentLength x segmentWidth x C`) into a band image of
  /// `bandLength(n)` pixels: neighbours cross-faded over their overlap, and, with `fadeEnds`,
  /// the first and last `overlap` pixels faded towards `flat` (one value per channel, or one
  /// for all).
  template <class T>
  Image<T> concatenate(const std::vector<Image<T>>& segments, const std::vector<T>& flat, bool fadeEnds = true) const {
    if (segments.empty()) throw InvalidArgument("WrinkleSegmenter::concatenate: no segments");
    const std::size_t C = segments.front().channels();
    for (std::size_t k = 0; k < segments.size(); ++k)
      if (segments[k].width() != S_ || segments[k].height() != W_ || segments[k].channels() != C)
        throw InvalidArgument("WrinkleSegmenter::concatenate: segment " + std::to_string(k) + " is " +
                              std::to_string(segments[k].width()) + " x " + std::to_string(segments[k].height()) + " x " +
                              std::to_string(segments[k].channels()) + ", expected " + std::to_string(S_) + " x " +
                              std::to_string(W_) + " x " + std::to_string(C));
    if (flat.size() != 1 && flat.size() != C)
      throw InvalidArgument("WrinkleSegmenter::concatenate: flat needs 1 or " + std::to_string(C) + " values, got " +
                            std::to_string(flat.size()));
    const std::size_t n = segments.size(), L = bandLength(n);
    Image<T> out(L, W_, C, T(0));
    std::vector<double> wsum(L, 0.0);
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t x = 0; x < S_; ++x) {
        const double w = weight(k, n, x);
        wsum[k * stride() + x] += w;
        for (std::size_t y = 0; y < W_; ++y)
          for (std::size_t c = 0; c < C; ++c) out(k * stride() + x, y, c) += T(w * double(segments[k](x, y, c)));
      }
    for (std::size_t x = 0; x < L; ++x) {
      const double e = fadeEnds ? endFade(x, L) : 1.0;
      for (std::size_t y = 0; y < W_; ++y)
        for (std::size_t c = 0; c < C; ++c) {
          const double f = double(flat[flat.size() == 1 ? 0 : c]);
          out(x, y, c) = T(e * double(out(x, y, c)) / wsum[x] + (1 - e) * f);
        }
    }
    return out;
  }

private:
  static double smooth(double t) {
    t = std::clamp(t, 0.0, 1.0);
    return t * t * (3 - 2 * t);
  }
  /// Cross-fade weight of pixel x of segment k of n: rises over the overlap with the previous
  /// segment, falls over the overlap with the next; a pixel shared by two segments gets weights
  /// summing to one.
  double weight(std::size_t k, std::size_t n, std::size_t x) const {
    if (O_ == 0) return 1.0;
    double w = 1.0;
    if (k > 0 && x < O_) w *= smooth((double(x) + 0.5) / double(O_));
    if (k + 1 < n && x >= S_ - O_) w *= 1.0 - smooth((double(x - (S_ - O_)) + 0.5) / double(O_));
    return w;
  }
  /// Fade of the wrinkle's ends: 0 at the outer edge, 1 from `overlap` pixels inwards.
  double endFade(std::size_t x, std::size_t L) const {
    if (O_ == 0) return 1.0;
    const double d = std::min(double(x) + 0.5, double(L - x) - 0.5);
    return smooth(d / double(O_));
  }
  std::size_t segmentsIn(std::size_t length, std::size_t width, const char* who) const {
    if (width != W_ || length < S_ || (length - O_) % stride() != 0)
      throw InvalidArgument(std::string(who) + ": a band of " + std::to_string(length) + " x " + std::to_string(width) +
                            " pixels is not n x " + std::to_string(stride()) + " + " + std::to_string(O_) + " long and " +
                            std::to_string(W_) + " wide");
    return (length - O_) / stride();
  }

  std::size_t S_, W_, O_;
};

}  // namespace morphage
