/// \file surface_refinement.hpp
/// Geometry refinement against a normal map, thesis 2.7.5, Algorithm 2: the texels of a
/// geometry map move along their vertex-normal axes A until the surface between each texel and
/// its 8 neighbours is perpendicular to the normal map between them:
///
///     for every iteration, for every texel t:
///       error(t) = sum_s weight(s) <P(t) - P(s), n_ts> / <A(t), n_ts>
///     error -= gauss_convolution(error)        (only the high frequencies are corrected)
///     P -= error * A
///
/// Direct neighbours weigh twice as much as diagonal ones; the weights of the neighbours that
/// exist (inside the map and the mask) sum to one. n_ts is the normal map between the two
/// texels: for a direct neighbour the normalised mean of the two texels' normals, for a
/// diagonal neighbour the normalised mean of the four normals of the cell between them (the
/// thesis places positions between the normal-map entries, Figure 2.15; with both maps sampled
/// at the texel centres these are the normals at the edge and cell midpoints). One geometry is
/// refined per colour channel (3C normal channels give C geometries); their displacements along
/// the axes (5.5.2) and their own normal maps (eq. 5.16) are returned too.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "morphage/capture/geometry_map.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/image/gaussian_blur.hpp"
#include "morphage/image/image.hpp"

namespace morphage {

struct SurfaceRefinementOptions {
  int iterations = 40;          ///< the thesis uses 20-50
  double errorSigma = 8.0;      ///< Gaussian (texels) whose average is removed from the error
  BlurMethod errorBlur = BlurMethod::CoarseGrid;
  double diagonalWeight = 0.5;  ///< weight of a diagonal neighbour relative to a direct one
  double minAxisCosine = 0.2;   ///< neighbours whose n_ts is this close to perpendicular to A are skipped
};

struct SurfaceRefinementResult {
  Image<float> positions;     ///< W x H x 3C: the refined geometry of every channel
  Image<float> displacement;  ///< W x H x C: <P_refined - P_0, A> (5.5.2), 0 outside the mask
  Image<float> normals;       ///< W x H x 3C: normal maps of the refined geometries (eq. 5.16)
  Image<std::uint8_t> normalsMask;  ///< where `normals` is defined
  std::vector<double> rmsUpdate;    ///< per iteration: RMS of the applied update (all channels)
};

namespace detail {
inline bool srUnit(float* v) {
  const float l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(l > 0) || !std::isfinite(l)) return false;
  v[0] /= l, v[1] /= l, v[2] /= l;
  return true;
}

/// The masked Gaussian average of a scalar map, evaluated over and over on the same mask with
/// buffers allocated once: exact (separable, zero border, normalised by the blurred mask) for
/// small sigmas, on a grid of f x f cells (f = floor(sigma / 2)) for sigma >= 4, as
/// gaussianBlurByLabel's CoarseGrid.
class SrMaskedAverage {
public:
  SrMaskedAverage(const Image<std::uint8_t>& in, double sigma, BlurMethod method) : in_(in), W_(in.width()), H_(in.height()) {
    f_ = (method == BlurMethod::CoarseGrid && sigma >= 4.0) ? int(std::floor(sigma / 2.0)) : 1;
    const double ff = double(f_);
    sc_ = f_ == 1 ? sigma : std::sqrt(std::max(0.25, sigma * sigma - (ff * ff - 1) / 12.0 - ff * ff / 6.0)) / ff;
    cw_ = (W_ + std::size_t(f_) - 1) / std::size_t(f_), ch_ = (H_ + std::size_t(f_) - 1) / std::size_t(f_);
    sum_ = Image<float>(cw_, ch_, 1, 0.f);
    mass_ = Image<float>(cw_, ch_, 1, 0.f);
    for (std::size_t y = 0; y < H_; ++y)
      for (std::size_t x = 0; x < W_; ++x)
        if (in_(x, y)) mass_(x / std::size_t(f_), y / std::size_t(f_)) += 1.f;
    gaussianBlur(ImageView<const float>(mass_.view()), mass_.view(), sc_, BlurBorder::Zero);
    if (f_ > 1) {  // the bilinearly interpolated blurred mass, per texel, once
      massUp_ = Image<float>(W_, H_, 1, 0.f);
      parallel_for<std::size_t>(0, H_, [&](std::size_t y) {
        for (std::size_t x = 0; x < W_; ++x) massUp_(x, y) = up(mass_, x, y);
      }, std::size_t(16));
    }
  }
  /// err -= its masked Gaussian average (inside the mask; outside untouched).
  void subtractAverage(Image<float>& err) {
    const std::size_t f = std::size_t(f_);
    parallel_for<std::size_t>(0, ch_, [&](std::size_t cy) {
      float* row = sum_.row(cy);
      std::fill(row, row + cw_, 0.f);
      for (std::size_t y = cy * f; y < std::min(H_, (cy + 1) * f); ++y)
        for (std::size_t x = 0; x < W_; ++x)
          if (in_(x, y)) row[x / f] += err(x, y);
    }, std::size_t(4));
    gaussianBlur(ImageView<const float>(sum_.view()), sum_.view(), sc_, BlurBorder::Zero);
    parallel_for<std::size_t>(0, H_, [&](std::size_t y) {
      for (std::size_t x = 0; x < W_; ++x) {
        if (!in_(x, y)) continue;
        const float m = f == 1 ? mass_(x, y) : massUp_(x, y);
        if (m > 0) err(x, y) -= (f == 1 ? sum_(x, y) : up(sum_, x, y)) / m;
      }
    }, std::size_t(16));
  }

private:
  float up(const Image<float>& g, std::size_t x, std::size_t y) const {
    const double half = 0.5 * double(f_ - 1);
    const double u = std::min(std::max((double(x) - half) / f_, 0.0), double(cw_ - 1));
    const double v = std::min(std::max((double(y) - half) / f_, 0.0), double(ch_ - 1));
    const std::size_t x0 = std::size_t(u), y0 = std::size_t(v), x1 = std::min(x0 + 1, cw_ - 1), y1 = std::min(y0 + 1, ch_ - 1);
    const float tx = float(u - double(x0)), ty = float(v - double(y0));
    return (1 - ty) * ((1 - tx) * g(x0, y0) + tx * g(x1, y0)) + ty * ((1 - tx) * g(x0, y1) + tx * g(x1, y1));
  }
  const Image<std::uint8_t>& in_;
  std::size_t W_, H_, cw_ = 0, ch_ = 0;
  int f_ = 1;
  double sc_ = 0;
  Image<float> sum_, mass_, massUp_;
};
}  // namespace detail

