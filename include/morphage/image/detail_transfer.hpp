/// \file detail_transfer.hpp
/// Shading ratio and detail transfer (thesis 5.5.1): the ratio R = I / blur_sigma(I) keeps the
/// high frequencies (fine shading such as wrinkles) of an image, and R1 * blur_sigma(I2) puts the
/// detail of I1 onto the low frequencies of I2. Gaussian blur from gaussian_blur.hpp (separable,
/// reflect border by default). Where the blurred value is ~0 (|blur| <= epsilon) the ratio is 1,
/// so dark regions neither explode nor turn into NaN.
#pragma once

#include <cmath>
#include <string>
#include <type_traits>

#include "morphage/core/error.hpp"
#include "morphage/image/gaussian_blur.hpp"
#include "morphage/image/image.hpp"

namespace morphage {

/// I / blur(I) per pixel and channel; 1 where |blur(I)| <= epsilon. sigma > 0 in pixels.
template <class TT>
Image<std::remove_const_t<TT>> shadingRatio(ImageView<TT> imageIn, double sigma, double epsilon = 1e-6,
                                             BlurBorder border = BlurBorder::Reflect) {
  using T = std::remove_const_t<TT>;
  static_assert(std::is_floating_point<T>::value, "shadingRatio works on float or double images");
  const ImageView<const T> image(imageIn);
  require(!image.empty(), "shadingRatio: the image is empty");
  require(std::isfinite(sigma) && sigma > 0, "shadingRatio: sigma must be positive and finite, got " + std::to_string(sigma));
  require(std::isfinite(epsilon) && epsilon >= 0, "shadingRatio: epsilon must be finite and >= 0, got " + std::to_string(epsilon));
  const std::size_t n = image.width() * image.channels();
  for (std::size_t y = 0; y < image.height(); ++y)
    requireFinite(image.row(y), n, "shadingRatio: image row " + std::to_string(y));
  Image<T> ratio = gaussianBlur(image, sigma, border);
  for (std::size_t y = 0; y < image.height(); ++y) {
    const T* s = image.row(y);
    T* r = ratio.row(y);
    for (std::size_t i = 0; i < n; ++i) r[i] = std::abs(r[i]) > T(epsilon) ? s[i] / r[i] : T(1);
  }
  return ratio;
}

template <class T>
Image<T> shadingRatio(const Image<T>& image, double sigma, double epsilon = 1e-6, BlurBorder border = BlurBorder::Reflect) {
  return shadingRatio(image.view(), sigma, epsilon, border);
}

/// Detail transfer: shadingRatio(source) * blur(target). Same size; the source has 1 channel or
/// the target's channel count (a 1-channel ratio modulates every target channel).
template <class TA, class TB>
Image<std::remove_const_t<TB>> detailTransfer(ImageView<TA> sourceIn, ImageView<TB> targetIn, double sigma,
                                               double epsilon = 1e-6, BlurBorder border = BlurBorder::Reflect) {
  using T = std::remove_const_t<TB>;
  static_assert(std::is_same<std::remove_const_t<TA>, T>::value, "detailTransfer: source and target must share the type");
  const ImageView<const T> source(sourceIn), target(targetIn);
  require(!target.empty(), "detailTransfer: the target image is empty");
  if (source.width() != target.width() || source.height() != target.height() ||
      (source.channels() != target.channels() && source.channels() != 1))
    throw InvalidArgument("detailTransfer: source is " + std::to_string(source.width()) + "x" + std::to_string(source.height()) +
                          "x" + std::to_string(source.channels()) + ", expected the target's size " +
                          std::to_string(target.width()) + "x" + std::to_string(target.height()) + " with 1 or " +
                          std::to_string(target.channels()) + " channels");
  const Image<T> ratio = shadingRatio(source, sigma, epsilon, border);
  const std::size_t n = target.width() * target.channels();
  for (std::size_t y = 0; y < target.height(); ++y)
    requireFinite(target.row(y), n, "detailTransfer: target row " + std::to_string(y));
  Image<T> out = gaussianBlur(target, sigma, border);
  const std::size_t C = target.channels(), rc = ratio.channels();
  for (std::size_t y = 0; y < target.height(); ++y)
    for (std::size_t x = 0; x < target.width(); ++x)
      for (std::size_t c = 0; c < C; ++c) out(x, y, c) *= ratio(x, y, rc == 1 ? 0 : c);
  return out;
}

template <class T>
Image<T> detailTransfer(const Image<T>& source, const Image<T>& target, double sigma, double epsilon = 1e-6,
                        BlurBorder border = BlurBorder::Reflect) {
  return detailTransfer(source.view(), target.view(), sigma, epsilon, border);
}

}  // namespace morphage
