/// \file image_quilting.hpp
/// Texture synthesis by image quilting (Efros and Freeman 2001; thesis 5.6): square patches of
/// the input are laid on a grid overlapping by `overlap` pixels; each new patch is chosen among
/// the input positions whose sum of squared differences (SSD) over the overlap with what is
/// already placed lies within (1 + tolerance) of the best, at random (seeded); it is then pasted
/// along the minimum-error boundary cut (dynamic programming) through the vertical and the
/// horizontal overlap.
///
/// Candidate search: SSD = sum I^2 - 2 sum I*T + sum T^2 over the L-shaped overlap mask. The
/// squared input term comes from a summed-area table (O(1) per candidate); the cross term is a
/// blocked correlation: for every overlap pixel one contiguous multiply-add over a whole row of
/// candidates (channel-planar input), vectorisable, parallel over candidate rows. Exhaustive
/// (searchLevels 0) this is still O(candidates x overlap pixels) per patch; searchLevels > 0
/// searches a box-downsampled input exhaustively and refines the best few at full resolution.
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
#include "morphage/core/progress.hpp"
#include "morphage/core/random.hpp"
#include "morphage/image/image.hpp"

namespace morphage {

/// Parameters of imageQuilting.
struct ImageQuiltingOptions {
  std::size_t patchSize = 32;   ///< side of the square patches (pixels), > overlap
  std::size_t overlap = 8;      ///< overlap between neighbouring patches (pixels), > 0 with boundaryCut
  double tolerance = 0.1;       ///< candidates with error <= (1 + tolerance) x best are drawn uniformly
  std::uint64_t seed = 1;       ///< seed of the candidate draws (output is a function of the seed)
  bool boundaryCut = true;      ///< minimum-error boundary cut; false pastes whole patches
  /// Coarse-to-fine search: 0 = exhaustive exact SSD at every input position; L > 0 = exact
  /// SSD of every position on the input box-downsampled by 2^L, then the exact full-resolution
  /// SSD of the 2^L x 2^L positions under each of the `refineCandidates` best coarse ones, the
  /// tolerance rule applied among those. Needs overlap >= 2^L and patch divisible by 2^L.
  std::size_t searchLevels = 0;
  std::size_t refineCandidates = 16;  ///< coarse candidates refined at full resolution (searchLevels > 0)
  ProgressCallback progress;    ///< called every few waves of patches; return false to cancel
};

namespace detail {

/// Minimum-error boundary cut through an overlap of `rows` x `cols` pixel errors (row-major):
/// a path with one column per row, moving at most one column between consecutive rows,
/// minimising the sum of the errors on it (dynamic programming). Returns the column per row.
inline std::vector<std::size_t> quiltMinimumCut(const std::vector<double>& err, std::size_t rows, std::size_t cols) {
  require(rows > 0 && cols > 0 && err.size() == rows * cols, "quiltMinimumCut: error table must be rows x cols, non-empty");
  std::vector<double> E(err);
  for (std::size_t y = 1; y < rows; ++y)
    for (std::size_t x = 0; x < cols; ++x) {
      double m = E[(y - 1) * cols + x];
      if (x > 0) m = std::min(m, E[(y - 1) * cols + x - 1]);
      if (x + 1 < cols) m = std::min(m, E[(y - 1) * cols + x + 1]);
      E[y * cols + x] += m;
    }
  std::vector<std::size_t> path(rows);
  std::size_t best = 0;
  for (std::size_t x = 1; x < cols; ++x)
    if (E[(rows - 1) * cols + x] < E[(rows - 1) * cols + best]) best = x;
  path[rows - 1] = best;
  for (std::size_t y = rows - 1; y-- > 0;) {
    const std::size_t px = path[y + 1];
    std::size_t b = px;
    if (px > 0 && E[y * cols + px - 1] < E[y * cols + b]) b = px - 1;
    if (px + 1 < cols && E[y * cols + px + 1] < E[y * cols + b]) b = px + 1;
    path[y] = b;
  }
  return path;
}

inline void quiltCheckOptions(std::size_t inW, std::size_t inH, std::size_t outW, std::size_t outH,
                              const ImageQuiltingOptions& o) {
  if (inW == 0 || inH == 0) throw InvalidArgument("imageQuilting: the input image is empty");
  if (o.patchSize == 0) throw InvalidArgument("imageQuilting: patch size must be positive, got 0");
  if (o.patchSize <= o.overlap)
    throw InvalidArgument("imageQuilting: patch size must exceed the overlap, got patch " + std::to_string(o.patchSize) +
                          " and overlap " + std::to_string(o.overlap));
  if (o.boundaryCut && o.overlap == 0)
    throw InvalidArgument("imageQuilting: the boundary cut needs an overlap of at least 1 pixel, got 0");
  if (o.patchSize > inW || o.patchSize > inH)
    throw InvalidArgument("imageQuilting: patch size " + std::to_string(o.patchSize) + " exceeds the input " +
                          std::to_string(inW) + "x" + std::to_string(inH));
  if (outW < o.patchSize || outH < o.patchSize)
    throw InvalidArgument("imageQuilting: output size " + std::to_string(outW) + "x" + std::to_string(outH) +
                          " is smaller than one patch (" + std::to_string(o.patchSize) + ")");
  if (outW > (1u << 16) || outH > (1u << 16))
    throw InvalidArgument("imageQuilting: output size " + std::to_string(outW) + "x" + std::to_string(outH) +
                          " exceeds 65536 per side");
  if (!(std::isfinite(o.tolerance) && o.tolerance >= 0))
    throw InvalidArgument("imageQuilting: tolerance must be finite and >= 0, got " + std::to_string(o.tolerance));
  if (o.searchLevels > 0) {
    if (o.searchLevels > 4) throw InvalidArgument("imageQuilting: searchLevels must be 0..4, got " + std::to_string(o.searchLevels));
    const std::size_t f = std::size_t(1) << o.searchLevels;
    if (o.overlap < f || o.patchSize % f != 0)
      throw InvalidArgument("imageQuilting: searchLevels " + std::to_string(o.searchLevels) + " needs overlap >= " +
                            std::to_string(f) + " and a patch size divisible by " + std::to_string(f) + ", got overlap " +
                            std::to_string(o.overlap) + " and patch " + std::to_string(o.patchSize));
    if (o.refineCandidates == 0) throw InvalidArgument("imageQuilting: refineCandidates must be >= 1, got 0");
  }
}

/// Channel-planar float copy of an image and the summed-area table of sum_c I^2 (double).
struct QuiltSearchImage {
  std::size_t W = 0, H = 0, C = 0;
  std::vector<float> planes;  ///< (c * H + y) * W + x
  std::vector<double> sat;    ///< (W + 1) x (H + 1)
  double rect(std::size_t x0, std::size_t y0, std::size_t w, std::size_t h) const {
    const std::size_t s = W + 1;
    return sat[(y0 + h) * s + x0 + w] - sat[y0 * s + x0 + w] - sat[(y0 + h) * s + x0] + sat[y0 * s + x0];
  }
  void buildSat() {
    sat.assign((W + 1) * (H + 1), 0.0);
    for (std::size_t y = 0; y < H; ++y) {
      double rs = 0;
      for (std::size_t x = 0; x < W; ++x) {
        for (std::size_t c = 0; c < C; ++c) {
          const double v = planes[(c * H + y) * W + x];
          rs += v * v;
        }
        sat[(y + 1) * (W + 1) + x + 1] = sat[y * (W + 1) + x + 1] + rs;
      }
    }
  }
  /// Box-downsampled by f (floor of the size).
  QuiltSearchImage downsample(std::size_t f) const {
    QuiltSearchImage d;
    d.W = W / f;
    d.H = H / f;
    d.C = C;
    d.planes.assign(C * d.W * d.H, 0.0f);
    const float inv = 1.0f / float(f * f);
    for (std::size_t c = 0; c < C; ++c)
      for (std::size_t y = 0; y < d.H; ++y)
        for (std::size_t x = 0; x < d.W; ++x) {
          float s = 0;
          for (std::size_t j = 0; j < f; ++j)
            for (std::size_t i = 0; i < f; ++i) s += planes[(c * H + y * f + j) * W + x * f + i];
          d.planes[(c * d.H + y) * d.W + x] = s * inv;
        }
    d.buildSat();
    return d;
  }
};

/// One template sample over the overlap: position in the patch, channel, value.
struct QuiltTap {
  std::size_t x, y, c;
  float t;
};

/// SSD over the L-shaped overlap (left strip if `left`, top strip if `top`, of width O in a
/// P x P patch) of the template taps against every input position (u, v), u <= W - P, v <= H - P,
/// row-major into `err`. Squared input from the SAT, cross term by blocked correlation.
inline void quiltSearchErrors(const QuiltSearchImage& im, std::size_t P, std::size_t O, bool left, bool top,
                              const std::vector<QuiltTap>& taps, double B, std::vector<double>& err) {
  const std::size_t Nu = im.W - P + 1, Nv = im.H - P + 1;
  err.assign(Nu * Nv, 0.0);
  const std::size_t work = Nu * Nv * taps.size();
  parallel_for<std::size_t>(0, Nv, [&](std::size_t v) {
    std::vector<float> acc(Nu, 0.0f);
    float* __restrict a = acc.data();
    for (const QuiltTap& tp : taps) {
      const float* __restrict src = im.planes.data() + (tp.c * im.H + v + tp.y) * im.W + tp.x;
      const float t = tp.t;
      for (std::size_t u = 0; u < Nu; ++u) a[u] += t * src[u];
    }
    for (std::size_t u = 0; u < Nu; ++u) {
      double A = 0;
      if (left) A += im.rect(u, v, O, P);
      if (top) A += im.rect(u, v, P, O);
      if (left && top) A -= im.rect(u, v, O, O);
      err[v * Nu + u] = std::max(0.0, A - 2.0 * double(acc[u]) + B);
    }
  }, work < (std::size_t(1) << 23) ? Nv + 1 : std::size_t(4));  // small searches serially: a parallel region per
                                                                 // patch costs more than it saves (measured)
}

}  // namespace detail

/// Quilts a `outWidth` x `outHeight` texture (same channel count) from `input` (float or double,
/// finite). Throws InvalidArgument on bad parameters (see ImageQuiltingOptions).
template <class TT>
Image<std::remove_const_t<TT>> imageQuilting(ImageView<TT> inputView, std::size_t outWidth, std::size_t outHeight,
                                              const ImageQuiltingOptions& opt = {}) {
  using T = std::remove_const_t<TT>;
  static_assert(std::is_floating_point<T>::value, "imageQuilting works on float or double images (convert 8/16-bit first)");
  const ImageView<const T> in(inputView);
  const std::size_t W = in.width(), H = in.height(), C = in.channels();
  detail::quiltCheckOptions(W, H, outWidth, outHeight, opt);
  for (std::size_t y = 0; y < H; ++y) requireFinite(in.row(y), W * C, "imageQuilting: input row " + std::to_string(y));
  const std::size_t P = opt.patchSize, O = opt.overlap, S = P - O;
  const std::size_t nx = (outWidth - O + S - 1) / S, ny = (outHeight - O + S - 1) / S;
  const std::size_t CW = nx * S + O, CH = ny * S + O;
  Image<T> canvas(CW, CH, C);

  detail::QuiltSearchImage full;
  full.W = W;
  full.H = H;
  full.C = C;
  full.planes.resize(C * W * H);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x)
      for (std::size_t c = 0; c < C; ++c) full.planes[(c * H + y) * W + x] = float(in(x, y, c));
  full.buildSat();
  const std::size_t f = std::size_t(1) << opt.searchLevels;
  const bool coarse = opt.searchLevels > 0 && W / f >= P / f && H / f >= P / f;
  const detail::QuiltSearchImage small = coarse ? full.downsample(f) : detail::QuiltSearchImage{};
  const std::size_t Pc = P / f, Oc = O / f;

