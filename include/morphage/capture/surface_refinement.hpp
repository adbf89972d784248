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
#include <utility>
#include <vector>

#include "morphage/capture/geometry_map.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/large_buffer.hpp"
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
    if (f_ > 1) {  // bilinear weights from the cell grid, per column and per row, and the blurred mass per texel, once
      cols_.resize(W_);
      rows_.resize(H_);
      for (std::size_t x = 0; x < W_; ++x) cols_[x] = tap(x, cw_);
      for (std::size_t y = 0; y < H_; ++y) rows_[y] = tap(y, ch_);
      massUp_ = Image<float>(W_, H_, 1, 0.f);
      parallel_for<std::size_t>(0, H_, [&](std::size_t y) {
        for (std::size_t x = 0; x < W_; ++x) massUp_(x, y) = up(mass_, x, y);
      }, std::size_t(16));
    }
  }
  /// err -= its masked Gaussian average (inside the mask; outside untouched), with the caller's
  /// work on the same rows in the same passes over the map: `fill(y)` writes row y of err just
  /// before it is summed into the cells, `use(y)` reads row y just after its average is
  /// subtracted. fill may read anything but err; use may write what fill reads only in row y.
  template <class Fill, class Use>
  void subtractAverage(Image<float>& err, Fill&& fill, Use&& use) {
    const std::size_t f = std::size_t(f_);
    parallel_for<std::size_t>(0, ch_, [&](std::size_t cy) {
      float* row = sum_.row(cy);
      std::fill(row, row + cw_, 0.f);
      for (std::size_t y = cy * f; y < std::min(H_, (cy + 1) * f); ++y) {
        fill(y);
        const std::uint8_t* inr = in_.row(y);
        const float* er = err.row(y);
        for (std::size_t cx = 0, x = 0; cx < cw_; ++cx) {
          float acc = row[cx];
          for (const std::size_t xe = std::min(W_, x + f); x < xe; ++x)
            if (inr[x]) acc += er[x];
          row[cx] = acc;
        }
      }
    }, std::size_t(4));
    gaussianBlur(ImageView<const float>(sum_.view()), sum_.view(), sc_, BlurBorder::Zero);
    parallel_for<std::size_t>(0, H_, [&](std::size_t y) {
      const std::uint8_t* inr = in_.row(y);
      float* er = err.row(y);
      if (f == 1) {
        for (std::size_t x = 0; x < W_; ++x)
          if (inr[x] && mass_(x, y) > 0) er[x] -= sum_(x, y) / mass_(x, y);
        use(y);
        return;
      }
      const float* mu = massUp_.row(y);
      const Tap ty = rows_[y];
      const float* g0 = sum_.row(ty.i0);
      const float* g1 = sum_.row(ty.i1);
      for (std::size_t x = 0; x < W_; ++x) {
        if (!inr[x] || !(mu[x] > 0)) continue;
        const Tap tx = cols_[x];
        er[x] -= ((1 - ty.t) * ((1 - tx.t) * g0[tx.i0] + tx.t * g0[tx.i1]) + ty.t * ((1 - tx.t) * g1[tx.i0] + tx.t * g1[tx.i1])) / mu[x];
      }
      use(y);
    }, std::size_t(16));
  }
  /// err -= its masked Gaussian average.
  void subtractAverage(Image<float>& err) {
    subtractAverage(err, [](std::size_t) {}, [](std::size_t) {});
  }

