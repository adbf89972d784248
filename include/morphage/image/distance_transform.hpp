/// \file distance_transform.hpp
/// Exact Euclidean distance transform of a binary image in linear time (Felzenszwalb and
/// Huttenlocher, "Distance Transforms of Sampled Functions", 2012): the lower envelope of
/// parabolas along each column, then along each row of the column result.
#pragma once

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

namespace detail {
/// 1-D squared distance transform of f (n samples, +inf = no site) into d; v, z are scratch.
inline void edt1d(const double* f, std::size_t n, double* d, std::vector<std::size_t>& v, std::vector<double>& z) {
  const double inf = std::numeric_limits<double>::infinity();
  v.assign(n, 0);
  z.assign(n + 1, 0);
  std::size_t k = 0;
  bool any = false;
  for (std::size_t q = 0; q < n; ++q) {
    if (f[q] == inf) continue;
    if (!any) {
      v[0] = q;
      z[0] = -inf;
      z[1] = inf;
      any = true;
      continue;
    }
    double s;
    while (true) {
      const double p = double(v[k]);
      s = ((f[q] + double(q) * double(q)) - (f[v[k]] + p * p)) / (2.0 * double(q) - 2.0 * p);
      if (s <= z[k] && k > 0) --k;
      else break;
    }
    if (s <= z[k]) {  // k == 0 and the new parabola hides the first one everywhere
      v[0] = q;
      z[0] = -inf;
      z[1] = inf;
      continue;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = inf;
  }
  if (!any) {
    for (std::size_t q = 0; q < n; ++q) d[q] = inf;
    return;
  }
  k = 0;
  for (std::size_t q = 0; q < n; ++q) {
    while (z[k + 1] < double(q)) ++k;
    const double dq = double(q) - double(v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}
}  // namespace detail

/// Squared Euclidean distance (in pixels^2) from every pixel of a W x H single-channel image to
/// the nearest pixel whose value is nonzero ("site"); +inf when there are no sites. Exact.
/// `outsideIsSite`: also count every pixel just outside the image as a site (so the image
/// border acts like missing data). O(W H).
template <class T>
Image<double> squaredDistanceTransform(ImageView<T> sites, bool outsideIsSite = false) {
  using V = std::remove_const_t<T>;
  if (sites.channels() != 1) throw InvalidArgument("squaredDistanceTransform: expected 1 channel, got " + std::to_string(sites.channels()));
  const std::size_t W = sites.width(), H = sites.height();
  const double inf = std::numeric_limits<double>::infinity();
  // With outside sites, run on the image padded by one pixel on each side.
  const std::size_t pad = outsideIsSite ? 1 : 0, w = W + 2 * pad, h = H + 2 * pad;
  std::vector<double> g(w * h, inf);
  for (std::size_t y = 0; y < h; ++y)
    for (std::size_t x = 0; x < w; ++x) {
      const bool inside = x >= pad && y >= pad && x < W + pad && y < H + pad;
      const bool site = inside ? sites(x - pad, y - pad) != V(0) : true;
      if (site) g[y * w + x] = 0;
    }
  // columns
  parallel_for<std::size_t>(0, w, [&](std::size_t x) {
    std::vector<double> f(h), d(h), z;
    std::vector<std::size_t> v;
    for (std::size_t y = 0; y < h; ++y) f[y] = g[y * w + x];
    detail::edt1d(f.data(), h, d.data(), v, z);
    for (std::size_t y = 0; y < h; ++y) g[y * w + x] = d[y];
  }, std::size_t(64));
  // rows
  Image<double> out(W, H, 1, inf);
  parallel_for<std::size_t>(0, h, [&](std::size_t y) {
    std::vector<double> d(w), z;
    std::vector<std::size_t> v;
    detail::edt1d(&g[y * w], w, d.data(), v, z);
    if (y >= pad && y < H + pad)
      for (std::size_t x = 0; x < W; ++x) out(x, y - pad) = d[x + pad];
  }, std::size_t(64));
  return out;
}

/// Euclidean distance (pixels) to the nearest site; see squaredDistanceTransform.
template <class T>
Image<double> distanceTransform(ImageView<T> sites, bool outsideIsSite = false) {
  Image<double> d = squaredDistanceTransform(sites, outsideIsSite);
  for (auto& v : d.pixels()) v = std::sqrt(v);
  return d;
}

}  // namespace morphage
