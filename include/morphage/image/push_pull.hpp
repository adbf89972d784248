/// \file push_pull.hpp
/// Push-pull hole filling (Gortler et al., "The Lumigraph", 1996; thesis 2.5.1): the known
/// pixels are averaged down a pyramid ("pull": each level is the weighted mean of 2 x 2 pixels
/// of the level below, its weight the clamped sum of theirs), then the pyramid is collapsed
/// from the coarsest level ("push"): every pixel keeps its own value in proportion to its
/// weight and takes the bilinearly upsampled coarser level for the rest. Known pixels keep their
/// values exactly; every unknown pixel gets a smooth fill, however big the hole.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/image/image.hpp"

namespace morphage {

namespace detail {
template <class T>
struct PushPullLevel {
  std::size_t w = 0, h = 0;
  std::vector<T> value;   // w * h * C
  std::vector<T> weight;  // w * h, in [0, 1]
};
}  // namespace detail

/// Fills, in place, every pixel of `img` (W x H x C, float or double) whose mask entry is zero
/// with the push-pull interpolation of the pixels whose mask entry is nonzero; those keep their
/// values. `mask` is W x H x 1 of any arithmetic type. Throws InvalidArgument when the sizes
/// differ or no pixel is known (there is nothing to fill from). Non-finite values at unknown
/// pixels are allowed (they are overwritten); at known pixels they are rejected.
template <class T, class M>
void pushPullFill(ImageView<T> img, ImageView<const M> mask, const ProgressCallback& progress = {}) {
  static_assert(std::is_floating_point<T>::value, "morphage::pushPullFill works on float or double images");
  const std::size_t W = img.width(), H = img.height(), C = img.channels();
  if (mask.width() != W || mask.height() != H || mask.channels() != 1)
    throw InvalidArgument("pushPullFill: mask is " + std::to_string(mask.width()) + "x" + std::to_string(mask.height()) + "x" +
                          std::to_string(mask.channels()) + ", expected " + std::to_string(W) + "x" + std::to_string(H) + "x1");
  if (W == 0 || H == 0) return;
  detail::PushPullLevel<T> base;
  base.w = W, base.h = H;
  base.value.assign(W * H * C, T(0));
  base.weight.assign(W * H, T(0));
  std::size_t known = 0;
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) {
      if (mask(x, y) == M(0)) continue;
      ++known;
      base.weight[y * W + x] = T(1);
      for (std::size_t c = 0; c < C; ++c) {
        const T v = img(x, y, c);
        if (!std::isfinite(double(v)))
          throw InvalidArgument("pushPullFill: non-finite value at known pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                                "), channel " + std::to_string(c));
        base.value[(y * W + x) * C + c] = v;
      }
    }
  if (known == 0) throw InvalidArgument("pushPullFill: the mask marks no known pixel in the " + std::to_string(W) + "x" + std::to_string(H) + " image, nothing to fill from");
  if (known == W * H) return;

  // pull
  std::vector<detail::PushPullLevel<T>> levels;
  levels.push_back(std::move(base));
  while (levels.back().w > 1 || levels.back().h > 1) {
    const auto& f = levels.back();
    detail::PushPullLevel<T> c;
    c.w = (f.w + 1) / 2, c.h = (f.h + 1) / 2;
    c.value.assign(c.w * c.h * C, T(0));
    c.weight.assign(c.w * c.h, T(0));
    parallel_for<std::size_t>(0, c.h, [&](std::size_t y) {
      for (std::size_t x = 0; x < c.w; ++x) {
        T ws = 0;
        T* v = &c.value[(y * c.w + x) * C];
        for (std::size_t dy = 0; dy < 2; ++dy)
          for (std::size_t dx = 0; dx < 2; ++dx) {
            const std::size_t fx = 2 * x + dx, fy = 2 * y + dy;
            if (fx >= f.w || fy >= f.h) continue;
            const T w = f.weight[fy * f.w + fx];
            if (w <= T(0)) continue;
            ws += w;
            for (std::size_t k = 0; k < C; ++k) v[k] += w * f.value[(fy * f.w + fx) * C + k];
          }
        if (ws > T(0))
          for (std::size_t k = 0; k < C; ++k) v[k] /= ws;
        c.weight[y * c.w + x] = std::min(T(1), ws);
      }
    }, std::size_t(16));
    levels.push_back(std::move(c));
    reportProgress(progress, "push-pull: pull", levels.size(), 0);
  }
  // push: level k gets w v + (1 - w) * bilinear(level k+1)
  for (std::size_t k = levels.size() - 1; k-- > 0;) {
    auto& f = levels[k];
    const auto& c = levels[k + 1];
    parallel_for<std::size_t>(0, f.h, [&](std::size_t y) {
      const double cy = std::min(std::max(0.5 * double(y) - 0.25, 0.0), double(c.h - 1));
      const std::size_t y0 = std::size_t(cy), y1 = std::min(y0 + 1, c.h - 1);
      const T ty = T(cy - double(y0));
      for (std::size_t x = 0; x < f.w; ++x) {
        const T w = f.weight[y * f.w + x];
        if (w >= T(1)) continue;
        const double cx = std::min(std::max(0.5 * double(x) - 0.25, 0.0), double(c.w - 1));
        const std::size_t x0 = std::size_t(cx), x1 = std::min(x0 + 1, c.w - 1);
        const T tx = T(cx - double(x0));
        T* v = &f.value[(y * f.w + x) * C];
        for (std::size_t q = 0; q < C; ++q) {
          const T up = (1 - ty) * ((1 - tx) * c.value[(y0 * c.w + x0) * C + q] + tx * c.value[(y0 * c.w + x1) * C + q]) +
                       ty * ((1 - tx) * c.value[(y1 * c.w + x0) * C + q] + tx * c.value[(y1 * c.w + x1) * C + q]);
          v[q] = w * v[q] + (1 - w) * up;
        }
      }
    }, std::size_t(16));
    reportProgress(progress, "push-pull: push", levels.size() - k, levels.size());
  }
  const auto& f = levels[0];
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x)
      if (mask(x, y) == M(0))
        for (std::size_t c = 0; c < C; ++c) img(x, y, c) = f.value[(y * W + x) * C + c];
}

/// Push-pull fill returning a new image (the input is not changed).
template <class T, class M>
Image<std::remove_const_t<T>> pushPull(ImageView<T> img, ImageView<const M> mask, const ProgressCallback& progress = {}) {
  Image<std::remove_const_t<T>> out = Image<std::remove_const_t<T>>::fromView(img);
  pushPullFill(out.view(), mask, progress);
  return out;
}

}  // namespace morphage