private:
  /// Linear interpolation between cells i0 and i1 (weight t on i1) for texel coordinate x.
  struct Tap {
    std::size_t i0, i1;
    float t;
  };
  Tap tap(std::size_t x, std::size_t cells) const {
    const double half = 0.5 * double(f_ - 1);
    const double u = std::min(std::max((double(x) - half) / f_, 0.0), double(cells - 1));
    const std::size_t i0 = std::size_t(u);
    return {i0, std::min(i0 + 1, cells - 1), float(u - double(i0))};
  }
  float up(const Image<float>& g, std::size_t x, std::size_t y) const {
    const Tap tx = cols_[x], ty = rows_[y];
    return (1 - ty.t) * ((1 - tx.t) * g(tx.i0, ty.i0) + tx.t * g(tx.i1, ty.i0)) +
           ty.t * ((1 - tx.t) * g(tx.i0, ty.i1) + tx.t * g(tx.i1, ty.i1));
  }
  const Image<std::uint8_t>& in_;
  std::size_t W_, H_, cw_ = 0, ch_ = 0;
  int f_ = 1;
  double sc_ = 0;
  Image<float> sum_, mass_, massUp_;
  std::vector<Tap> cols_, rows_;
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
  Image<float> P0(W, H, 3), A(W, H, 3);
  // Conversion and checks in parallel; the first bad texel in row order is reported.
  std::vector<std::pair<std::size_t, int>> bad(H, {W, 0});  // per row: first bad x, what
  parallel_for<std::size_t>(0, H, [&](std::size_t y) {
    for (std::size_t x = 0; x < W; ++x) {
      in(x, y) = mask.empty() || mask(x, y) ? 1 : 0;
      if (!in(x, y)) continue;
      for (std::size_t c = 0; c < 3; ++c) {
        P0(x, y, c) = float(positions(x, y, c));
        A(x, y, c) = float(axes(x, y, c));
      }
      int what = 0;
      for (std::size_t c = 0; c < 3 * C && !what; ++c)
        if (!std::isfinite(double(normals(x, y, c)))) what = 1;
      if (!what && !std::isfinite(P0(x, y, 0) + P0(x, y, 1) + P0(x, y, 2))) what = 2;
      if (!what && !detail::srUnit(&A(x, y, 0))) what = 3;
      if (what) {
        bad[y] = {x, what};
        return;
      }
    }
  }, std::size_t(16));
  for (std::size_t y = 0; y < H; ++y) {
    if (!bad[y].second) continue;
    static const char* const kind[] = {"", "non-finite normal", "non-finite position", "zero or non-finite axis"};
    throw InvalidArgument(std::string("refineSurface: ") + kind[bad[y].second] + " at texel (" + std::to_string(bad[y].first) +
                          ", " + std::to_string(y) + ")");
  }

  SurfaceRefinementResult res;
  res.positions = Image<float>(W, H, 3 * C, 0.f);
  res.displacement = Image<float>(W, H, C, 0.f);
  res.rmsUpdate.assign(std::size_t(opt.iterations), 0.0);
  Image<float> beta(W, H, 8, 0.f);  // the error's stencil, see below
  Image<float> Bm(W, H, 1, 0.f), alpha(W, H, 1, 0.f), err(W, H, 1, 0.f), Nc(W, H, 3, 0.f);
  LargeVector<float> h((W + 2) * (H + 2), 0.f);  // offsets along the axes, padded
  std::vector<double> rowSq(H, 0.0);
  std::vector<std::size_t> rowN(H, 0);
  Image<std::uint8_t> nok(W, H, 1, 0);
  detail::SrMaskedAverage average(in, opt.errorSigma, opt.errorBlur);
  const float wd = float(opt.diagonalWeight), minCos = float(opt.minAxisCosine);
  const std::size_t totalSteps = C * std::size_t(std::max(1, opt.iterations));
  // the 8 neighbours' offsets, and the top-left texel of the pair (k < 4: right, left, below,
  // above) or of the 2 x 2 cell (diagonals) whose normals give n_ts
  const int ndx[8] = {1, -1, 0, 0, 1, -1, 1, -1}, ndy[8] = {0, 0, 1, -1, 1, 1, -1, -1};
  const int nsx[8] = {0, -1, 0, 0, 0, -1, 0, -1}, nsy[8] = {0, 0, 0, -1, 0, 0, -1, -1};
  for (std::size_t ch = 0; ch < C; ++ch) {
    parallel_for<std::size_t>(0, H, [&](std::size_t y) {
      for (std::size_t x = 0; x < W; ++x) {
        if (!in(x, y)) continue;
        for (std::size_t c = 0; c < 3; ++c) Nc(x, y, c) = float(normals(x, y, 3 * ch + c));
        nok(x, y) = detail::srUnit(&Nc(x, y, 0)) ? 1 : 0;
      }
    }, std::size_t(16));
    auto good = [&](std::size_t x, std::size_t y) { return x < W && y < H && in(x, y) && nok(x, y); };
    // n_ts, once per pair and cell: E (texel and its right neighbour), S (texel and the one
    // below) and D (the 2 x 2 cell to the lower right: both diagonals through it) are the
    // normalised means of those texels' normals; zero where there is none. They are made per
    // block of rows (plus the row above the block), so no full-size map of them is needed.
    // Per texel and direction, c_k = weight / <A, n_ts>, normalised by the usable neighbours'
    // weights (0 for a neighbour that is missing, has no normal or is too oblique to the axis).
    // Every texel moves along its own axis only, P = P0 + h A, so the error is affine in the
    // scalar offsets h:
    //   error(t) = sum_k c_k <P0(t) - P0(s_k) + h(t) A(t) - h(s_k) A(s_k), n_k>
    //            = B(t) + alpha(t) h(t) - sum_k beta_k(t) h(s_k),
    // B = sum_k c_k <P0(t) - P0(s_k), n_k>, alpha = sum_k c_k <A(t), n_k> (1 where any neighbour
    // is usable), beta_k = c_k <A(s_k), n_k>: a 9-point stencil on one float per texel instead of
    // eight 3-vector differences and dot products. `beta` holds the 8 beta_k.
    constexpr std::size_t blockRows = 32;
    parallel_for<std::size_t>(0, (H + blockRows - 1) / blockRows, [&](std::size_t blk) {
      const std::size_t y0 = blk * blockRows, y1 = std::min(H, y0 + blockRows), r0 = y0 > 0 ? y0 - 1 : 0;
      thread_local std::vector<float> esd;  // reused: a fresh 2.4 MB block per row block page-faulted
      esd.assign((y1 - r0) * W * 9, 0.f);
      const auto pairs = [&](std::size_t x, std::size_t y) { return &esd[((y - r0) * W + x) * 9]; };
      for (std::size_t y = r0; y < y1; ++y)
        for (std::size_t x = 0; x < W; ++x) {
          if (!good(x, y)) continue;
          float* e = pairs(x, y);
          float* sv = e + 3;
          float* d = e + 6;
          if (good(x + 1, y)) {
            for (std::size_t q = 0; q < 3; ++q) e[q] = Nc(x, y, q) + Nc(x + 1, y, q);
            if (!detail::srUnit(e)) e[0] = e[1] = e[2] = 0.f;
          }
          if (good(x, y + 1)) {
            for (std::size_t q = 0; q < 3; ++q) sv[q] = Nc(x, y, q) + Nc(x, y + 1, q);
            if (!detail::srUnit(sv)) sv[0] = sv[1] = sv[2] = 0.f;
          }
          if (good(x + 1, y) && good(x, y + 1) && good(x + 1, y + 1)) {
            for (std::size_t q = 0; q < 3; ++q) d[q] = Nc(x, y, q) + Nc(x + 1, y, q) + Nc(x, y + 1, q) + Nc(x + 1, y + 1, q);
            if (!detail::srUnit(d)) d[0] = d[1] = d[2] = 0.f;
          }
        }
      for (std::size_t y = y0; y < y1; ++y)
        for (std::size_t x = 0; x < W; ++x) {
          float* c = &beta(x, y, 0);
          for (int k = 0; k < 8; ++k) c[k] = 0.f;
          Bm(x, y) = alpha(x, y) = 0.f;
          if (!in(x, y)) continue;
          const float* nk[8] = {};
          float ws = 0;
          for (int k = 0; k < 8; ++k) {
            const long long sx = (long long)x + ndx[k], sy = (long long)y + ndy[k];
            if (sx < 0 || sy < 0 || sx >= (long long)W || sy >= (long long)H || !in(std::size_t(sx), std::size_t(sy))) continue;
            const float* n = pairs(std::size_t((long long)x + nsx[k]), std::size_t((long long)y + nsy[k])) + (k < 2 ? 0 : k < 4 ? 3 : 6);
            if (n[0] == 0.f && n[1] == 0.f && n[2] == 0.f) continue;
            const float an = A(x, y, 0) * n[0] + A(x, y, 1) * n[1] + A(x, y, 2) * n[2];
            if (!(an > minCos)) continue;
            const float w = k < 4 ? 1.f : wd;
            c[k] = w / an;
            ws += w;
            nk[k] = n;
          }
          if (!(ws > 0)) continue;
          float b = 0, al = 0;
          const float inv = 1.f / ws;
          for (int k = 0; k < 8; ++k) {
            if (c[k] == 0.f) continue;
            c[k] *= inv;
            const float* n = nk[k];
            const std::size_t sx = std::size_t((long long)x + ndx[k]), sy = std::size_t((long long)y + ndy[k]);
            float dp = 0, at = 0, as = 0;
            for (std::size_t q = 0; q < 3; ++q) {
              dp += (P0(x, y, q) - P0(sx, sy, q)) * n[q];
              at += A(x, y, q) * n[q];
              as += A(sx, sy, q) * n[q];
            }
            b += c[k] * dp;
            al += c[k] * at;
            c[k] *= as;
          }
          Bm(x, y) = b;
          alpha(x, y) = al;
        }
    }, std::size_t(1));

    // h on a map padded by one texel of zeros: neighbours outside the map have beta = 0, so the
    // stencil needs no bounds tests.
    const std::size_t PW = W + 2;
    std::fill(h.begin(), h.end(), 0.f);
    auto hAt = [&](std::size_t x, std::size_t y) -> float& { return h[(y + 1) * PW + x + 1]; };
    // one iteration: the error of row y (the stencil; reads h), then, once the average is
    // removed, the update of row y (writes h's row y only) with the per-row sums of the squared
    // update, added in row order (the same RMS for any thread count)
    const auto errorRow = [&](std::size_t y) {
      const float* hu = &h[y * PW + 1];
      const float* hr = &h[(y + 1) * PW + 1];
      const float* hd = &h[(y + 2) * PW + 1];
      const float* br = beta.row(y);
      const float* Br = Bm.row(y);
      const float* ar = alpha.row(y);
      float* er = err.row(y);
      for (std::size_t x = 0; x < W; ++x) {
        const float* c = br + 8 * x;
        er[x] = Br[x] + ar[x] * hr[x] -
                (c[0] * hr[x + 1] + c[1] * hr[x - 1] + c[2] * hd[x] + c[3] * hu[x] + c[4] * hd[x + 1] + c[5] * hd[x - 1] +
                 c[6] * hu[x + 1] + c[7] * hu[x - 1]);
      }
    };
    const auto updateRow = [&](std::size_t y) {
      double sq = 0;
      std::size_t n = 0;
      const std::uint8_t* inr = in.row(y);
      const float* er = err.row(y);
      float* hr = &h[(y + 1) * PW + 1];
      for (std::size_t x = 0; x < W; ++x) {
        if (!inr[x]) continue;
        hr[x] -= er[x];
        sq += double(er[x]) * er[x], ++n;
      }
      rowSq[y] = sq;
      rowN[y] = n;
    };
    for (int it = 0; it < opt.iterations; ++it) {
      if (opt.errorSigma > 0) {
        average.subtractAverage(err, errorRow, updateRow);
      } else {
        parallel_for<std::size_t>(0, H, errorRow, std::size_t(8));
        parallel_for<std::size_t>(0, H, updateRow, std::size_t(16));
      }
      double sq = 0;
      std::size_t n = 0;
      for (std::size_t y = 0; y < H; ++y) sq += rowSq[y], n += rowN[y];
      res.rmsUpdate[std::size_t(it)] += n ? sq / double(n) / double(C) : 0.0;
      reportProgress(progress, "surface refinement", ch * std::size_t(opt.iterations) + std::size_t(it) + 1, totalSteps);
    }
    parallel_for<std::size_t>(0, H, [&](std::size_t y) {
      for (std::size_t x = 0; x < W; ++x) {
        if (!in(x, y)) continue;
        const float d = hAt(x, y);
        for (std::size_t q = 0; q < 3; ++q) res.positions(x, y, 3 * ch + q) = P0(x, y, q) + d * A(x, y, q);
        res.displacement(x, y, ch) = d;
      }
    }, std::size_t(16));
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