/// Refines the geometry map `positions` (W x H x 3) along `axes` (W x H x 3, the interpolated
/// vertex normals; normalised here) so that its surface follows `normals` (W x H x 3C, C >= 1
/// normal maps, e.g. one per colour channel). `mask` (W x H, nonzero = on the surface) may be
/// empty. Throws InvalidArgument for mismatched sizes or non-finite values inside the mask,
/// Cancelled when `progress` asks.
template <class S, class N>
SurfaceRefinementResult refineSurface(ImageView<const S> positions, ImageView<const S> axes, ImageView<const N> normals,
                                      ImageView<const std::uint8_t> mask = {}, const SurfaceRefinementOptions& opt = {},
                                      const ProgressCallback& progress = {}) {
  const std::size_t W = positions.width(), H = positions.height();
  require(positions.channels() == 3 && W > 0 && H > 0, "refineSurface: positions must be a non-empty W x H x 3 map");
  auto sameSize = [&](std::size_t w, std::size_t h, const char* what) {
    if (w != W || h != H)
      throw InvalidArgument(std::string("refineSurface: ") + what + " is " + std::to_string(w) + "x" + std::to_string(h) +
                            ", expected the positions' " + std::to_string(W) + "x" + std::to_string(H));
  };
  sameSize(axes.width(), axes.height(), "the axis map");
  sameSize(normals.width(), normals.height(), "the normal map");
  require(axes.channels() == 3, "refineSurface: the axis map needs 3 channels, got " + std::to_string(axes.channels()));
  require(normals.channels() % 3 == 0 && normals.channels() > 0,
          "refineSurface: the normal map needs 3C channels, got " + std::to_string(normals.channels()));
  if (!mask.empty()) {
    sameSize(mask.width(), mask.height(), "the mask");
    require(mask.channels() == 1, "refineSurface: the mask needs 1 channel");
  }
  require(opt.iterations >= 0 && opt.errorSigma >= 0 && opt.diagonalWeight >= 0,
          "refineSurface: iterations, errorSigma and diagonalWeight must be >= 0");
  const std::size_t C = normals.channels() / 3, T = W * H;
  Image<std::uint8_t> in(W, H, 1, 1);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) in(x, y) = mask.empty() || mask(x, y) ? 1 : 0;

  Image<float> P0(W, H, 3), A(W, H, 3);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) {
      if (!in(x, y)) continue;
      for (std::size_t c = 0; c < 3; ++c) {
        P0(x, y, c) = float(positions(x, y, c));
        A(x, y, c) = float(axes(x, y, c));
      }
      for (std::size_t c = 0; c < 3 * C; ++c)
        if (!std::isfinite(double(normals(x, y, c))))
          throw InvalidArgument("refineSurface: non-finite normal at texel (" + std::to_string(x) + ", " + std::to_string(y) + ")");
      if (!std::isfinite(P0(x, y, 0) + P0(x, y, 1) + P0(x, y, 2)))
        throw InvalidArgument("refineSurface: non-finite position at texel (" + std::to_string(x) + ", " + std::to_string(y) + ")");
      if (!detail::srUnit(&A(x, y, 0)))
        throw InvalidArgument("refineSurface: zero or non-finite axis at texel (" + std::to_string(x) + ", " + std::to_string(y) + ")");
    }

  SurfaceRefinementResult res;
  res.positions = Image<float>(W, H, 3 * C, 0.f);
  res.displacement = Image<float>(W, H, C, 0.f);
  res.rmsUpdate.assign(std::size_t(opt.iterations), 0.0);
  // Normals between texels, 3 per texel: E (to the right neighbour), S (to the one below) and
  // D (the cell x..x+1, y..y+1: both diagonals through it). Zero = no normal there.
  Image<float> E(W, H, 3, 0.f), Sv(W, H, 3, 0.f), D(W, H, 3, 0.f);
  Image<float> coef(W, H, 8, 0.f);  // per direction: weight / <A, n_ts> / sum of the usable weights
  Image<float> P(W, H, 3), err(W, H, 1, 0.f), Nc(W, H, 3, 0.f);
  Image<std::uint8_t> nok(W, H, 1, 0);
  detail::SrMaskedAverage average(in, opt.errorSigma, opt.errorBlur);
  const float wd = float(opt.diagonalWeight), minCos = float(opt.minAxisCosine);
  const std::size_t totalSteps = C * std::size_t(std::max(1, opt.iterations));
  // the 8 neighbours: offset and which stored normal lies between (array, texel offset)
  const int ndx[8] = {1, -1, 0, 0, 1, -1, 1, -1}, ndy[8] = {0, 0, 1, -1, 1, 1, -1, -1};
  // normal of neighbour d of texel (x, y): E(x,y), E(x-1,y), S(x,y), S(x,y-1), D(x,y), D(x-1,y), D(x,y-1), D(x-1,y-1)
  const int nsx[8] = {0, -1, 0, 0, 0, -1, 0, -1}, nsy[8] = {0, 0, 0, -1, 0, 0, -1, -1};
  for (std::size_t ch = 0; ch < C; ++ch) {
    for (std::size_t y = 0; y < H; ++y)
      for (std::size_t x = 0; x < W; ++x) {
        if (!in(x, y)) continue;
        for (std::size_t c = 0; c < 3; ++c) Nc(x, y, c) = float(normals(x, y, 3 * ch + c));
        nok(x, y) = detail::srUnit(&Nc(x, y, 0)) ? 1 : 0;
      }
    auto good = [&](std::size_t x, std::size_t y) { return x < W && y < H && in(x, y) && nok(x, y); };
    parallel_for<std::size_t>(0, H, [&](std::size_t y) {
      for (std::size_t x = 0; x < W; ++x) {
        float* e = &E(x, y, 0);
        float* s = &Sv(x, y, 0);
        float* d = &D(x, y, 0);
        for (int q = 0; q < 3; ++q) e[q] = s[q] = d[q] = 0.f;
        if (!good(x, y)) continue;
        if (good(x + 1, y)) {
          for (std::size_t q = 0; q < 3; ++q) e[q] = Nc(x, y, q) + Nc(x + 1, y, q);
          if (!detail::srUnit(e)) e[0] = e[1] = e[2] = 0.f;
        }
        if (good(x, y + 1)) {
          for (std::size_t q = 0; q < 3; ++q) s[q] = Nc(x, y, q) + Nc(x, y + 1, q);
          if (!detail::srUnit(s)) s[0] = s[1] = s[2] = 0.f;
        }
        if (good(x + 1, y) && good(x, y + 1) && good(x + 1, y + 1)) {
          for (std::size_t q = 0; q < 3; ++q) d[q] = Nc(x, y, q) + Nc(x + 1, y, q) + Nc(x, y + 1, q) + Nc(x + 1, y + 1, q);
          if (!detail::srUnit(d)) d[0] = d[1] = d[2] = 0.f;
        }
      }
    }, std::size_t(8));
    // the neighbour normal of direction k at texel (x, y), or null
    auto between = [&](std::size_t x, std::size_t y, int k) -> const float* {
      const long long sx = (long long)x + ndx[k], sy = (long long)y + ndy[k];
      if (sx < 0 || sy < 0 || sx >= (long long)W || sy >= (long long)H || !in(std::size_t(sx), std::size_t(sy))) return nullptr;
      const std::size_t ax = std::size_t((long long)x + nsx[k]), ay = std::size_t((long long)y + nsy[k]);
      const Image<float>& arr = k < 2 ? E : (k < 4 ? Sv : D);
      const float* n = &arr(ax, ay, 0);
      return n[0] == 0.f && n[1] == 0.f && n[2] == 0.f ? nullptr : n;
    };
    // per texel and direction: weight / <A, n_ts>, normalised by the usable neighbours' weights
    // (0 for a neighbour that is missing, has no normal or is too oblique to the axis)
    parallel_for<std::size_t>(0, H, [&](std::size_t y) {
      for (std::size_t x = 0; x < W; ++x) {
        float* c = &coef(x, y, 0);
        for (int k = 0; k < 8; ++k) c[k] = 0.f;
        if (!in(x, y)) continue;
        float ws = 0;
        for (int k = 0; k < 8; ++k) {
          const float* n = between(x, y, k);
          if (!n) continue;
          const float an = A(x, y, 0) * n[0] + A(x, y, 1) * n[1] + A(x, y, 2) * n[2];
          if (!(an > minCos)) continue;
          const float w = k < 4 ? 1.f : wd;
          c[k] = w / an;
          ws += w;
        }
        if (ws > 0)
          for (int k = 0; k < 8; ++k) c[k] /= ws;
      }
    }, std::size_t(8));

    P = P0;
    for (int it = 0; it < opt.iterations; ++it) {
      parallel_for<std::size_t>(0, H, [&](std::size_t y) {
        // normals of the 8 directions at texel x: E(x), E(x-1), S(x), S(x, y-1), D(x), D(x-1), D(x, y-1), D(x-1, y-1)
        const float* Er = E.row(y);
        const float* Sr = Sv.row(y);
        const float* Su = y > 0 ? Sv.row(y - 1) : nullptr;
        const float* Dr = D.row(y);
        const float* Du = y > 0 ? D.row(y - 1) : nullptr;
        const float* Pr = P.row(y);
        const float* Pu = y > 0 ? P.row(y - 1) : nullptr;
        const float* Pd = y + 1 < H ? P.row(y + 1) : nullptr;
        const float* cr = coef.row(y);
        float* er = err.row(y);
        for (std::size_t x = 0; x < W; ++x) {
          const float* c = cr + 8 * x;
          const float* pt = Pr + 3 * x;
          float e = 0;
          auto term = [&](float ck, const float* ps, const float* n) {
            e += ck * ((pt[0] - ps[0]) * n[0] + (pt[1] - ps[1]) * n[1] + (pt[2] - ps[2]) * n[2]);
          };
          if (c[0] != 0.f) term(c[0], pt + 3, Er + 3 * x);
          if (c[1] != 0.f) term(c[1], pt - 3, Er + 3 * x - 3);
          if (c[2] != 0.f) term(c[2], Pd + 3 * x, Sr + 3 * x);
          if (c[3] != 0.f) term(c[3], Pu + 3 * x, Su + 3 * x);
          if (c[4] != 0.f) term(c[4], Pd + 3 * x + 3, Dr + 3 * x);
          if (c[5] != 0.f) term(c[5], Pd + 3 * x - 3, Dr + 3 * x - 3);
          if (c[6] != 0.f) term(c[6], Pu + 3 * x + 3, Du + 3 * x);
          if (c[7] != 0.f) term(c[7], Pu + 3 * x - 3, Du + 3 * x - 3);
          er[x] = e;
        }
      }, std::size_t(8));
      if (opt.errorSigma > 0) average.subtractAverage(err);
      double sq = 0;
      std::size_t n = 0;
      for (std::size_t t = 0; t < T; ++t) {
        if (!in.pixels()[t]) continue;
        const float e = err.pixels()[t];
        for (std::size_t q = 0; q < 3; ++q) P.pixels()[t * 3 + q] -= e * A.pixels()[t * 3 + q];
        sq += double(e) * e, ++n;
      }
      res.rmsUpdate[std::size_t(it)] += n ? sq / double(n) / double(C) : 0.0;
      reportProgress(progress, "surface refinement", ch * std::size_t(opt.iterations) + std::size_t(it) + 1, totalSteps);
    }
    for (std::size_t y = 0; y < H; ++y)
      for (std::size_t x = 0; x < W; ++x) {
        if (!in(x, y)) continue;
        float d = 0;
        for (std::size_t q = 0; q < 3; ++q) {
          res.positions(x, y, 3 * ch + q) = P(x, y, q);
          d += (P(x, y, q) - P0(x, y, q)) * A(x, y, q);
        }
        res.displacement(x, y, ch) = d;
      }
  }
  for (double& v : res.rmsUpdate) v = std::sqrt(v);
  Image<std::uint8_t> m255(W, H, 1, 0);
  for (std::size_t t = 0; t < T; ++t) m255.pixels()[t] = in.pixels()[t] ? 255 : 0;
  MaskedMap<float> nm = normalMapFromGeometry(res.positions, m255);
  res.normals = std::move(nm.values);
  res.normalsMask = std::move(nm.mask);
  return res;
}

}  // namespace morphage
