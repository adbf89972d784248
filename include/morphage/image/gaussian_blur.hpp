/// \file gaussian_blur.hpp
/// Separable Gaussian filtering of multi-channel floating-point images, any sigma, with the
/// border rules users expect (reflect, replicate, zero, renormalised), plus normalised
/// ("masked") convolution inside regions: `gaussianBlurMasked` (one region) and
/// `gaussianBlurByLabel` (every labelled region on its own, as the low-pass correction of
/// photometric stereo (thesis 2.7.3) and the error normalisation of surface refinement (2.7.5)
/// need it). Large sigmas can use a coarse-grid evaluation whose cost does not grow with sigma.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/image/image.hpp"

namespace morphage {

/// What lies beyond the image border.
enum class BlurBorder {
  Reflect,    ///< mirrored with the edge repeated (d c b a | a b c d), as scipy.ndimage "reflect"
  Replicate,  ///< the edge value repeated (a a a | a b c d)
  Zero,       ///< zeros (the result darkens towards the border)
  Normalize   ///< only inside samples, the kernel renormalised to sum 1 at every pixel
};

/// How gaussianBlurByLabel evaluates the normalised convolution.
enum class BlurMethod {
  Exact,     ///< the separable kernel itself (cost grows with sigma)
  CoarseGrid ///< sums into cells of about sigma/2 texels, Gaussian on the cell grid, bilinear back:
             ///< an effective Gaussian of the requested sigma (within a few percent), cost independent of sigma
};

/// The 1-D kernel: radius ceil(4 sigma) (at least 1), weights summing to 1. sigma > 0.
inline std::vector<double> gaussianKernel(double sigma) {
  require(std::isfinite(sigma) && sigma > 0, "gaussianKernel: sigma must be positive and finite, got " + std::to_string(sigma));
  const int r = std::max(1, int(std::ceil(4.0 * sigma)));
  std::vector<double> k(std::size_t(2 * r + 1));
  double s = 0;
  for (int i = -r; i <= r; ++i) s += (k[std::size_t(i + r)] = std::exp(-0.5 * double(i) * double(i) / (sigma * sigma)));
  for (double& v : k) v /= s;
  return k;
}

namespace detail {
/// Index of sample i of a row of n under the border rule, or -1 for "zero / outside".
inline long long blurBorderIndex(long long i, long long n, BlurBorder b) {
  if (i >= 0 && i < n) return i;
  switch (b) {
    case BlurBorder::Reflect: {
      const long long p = 2 * n;
      long long m = i % p;
      if (m < 0) m += p;
      return m < n ? m : p - 1 - m;
    }
    case BlurBorder::Replicate: return i < 0 ? 0 : n - 1;
    default: return -1;
  }
}

/// One separable pass along rows (horizontal) of `src` into `dst` (same size, tightly packed
/// rows of `rowLen` = W*C elements, `H` rows). Generic over the float type T.
template <class T>
void blurRowsPass(const T* src, std::size_t srcStride, T* dst, std::size_t dstStride, std::size_t W, std::size_t H,
                  std::size_t C, const std::vector<double>& kd, BlurBorder border) {
  const long long r = (long long)(kd.size() / 2);
  std::vector<T> k(kd.begin(), kd.end());
  // per-x renormalisation for Normalize (depends on x only)
  std::vector<T> norm;
  if (border == BlurBorder::Normalize) {
    norm.assign(W, T(0));
    for (std::size_t x = 0; x < W; ++x) {
      double s = 0;
      for (long long j = -r; j <= r; ++j)
        if ((long long)x + j >= 0 && (long long)x + j < (long long)W) s += kd[std::size_t(j + r)];
      norm[x] = T(1.0 / s);
    }
  }
  parallel_for<std::size_t>(0, H, [&](std::size_t y) {
    std::vector<T> pad((W + 2 * std::size_t(r)) * C);
    const T* in = src + y * srcStride;
    for (long long x = -r; x < (long long)W + r; ++x) {
      const long long xi = blurBorderIndex(x, (long long)W, border);
      T* p = pad.data() + std::size_t(x + r) * C;
      if (xi < 0)
        for (std::size_t c = 0; c < C; ++c) p[c] = T(0);
      else
        for (std::size_t c = 0; c < C; ++c) p[c] = in[std::size_t(xi) * C + c];
    }
    T* out = dst + y * dstStride;
    const std::size_t n = W * C;
    for (std::size_t i = 0; i < n; ++i) out[i] = T(0);
    for (long long j = 0; j <= 2 * r; ++j) {
      const T w = k[std::size_t(j)];
      const T* p = pad.data() + std::size_t(j) * C;
      for (std::size_t i = 0; i < n; ++i) out[i] += w * p[i];
    }
    if (!norm.empty())
      for (std::size_t x = 0; x < W; ++x)
        for (std::size_t c = 0; c < C; ++c) out[x * C + c] *= norm[x];
  }, std::size_t(8));
}

/// One separable pass along columns: whole rows combined (contiguous saxpy).
template <class T>
void blurColumnsPass(const T* src, std::size_t srcStride, T* dst, std::size_t dstStride, std::size_t W, std::size_t H,
                     std::size_t C, const std::vector<double>& kd, BlurBorder border) {
  const long long r = (long long)(kd.size() / 2);
  std::vector<T> k(kd.begin(), kd.end());
  const std::size_t n = W * C;
  parallel_for<std::size_t>(0, H, [&](std::size_t y) {
    T* out = dst + y * dstStride;
    for (std::size_t i = 0; i < n; ++i) out[i] = T(0);
    double used = 0;
    for (long long j = -r; j <= r; ++j) {
      const long long yi = blurBorderIndex((long long)y + j, (long long)H, border);
      if (yi < 0) continue;
      used += kd[std::size_t(j + r)];
      const T w = k[std::size_t(j + r)];
      const T* p = src + std::size_t(yi) * srcStride;
      for (std::size_t i = 0; i < n; ++i) out[i] += w * p[i];
    }
    if (border == BlurBorder::Normalize) {
      const T s = T(1.0 / used);
      for (std::size_t i = 0; i < n; ++i) out[i] *= s;
    }
  }, std::size_t(8));
}

template <class T>
void requireSameShape(const ImageView<const T>& a, const ImageView<T>& b, const char* who) {
  if (a.width() != b.width() || a.height() != b.height() || a.channels() != b.channels())
    throw InvalidArgument(std::string(who) + ": output is " + std::to_string(b.width()) + "x" + std::to_string(b.height()) + "x" +
                          std::to_string(b.channels()) + ", expected the input's " + std::to_string(a.width()) + "x" +
                          std::to_string(a.height()) + "x" + std::to_string(a.channels()));
}
}  // namespace detail

/// Gaussian blur of a W x H x C image (float or double) into `dst` (same shape; may be the same
/// memory as `src`). sigma in pixels, >= 0 (0 copies). Separable: rows, then columns.
template <class T>
void gaussianBlur(ImageView<const T> src, ImageView<T> dst, double sigma, BlurBorder border = BlurBorder::Reflect) {
  static_assert(std::is_floating_point<T>::value, "morphage::gaussianBlur works on float or double images");
  detail::requireSameShape(src, dst, "gaussianBlur");
  require(std::isfinite(sigma) && sigma >= 0, "gaussianBlur: sigma must be finite and >= 0, got " + std::to_string(sigma));
  const std::size_t W = src.width(), H = src.height(), C = src.channels();
  if (W == 0 || H == 0) return;
  if (sigma == 0) {
    Image<T> tmp = Image<T>::fromView(src);
    for (std::size_t y = 0; y < H; ++y) std::copy(tmp.row(y), tmp.row(y) + W * C, dst.row(y));
    return;
  }
  const std::vector<double> k = gaussianKernel(sigma);
  Image<T> tmp(W, H, C);
  detail::blurRowsPass(src.data(), src.stride(), tmp.data(), tmp.stride(), W, H, C, k, border);
  detail::blurColumnsPass(tmp.data(), tmp.stride(), dst.data(), dst.stride(), W, H, C, k, border);
}

/// Gaussian blur returning a new image.
template <class TT>
Image<std::remove_const_t<TT>> gaussianBlur(ImageView<TT> src, double sigma, BlurBorder border = BlurBorder::Reflect) {
  using T = std::remove_const_t<TT>;
  Image<T> out(src.width(), src.height(), src.channels());
  gaussianBlur(ImageView<const T>(src), out.view(), sigma, border);
  return out;
}
template <class T>
Image<T> gaussianBlur(const Image<T>& src, double sigma, BlurBorder border = BlurBorder::Reflect) {
  return gaussianBlur(src.view(), sigma, border);
}

namespace detail {

// gaussianBlurByLabel into `out`, which may be `src` itself: every region reads only its own
// pixels before any of them is written, and unlabelled pixels are zeroed last.
template <class T>
void blurByLabelInto(ImageView<const T> src, ImageView<const std::int32_t> labels, double sigma, BlurMethod method,
                     ImageView<T> out) {
  static_assert(std::is_floating_point<T>::value, "morphage::gaussianBlurByLabel works on float or double images");
  const std::size_t W = src.width(), H = src.height(), C = src.channels();
  if (labels.width() != W || labels.height() != H || labels.channels() != 1)
    throw InvalidArgument("gaussianBlurByLabel: labels are " + std::to_string(labels.width()) + "x" + std::to_string(labels.height()) + "x" +
                          std::to_string(labels.channels()) + ", expected " + std::to_string(W) + "x" + std::to_string(H) + "x1");
  require(std::isfinite(sigma) && sigma >= 0, "gaussianBlurByLabel: sigma must be finite and >= 0, got " + std::to_string(sigma));
  if (W == 0 || H == 0) return;
  const auto zeroUnlabelled = [&] {
    parallel_for<std::size_t>(0, H, [&](std::size_t y) {
      for (std::size_t x = 0; x < W; ++x)
        if (labels(x, y) < 0)
          for (std::size_t c = 0; c < C; ++c) out(x, y, c) = T(0);
    }, std::size_t(16));
  };
  // regions and their bounding boxes
  std::int32_t maxLabel = -1;
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) maxLabel = std::max(maxLabel, labels(x, y));
  if (maxLabel < 0) return zeroUnlabelled();
  const std::size_t L = std::size_t(maxLabel) + 1;
  std::vector<long long> x0(L, (long long)W), x1(L, -1), y0(L, (long long)H), y1(L, -1);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) {
      const std::int32_t l = labels(x, y);
      if (l < 0) continue;
      x0[l] = std::min(x0[l], (long long)x), x1[l] = std::max(x1[l], (long long)x);
      y0[l] = std::min(y0[l], (long long)y), y1[l] = std::max(y1[l], (long long)y);
    }
  if (sigma == 0) {
    for (std::size_t y = 0; y < H; ++y)
      for (std::size_t x = 0; x < W; ++x)
        if (labels(x, y) >= 0)
          for (std::size_t c = 0; c < C; ++c) out(x, y, c) = src(x, y, c);
    return zeroUnlabelled();
  }
  const int f = (method == BlurMethod::CoarseGrid && sigma >= 4.0) ? int(std::floor(sigma / 2.0)) : 1;
  if (f == 1) {
    for (std::size_t l = 0; l < L; ++l) {
      if (x1[l] < 0) continue;
      // exact: on the region's box grown by the kernel radius, zero border
      const long long r = std::max(1LL, (long long)std::ceil(4.0 * sigma));
      const long long bx0 = std::max(0LL, x0[l] - r), bx1 = std::min((long long)W - 1, x1[l] + r);
      const long long by0 = std::max(0LL, y0[l] - r), by1 = std::min((long long)H - 1, y1[l] + r);
      const std::size_t bw = std::size_t(bx1 - bx0 + 1), bh = std::size_t(by1 - by0 + 1);
      Image<T> a(bw, bh, C + 1, T(0));
      for (std::size_t y = 0; y < bh; ++y)
        for (std::size_t x = 0; x < bw; ++x) {
          const std::size_t gx = std::size_t(bx0) + x, gy = std::size_t(by0) + y;
          if (labels(gx, gy) != std::int32_t(l)) continue;
          for (std::size_t c = 0; c < C; ++c) a(x, y, c) = src(gx, gy, c);
          a(x, y, C) = T(1);
        }
      gaussianBlur(ImageView<const T>(a.view()), a.view(), sigma, BlurBorder::Zero);
      for (std::size_t y = 0; y < bh; ++y)
        for (std::size_t x = 0; x < bw; ++x) {
          const std::size_t gx = std::size_t(bx0) + x, gy = std::size_t(by0) + y;
          if (labels(gx, gy) != std::int32_t(l)) continue;
          const T m = a(x, y, C);
          for (std::size_t c = 0; c < C; ++c) out(gx, gy, c) = m > T(0) ? a(x, y, c) / m : T(0);
        }
    }
    return zeroUnlabelled();
  }
  // coarse grid: every region's sums (values and count) in cells of f x f texels, blurred with
  // sigma_c so that box + Gaussian + bilinear tent has variance sigma^2, then interpolated back
  // bilinearly (numerator and denominator separately) at the region's own texels.
  const double sc = std::sqrt(std::max(0.25, (sigma * sigma - (double(f) * f - 1) / 12.0 - double(f) * f / 6.0))) / double(f);
  const std::size_t margin = std::size_t(std::ceil(4.0 * sc)) + 1;
  const std::size_t fs = std::size_t(f), gw = (W + fs - 1) / fs, gh = (H + fs - 1) / fs;
  const std::size_t cw = gw + 2 * margin, ch = gh + 2 * margin;
  std::vector<Image<T>> grid(L);
  for (std::size_t l = 0; l < L; ++l)
    if (x1[l] >= 0) grid[l] = Image<T>(cw, ch, C + 1, T(0));
  parallel_for<std::size_t>(0, gh, [&](std::size_t cy) {
    for (std::size_t y = cy * fs; y < std::min(H, (cy + 1) * fs); ++y)
      for (std::size_t x = 0; x < W; ++x) {
        const std::int32_t l = labels(x, y);
        if (l < 0) continue;
        T* cell = &grid[std::size_t(l)](x / fs + margin, cy + margin, 0);
        for (std::size_t c = 0; c < C; ++c) cell[c] += src(x, y, c);
        cell[C] += T(1);
      }
  }, std::size_t(2));
  for (std::size_t l = 0; l < L; ++l)
    if (!grid[l].empty()) gaussianBlur(ImageView<const T>(grid[l].view()), grid[l].view(), sc, BlurBorder::Zero);
  const double half = 0.5 * double(f - 1);
  parallel_for<std::size_t>(0, H, [&](std::size_t y) {
    std::vector<T> acc(C + 1);
    const double v = (double(y) - half) / double(f) + double(margin);
    const std::size_t iv = std::size_t(std::floor(v));
    const T fv = T(v - double(iv));
    for (std::size_t x = 0; x < W; ++x) {
      const std::int32_t l = labels(x, y);
      if (l < 0) continue;
      const Image<T>& g = grid[std::size_t(l)];
      const double u = (double(x) - half) / double(f) + double(margin);
      const std::size_t iu = std::size_t(std::floor(u));
      const T fu = T(u - double(iu));
      const T* p00 = &g(iu, iv, 0);
      const T* p10 = &g(iu + 1, iv, 0);
      const T* p01 = &g(iu, iv + 1, 0);
      const T* p11 = &g(iu + 1, iv + 1, 0);
      const T w00 = (1 - fu) * (1 - fv), w10 = fu * (1 - fv), w01 = (1 - fu) * fv, w11 = fu * fv;
      for (std::size_t c = 0; c <= C; ++c) acc[c] = w00 * p00[c] + w10 * p10[c] + w01 * p01[c] + w11 * p11[c];
      for (std::size_t c = 0; c < C; ++c) out(x, y, c) = acc[C] > T(0) ? acc[c] / acc[C] : T(0);
    }
  }, std::size_t(8));
  zeroUnlabelled();
}

}  // namespace detail