  const std::size_t Nu = W - P + 1, Nv = H - P + 1;  // candidates per row / column
  // Per-thread scratch of one patch placement.
  struct Scratch {
    std::vector<double> err, cerr, e;
    std::vector<std::size_t> pool, order, vcut, hcut;
    std::vector<detail::QuiltTap> taps, ctaps;
    std::vector<float> tmpl;
    std::vector<std::pair<double, std::size_t>> refined;
  };
  const auto place = [&](std::size_t gx, std::size_t gy, Scratch& sc) {
    auto& [err, cerr, e, pool, order, vcut, hcut, taps, ctaps, tmpl, refined] = sc;
    // Each patch draws from its own stream (seed, patch index): the result does not depend on
    // the order in which independent patches are placed, nor on the thread count.
    Random rng(Random::deriveSeed(opt.seed, gy * nx + gx));
    const std::size_t ox = gx * S, oy = gy * S;
    std::size_t su, sv;
    if (gx == 0 && gy == 0) {
      su = std::size_t(rng.uniformInt(Nu));
      sv = std::size_t(rng.uniformInt(Nv));
    } else {
      const bool left = gx > 0, top = gy > 0;
      // template taps over the L-shaped overlap
      taps.clear();
      double B = 0;
      for (std::size_t y = 0; y < P; ++y)
        for (std::size_t x = 0; x < P; ++x) {
          if (!((left && x < O) || (top && y < O))) continue;
          for (std::size_t c = 0; c < C; ++c) {
            const float t = float(canvas(ox + x, oy + y, c));
            B += double(t) * double(t);
            taps.push_back({x, y, c, t});
          }
        }
      refined.clear();
      if (!coarse) {
        detail::quiltSearchErrors(full, P, O, left, top, taps, B, err);
        for (std::size_t i = 0; i < err.size(); ++i) refined.emplace_back(err[i], i);
      } else {
        tmpl.assign(C * P * P, 0.0f);  // planar template for the full-resolution refinement
        for (std::size_t y = 0; y < P; ++y)
          for (std::size_t x = 0; x < P; ++x)
            for (std::size_t c = 0; c < C; ++c) tmpl[(c * P + y) * P + x] = float(canvas(ox + x, oy + y, c));
        ctaps.clear();
        double Bc = 0;
        const float inv = 1.0f / float(f * f);
        for (std::size_t y = 0; y < Pc; ++y)
          for (std::size_t x = 0; x < Pc; ++x) {
            if (!((left && x < Oc) || (top && y < Oc))) continue;
            for (std::size_t c = 0; c < C; ++c) {
              float t = 0;
              for (std::size_t j = 0; j < f; ++j)
                for (std::size_t i = 0; i < f; ++i) t += float(canvas(ox + x * f + i, oy + y * f + j, c));
              t *= inv;
              Bc += double(t) * double(t);
              ctaps.push_back({x, y, c, t});
            }
          }
        detail::quiltSearchErrors(small, Pc, Oc, left, top, ctaps, Bc, cerr);
        const std::size_t Ncu = small.W - Pc + 1;
        order.resize(cerr.size());
        for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
        const std::size_t K = std::min(opt.refineCandidates, order.size());
        std::partial_sort(order.begin(), order.begin() + std::ptrdiff_t(K), order.end(), [&](std::size_t a, std::size_t b) {
          return cerr[a] < cerr[b] || (cerr[a] == cerr[b] && a < b);
        });
        std::sort(order.begin(), order.begin() + std::ptrdiff_t(K));  // raster order: deterministic pool
        // exact SSD under each of the K best coarse candidates (serial: a parallel region per
        // patch costs more than these ~0.3 M multiply-adds on a shared machine)
        const std::size_t ff = f * f;
        refined.assign(K * ff, {std::numeric_limits<double>::infinity(), 0});
        for (std::size_t k = 0; k < K; ++k) {
          const std::size_t U = order[k] % Ncu, V = order[k] / Ncu;
          for (std::size_t dv = 0; dv < f; ++dv)
            for (std::size_t du = 0; du < f; ++du) {
              const std::size_t u = U * f + du, v = V * f + dv;
              if (u >= Nu || v >= Nv) continue;
              // rows of the mask: y < O the whole patch width (if top), else the left O columns
              double e = 0;
              for (std::size_t c = 0; c < C; ++c)
                for (std::size_t y = 0; y < P; ++y) {
                  const std::size_t w = (top && y < O) ? P : (left ? O : 0);
                  const float* __restrict a = full.planes.data() + (c * H + v + y) * W + u;
                  const float* __restrict b = tmpl.data() + (c * P + y) * P;
                  float r = 0;
                  for (std::size_t x = 0; x < w; ++x) {
                    const float d = a[x] - b[x];
                    r += d * d;
                  }
                  e += double(r);
                }
              refined[k * ff + dv * f + du] = {e, v * Nu + u};
            }
        }
      }
      double best = std::numeric_limits<double>::infinity();
      for (const auto& r : refined) best = std::min(best, r.first);
      const double thr = best * (1.0 + opt.tolerance) + 1e-9 * (B + 1e-30);
      pool.clear();
      for (const auto& r : refined)
        if (r.first <= thr) pool.push_back(r.second);
      const std::size_t pick = pool[std::size_t(rng.uniformInt(pool.size()))];
      su = pick % Nu;
      sv = pick / Nu;
    }
    // boundary cuts
    vcut.assign(P, 0);
    hcut.assign(P, 0);
    if (opt.boundaryCut) {
      auto pixErr = [&](std::size_t x, std::size_t y) {
        double e = 0;
        for (std::size_t c = 0; c < C; ++c) {
          const double d = double(canvas(ox + x, oy + y, c)) - double(in(su + x, sv + y, c));
          e += d * d;
        }
        return e;
      };
      e.assign(P * O, 0.0);
      if (gx > 0) {
        for (std::size_t y = 0; y < P; ++y)
          for (std::size_t x = 0; x < O; ++x) e[y * O + x] = pixErr(x, y);
        vcut = detail::quiltMinimumCut(e, P, O);
      }
      if (gy > 0) {  // transposed: one row per output column
        for (std::size_t x = 0; x < P; ++x)
          for (std::size_t y = 0; y < O; ++y) e[x * O + y] = pixErr(x, y);
        hcut = detail::quiltMinimumCut(e, P, O);
      }
    }
    for (std::size_t y = 0; y < P; ++y)
      for (std::size_t x = 0; x < P; ++x) {
        if (gx > 0 && x < vcut[y]) continue;  // left of the vertical cut: keep what is there
        if (gy > 0 && y < hcut[x]) continue;  // above the horizontal cut
        for (std::size_t c = 0; c < C; ++c) canvas(ox + x, oy + y, c) = in(su + x, sv + y, c);
      }
  };
  // Wavefront: patch (gx, gy) overlaps its left neighbours and the row above up to m patches to
  // either side (m S < P), so every patch of wave gx + (m + 1) gy depends on earlier waves only,
  // and the patches of one wave, m + 1 columns apart, neither overlap nor read each other.
  const std::size_t m = (P + S - 1) / S - 1, waves = (nx - 1) + (m + 1) * (ny - 1) + 1;
  std::vector<std::pair<std::size_t, std::size_t>> wave;
  for (std::size_t t = 0; t < waves; ++t) {
    if (t % nx == 0) reportProgress(opt.progress, "quilting", t, waves);
    wave.clear();
    for (std::size_t gy = 0; gy < ny; ++gy)
      if (t >= (m + 1) * gy && t - (m + 1) * gy < nx) wave.emplace_back(t - (m + 1) * gy, gy);
    parallel_for<std::size_t>(0, wave.size(), [&](std::size_t i) {
      thread_local Scratch sc;
      place(wave[i].first, wave[i].second, sc);
    }, std::size_t(1));
  }
  reportProgress(opt.progress, "quilting", waves, waves);
  Image<T> out(outWidth, outHeight, C);
  for (std::size_t y = 0; y < outHeight; ++y)
    std::copy(canvas.row(y), canvas.row(y) + outWidth * C, out.row(y));
  return out;
}

/// Convenience overload for an Image.
template <class T>
Image<T> imageQuilting(const Image<T>& input, std::size_t outWidth, std::size_t outHeight,
                       const ImageQuiltingOptions& opt = {}) {
  return imageQuilting(input.view(), outWidth, outHeight, opt);
}

}  // namespace morphage