/// Normalised convolution inside each labelled region: for every pixel p with label l >= 0,
///   out(p) = sum_q G(p - q) [label(q) = l] src(q) / sum_q G(p - q) [label(q) = l],
/// so values of other regions (and pixels with label < 0) never leak in; outside pixels
/// (label < 0) get 0. `labels` is W x H, one channel. Returns a W x H x C image.
/// `CoarseGrid` is used only when sigma >= 4 (smaller sigmas are evaluated exactly).
template <class TT>
Image<std::remove_const_t<TT>> gaussianBlurByLabel(ImageView<TT> src, ImageView<const std::int32_t> labels, double sigma,
                                                   BlurMethod method = BlurMethod::Exact) {
  using T = std::remove_const_t<TT>;
  static_assert(std::is_floating_point<T>::value, "morphage::gaussianBlurByLabel works on float or double images");
  Image<T> out(src.width(), src.height(), src.channels(), T(0));
  detail::blurByLabelInto(ImageView<const T>(src), labels, sigma, method, out.view());
  return out;
}

/// gaussianBlurByLabel in place (unlabelled pixels become 0): no second full-size image, for maps
/// of hundreds of MB.
template <class T>
void gaussianBlurByLabelInPlace(ImageView<T> image, ImageView<const std::int32_t> labels, double sigma,
                                BlurMethod method = BlurMethod::Exact) {
  static_assert(!std::is_const<T>::value, "morphage::gaussianBlurByLabelInPlace needs a mutable view");
  detail::blurByLabelInto(ImageView<const T>(image), labels, sigma, method, image);
}

/// Normalised convolution inside one mask (nonzero = inside): gaussianBlurByLabel with one label.
template <class TT, class M>
Image<std::remove_const_t<TT>> gaussianBlurMasked(ImageView<TT> src, ImageView<const M> mask, double sigma,
                                                  BlurMethod method = BlurMethod::Exact) {
  if (mask.width() != src.width() || mask.height() != src.height() || mask.channels() != 1)
    throw InvalidArgument("gaussianBlurMasked: mask is " + std::to_string(mask.width()) + "x" + std::to_string(mask.height()) + "x" +
                          std::to_string(mask.channels()) + ", expected " + std::to_string(src.width()) + "x" +
                          std::to_string(src.height()) + "x1");
  Image<std::int32_t> lab(src.width(), src.height(), 1, -1);
  for (std::size_t y = 0; y < src.height(); ++y)
    for (std::size_t x = 0; x < src.width(); ++x) lab(x, y) = mask(x, y) != M(0) ? 0 : -1;
  return gaussianBlurByLabel(src, ImageView<const std::int32_t>(lab.view()), sigma, method);
}

}  // namespace morphage
