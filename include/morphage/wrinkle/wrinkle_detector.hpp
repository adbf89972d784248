/// \file wrinkle_detector.hpp
/// Wrinkle detection in a texture (thesis 5.8): steerable second-derivative-of-Gaussian filters
/// (the three-filter basis of Freeman and Adelson, G_xx, G_xy, G_yy) give, for every pixel and
/// every angle bin phi_l of the occurrence map, the response of a dark line with tangent angle
/// phi_l: the second derivative across it, s^2 D_across(phi) = s^2 (sin^2 phi I_xx - 2 sin phi cos
/// phi I_xy + cos^2 phi I_yy), kept where positive (a valley). Beyond the thesis, for real
/// textures: the response is taken at several scales s (scale-normalised, in units of each scale's
/// robust noise level, the best scale per pixel), and the second derivative along the line is
/// subtracted where positive, so a dark blob (an eye, a pore) is not a line. Multiplied by the
/// wrinkle occurrence prior at the same orientation, M_f(x, phi) = R(x, phi) M_p(x, phi) (eq. 5.17;
/// the prior saturated at `priorKnee` of its maximum, see the options), it favours the lines where
/// wrinkles occur over other edges (eyes, hair). The best angle per pixel, non-maximum
/// suppression across the line, and a threshold relative to the strongest response (and above the
/// noise) give ridge pixels; curves are traced from the strongest ones along their angle (as the
/// sampler traces, but starting at the maximum response) while the response stays above a lower
/// threshold, trimmed where it falls below a fraction of the curve's median, and fitted with cubic
/// Bezier splines. Conventions: pixel (x, y) centred at (x + 0.5, y + 0.5), y down, angles
/// atan2(dy, dx) folded into [0, pi), as in the labeled curves and ParzenMap3D.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/image/gaussian_blur.hpp"
#include "morphage/image/image.hpp"
#include "morphage/wrinkle/bezier_band.hpp"
#include "morphage/wrinkle/parzen_map3d.hpp"

namespace morphage {

/// Options of WrinkleDetector.
struct WrinkleDetectorOptions {
  double sigma = 1.5;          ///< smallest scale of the Gaussian derivative filters, pixels
  /// Number of filter scales sigma, sigma q, sigma q^2, ... (q = scaleStep). Each scale's response
  /// is the scale-normalised s^2 second derivative (whose peak for a Gaussian valley of width w,
  /// 2 / (3 sqrt 3) of its depth at s = sqrt(2) w, does not depend on w) divided by that scale's
  /// noise level; the best scale wins, so one threshold finds thin and wide wrinkles without
  /// following skin texture at the scales where it is strong. 1: a single scale.
  int scales = 4;
  double scaleStep = 1.4142135623730951;
  double threshold = 0.2;      ///< ridge pixels: response >= threshold x the strongest response (and noiseFactor)
  double continueFraction = 0.4;  ///< tracing continues while the response >= this x the ridge threshold
  double endFraction = 0.25;   ///< then both ends are trimmed where the response is below this x the curve's median
  double minLength = 12;       ///< shorter traced curves are dropped (pixels)
  double maxTurnDegrees = 25;  ///< largest angle change between tracing steps
  double separation = 3;       ///< pixels within this distance of a traced curve start no new curve
  int anglesWithoutPrior = 36; ///< angle bins when no occurrence map is given
  double segmentLength = 40;   ///< one cubic segment per this many pixels of a fitted curve
  /// The prior enters as min(1, M_p / (priorKnee max M_p)): where wrinkles are at all likely it
  /// counts fully, so wrinkles of sparsely sampled regions are not lost to the global threshold;
  /// where they never occur it is near 0. 1 gives the plain product of eq. 5.17 (up to scale).
  double priorKnee = 0.05;
  /// Line, not blob: the response is s^2 (D_across - blobSuppression max(0, D_along)), the second
  /// derivatives across and along the line; a straight valley keeps its response, a dark disk
  /// (D_along = D_across at its centre) loses it. 0: the plain oriented response of the thesis.
  double blobSuppression = 1;
  /// Ridge pixels must also reach noiseFactor x the noise level of their scale (Response::noise):
  /// in an image without strong wrinkles the relative threshold alone would pick skin texture and
  /// 8-bit quantisation steps. 0: off.
  double noiseFactor = 6;
};

/// A detected wrinkle: the fitted curve, the traced points, and its mean response (relative to
/// the strongest response of the image).
struct DetectedWrinkle {
  BezierBand<double> curve;
  std::vector<Eigen::Vector2d> points;
  double strength = 0;
};

/// Detects wrinkle curves in a one-channel image; see the file comment.
class WrinkleDetector {
public:
  explicit WrinkleDetector(const WrinkleDetectorOptions& opt = {}) : opt_(opt) {
    if (!(opt_.sigma >= 0.5 && opt_.sigma <= 50)) throw InvalidArgument("WrinkleDetector: sigma must be in 0.5..50 pixels");
    if (opt_.scales < 1 || opt_.scales > 16 || !(opt_.scaleStep > 1.05 && opt_.scaleStep <= 4) ||
        !(opt_.sigma * std::pow(opt_.scaleStep, opt_.scales - 1) <= 100))
      throw InvalidArgument("WrinkleDetector: scales must be in 1..16, scaleStep in (1.05, 4] and the largest scale at most 100 "
                            "pixels");
    if (!(opt_.threshold > 0 && opt_.threshold < 1)) throw InvalidArgument("WrinkleDetector: threshold must be in (0, 1)");
    if (!(opt_.continueFraction > 0 && opt_.continueFraction <= 1 && opt_.endFraction >= 0 && opt_.endFraction <= 1))
      throw InvalidArgument("WrinkleDetector: continueFraction must be in (0, 1] and endFraction in [0, 1]");
    if (!(opt_.minLength >= 0 && opt_.maxTurnDegrees > 0 && opt_.maxTurnDegrees < 90 && opt_.separation >= 0 &&
          opt_.segmentLength > 0 && opt_.anglesWithoutPrior >= 4 && opt_.anglesWithoutPrior <= 360 && opt_.priorKnee > 0 &&
          opt_.priorKnee <= 1 && opt_.blobSuppression >= 0 && opt_.blobSuppression <= 1 && opt_.noiseFactor >= 0 &&
          opt_.noiseFactor <= 1000))
      throw InvalidArgument("WrinkleDetector: minLength, maxTurnDegrees (0..90), separation, segmentLength, angles, priorKnee "
                            "(0..1], blobSuppression [0, 1] or noiseFactor [0, 1000] out of range");
  }

  /// The response M_f: best value per pixel and its angle, after the prior (if any).
  struct Response {
    Image<float> value;  ///< W x H, >= 0
    Image<float> angle;  ///< W x H, tangent angle in [0, pi)
    Image<float> scale;  ///< W x H, the filter sigma of the best response (pixels)
    float maximum = 0;
    /// Per scale, the noise level n_s = 1.4826 median |s^2 (I_xx + I_yy)| over the image (robust:
    /// wrinkles are few), at least 1e-4 of the image's range; `value` is in units of it.
    std::vector<double> noise;
  };

  /// The filter scales, smallest first.
  std::vector<double> scales() const {
    std::vector<double> out;
    for (int i = 0; i < opt_.scales; ++i) out.push_back(opt_.sigma * std::pow(opt_.scaleStep, i));
    return out;
  }

  /// The oriented filter response of `image` (W x H x 1, finite), times `prior` (W x H x A) when
  /// it is given (empty: no prior).
  Response response(ImageView<const float> image, const ParzenMap3D<float>* prior = nullptr) const {
    const std::size_t W = image.width(), H = image.height();
    if (W < 3 || H < 3 || image.channels() != 1)
      throw InvalidArgument("WrinkleDetector: the image must be one channel and at least 3 x 3, got " + std::to_string(W) + " x " +
                            std::to_string(H) + " x " + std::to_string(image.channels()));
    for (std::size_t y = 0; y < H; ++y)
      for (std::size_t x = 0; x < W; ++x)
        if (!std::isfinite(image(x, y)))
          throw InvalidArgument("WrinkleDetector: non-finite pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")");
    if (prior && (std::size_t(prior->width()) != W || std::size_t(prior->height()) != H))
      throw InvalidArgument("WrinkleDetector: the occurrence map is " + std::to_string(prior->width()) + " x " +
                            std::to_string(prior->height()) + ", the image " + std::to_string(W) + " x " + std::to_string(H));
    const int A = prior ? prior->angles() : opt_.anglesWithoutPrior;
    const std::size_t nA = static_cast<std::size_t>(A);
    std::vector<double> c2(nA), s2(nA), cs(nA);
    for (int l = 0; l < A; ++l) {
      const double phi = (l + 0.5) * kPi / A;
      c2[std::size_t(l)] = std::cos(phi) * std::cos(phi);
      s2[std::size_t(l)] = std::sin(phi) * std::sin(phi);
      cs[std::size_t(l)] = std::sin(phi) * std::cos(phi);
    }
    const double knee = prior ? std::max(double(prior->maximum()) * opt_.priorKnee, 1e-300) : 1.0;
    Response res{Image<float>(W, H, 1, 0.f), Image<float>(W, H, 1, 0.f), Image<float>(W, H, 1, float(opt_.sigma)), 0.f, {}};
    float lowest = image(0, 0), highest = lowest;
    for (std::size_t y = 0; y < H; ++y)
      for (std::size_t x = 0; x < W; ++x) lowest = std::min(lowest, image(x, y)), highest = std::max(highest, image(x, y));
    const double noiseFloor = std::max(1e-4 * double(highest - lowest), 1e-30);
    for (const double s : scales()) {
      // Gaussian derivative kernels as correlation weights: k1(j) = -g'(j), k2(j) = g''(j).
      const int r = int(std::ceil(4 * s));
      std::vector<double> k0(std::size_t(2 * r + 1)), k1(k0.size()), k2(k0.size());
      double sum = 0;
      for (int j = -r; j <= r; ++j) sum += std::exp(-0.5 * j * j / (s * s));
      for (int j = -r; j <= r; ++j) {
        const double g = std::exp(-0.5 * j * j / (s * s)) / sum;
        k0[std::size_t(j + r)] = g;
        k1[std::size_t(j + r)] = double(j) / (s * s) * g;
        k2[std::size_t(j + r)] = (double(j) * j / (s * s * s * s) - 1 / (s * s)) * g;
      }
      auto filter = [&](const std::vector<double>& kx, const std::vector<double>& ky) {
        Image<float> tmp(W, H, 1), out(W, H, 1);
        detail::blurRowsPass(image.data(), image.stride(), tmp.data(), tmp.stride(), W, H, 1, kx, BlurBorder::Reflect);
        detail::blurColumnsPass(tmp.data(), tmp.stride(), out.data(), out.stride(), W, H, 1, ky, BlurBorder::Reflect);
        return out;
      };
      const Image<float> Ixx = filter(k2, k0), Iyy = filter(k0, k2), Ixy = filter(k1, k1);
      std::vector<float> lap(W * H);
      for (std::size_t y = 0; y < H; ++y)
        for (std::size_t x = 0; x < W; ++x) lap[y * W + x] = std::abs(Ixx(x, y) + Iyy(x, y));
      std::nth_element(lap.begin(), lap.begin() + std::ptrdiff_t(lap.size() / 2), lap.end());
      const double noise = std::max(1.4826 * s * s * double(lap[lap.size() / 2]), noiseFloor);
      res.noise.push_back(noise);
      const double gain = s * s / noise;
      parallel_for<std::size_t>(0, H, [&](std::size_t y) {
        for (std::size_t x = 0; x < W; ++x) {
          double best = res.value(x, y);
          int bl = -1;
          for (int l = 0; l < A; ++l) {
            // second derivative across a line of tangent angle phi (normal (-sin, cos)); the one
            // along it (the trace minus this) is about 0 on a line and as large on a dark blob
            const double across = s2[std::size_t(l)] * Ixx(x, y) - 2 * cs[std::size_t(l)] * Ixy(x, y) + c2[std::size_t(l)] * Iyy(x, y);
            const double along = Ixx(x, y) + Iyy(x, y) - across;
            double v = gain * (across - opt_.blobSuppression * std::max(0.0, along));
            if (!(v > 0)) continue;
            if (prior) v *= std::min(1.0, double((*prior)(int(x), int(y), l)) / knee);
            if (v > best) best = v, bl = l;
          }
          if (bl < 0) continue;
          res.value(x, y) = float(best);
          res.angle(x, y) = float((bl + 0.5) * kPi / A);
          res.scale(x, y) = float(s);
        }
      }, std::size_t(8));
    }
    for (float v : res.value.pixels()) res.maximum = std::max(res.maximum, v);
    return res;
  }

  /// Detected curves, strongest first.
  std::vector<DetectedWrinkle> detect(ImageView<const float> image, const ParzenMap3D<float>* prior = nullptr) const {
    return detect(response(image, prior));
  }

  /// The response a ridge pixel must reach: max(threshold x maximum, noiseFactor) (in noise units).
  float ridgeThreshold(const Response& R) const { return std::max(float(opt_.threshold) * R.maximum, float(opt_.noiseFactor)); }

  /// Detected curves from a response computed before (e.g. also drawn into a picture).
  std::vector<DetectedWrinkle> detect(const Response& R) const {
    std::vector<DetectedWrinkle> out;
    if (!(R.maximum > 0)) return out;
    const std::size_t W = R.value.width(), H = R.value.height();
    const float hi = ridgeThreshold(R), lo = float(opt_.continueFraction) * hi;
    if (!(R.maximum >= hi)) return out;
    auto at = [&](double x, double y) -> double {  // bilinear response at a continuous point (pixel units)
      const double fx = std::clamp(x - 0.5, 0.0, double(W - 1)), fy = std::clamp(y - 0.5, 0.0, double(H - 1));
      const std::size_t x0 = std::min(std::size_t(fx), W - 1), y0 = std::min(std::size_t(fy), H - 1);
      const std::size_t x1 = std::min(x0 + 1, W - 1), y1 = std::min(y0 + 1, H - 1);
      const double tx = fx - double(x0), ty = fy - double(y0);
      return (1 - ty) * ((1 - tx) * R.value(x0, y0) + tx * R.value(x1, y0)) + ty * ((1 - tx) * R.value(x0, y1) + tx * R.value(x1, y1));
    };
    // ridge pixels: above the threshold and a maximum across their line
    std::vector<std::pair<float, std::size_t>> seeds;
    for (std::size_t y = 0; y < H; ++y)
      for (std::size_t x = 0; x < W; ++x) {
        const float v = R.value(x, y);
        if (v < hi) continue;
        const double a = R.angle(x, y), nx = -std::sin(a), ny = std::cos(a);
        const double px = x + 0.5, py = y + 0.5;
        if (v >= at(px + nx, py + ny) && v >= at(px - nx, py - ny)) seeds.emplace_back(v, y * W + x);
      }
    std::sort(seeds.begin(), seeds.end(), [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
    Image<std::uint8_t> used(W, H, 1, 0);
    auto markUsed = [&](const Eigen::Vector2d& p, int sep) {
      const int cx = int(std::floor(p.x())), cy = int(std::floor(p.y()));
      for (int dy = -sep; dy <= sep; ++dy)
        for (int dx = -sep; dx <= sep; ++dx) {
          const int xx = cx + dx, yy = cy + dy;
          if (xx < 0 || yy < 0 || xx >= int(W) || yy >= int(H) || dx * dx + dy * dy > sep * sep) continue;
          used(std::size_t(xx), std::size_t(yy)) = 1;
        }
    };
    const double maxTurn = opt_.maxTurnDegrees * kPi / 180;
    for (const auto& sd : seeds) {
      const std::size_t sx = sd.second % W, sy = sd.second / W;
      if (used(sx, sy)) continue;
      const Eigen::Vector2d start(sx + 0.5, sy + 0.5);
      // trace both ways along the local angle, re-centring on the ridge across the line
      std::vector<Eigen::Vector2d> halves[2];
      std::vector<double> values[2];  // the response at each traced point
      double total = 0;
      std::size_t count = 0;
      for (int side = 0; side < 2; ++side) {
        Eigen::Vector2d p = start;
        const double a0 = R.angle(sx, sy);
        Eigen::Vector2d dir(std::cos(a0), std::sin(a0));
        if (side) dir = -dir;
        for (int step = 0; step < int(4 * (W + H)); ++step) {
          Eigen::Vector2d q = p + dir;
          if (q.x() < 0 || q.y() < 0 || q.x() >= double(W) || q.y() >= double(H)) break;
          const std::size_t qx = std::size_t(q.x()), qy = std::size_t(q.y());
          double a = R.angle(qx, qy);
          Eigen::Vector2d d(std::cos(a), std::sin(a));
          if (d.dot(dir) < 0) d = -d;
          if (std::acos(std::clamp(d.dot(dir), -1.0, 1.0)) > maxTurn) break;
          const Eigen::Vector2d n(-d.y(), d.x());
          double bestV = at(q.x(), q.y()), bestO = 0;
          for (double o : {-1.0, -0.5, 0.5, 1.0}) {
            const double v = at(q.x() + o * n.x(), q.y() + o * n.y());
            if (v > bestV) bestV = v, bestO = o;
          }
          if (bestV < lo) break;
          q += bestO * n;
          if (used(std::min(std::size_t(q.x()), W - 1), std::min(std::size_t(q.y()), H - 1))) break;
          halves[side].push_back(q);
          values[side].push_back(bestV);
          total += bestV, ++count;
          dir = d;  // the local line direction: the re-centring offsets across it are not a turn
          p = q;
        }
      }
      // A line ends where its response falls to half its level (a blurred end's response is half
      // the interior's at the end point): trim both ends below endFraction x the median response.
      {
        std::vector<double> all(values[0]);
        all.insert(all.end(), values[1].begin(), values[1].end());
        all.push_back(R.value(sx, sy));
        std::nth_element(all.begin(), all.begin() + std::ptrdiff_t(all.size() / 2), all.end());
        const double endLevel = opt_.endFraction * all[all.size() / 2];
        for (int side = 0; side < 2; ++side)
          while (!values[side].empty() && values[side].back() < endLevel) {
            total -= values[side].back(), --count;
            values[side].pop_back(), halves[side].pop_back();
          }
      }
      std::vector<Eigen::Vector2d> pts(halves[1].rbegin(), halves[1].rend());
      pts.push_back(start);
      pts.insert(pts.end(), halves[0].begin(), halves[0].end());
      double len = 0;
      for (std::size_t k = 1; k < pts.size(); ++k) len += (pts[k] - pts[k - 1]).norm();
      // a wide valley's response is wide: keep new curves off it by its scale as well
      const int sep = int(std::ceil(std::max(opt_.separation, double(R.scale(sx, sy)))));
      for (const auto& p : pts) markUsed(p, sep);
      if (len < std::max(opt_.minLength, 2.0)) continue;
      DetectedWrinkle w{BezierBand<double>::fitPolyline(BezierBand<double>::Points(pts.begin(), pts.end()),
                                                        std::max(1, int(std::lround(len / opt_.segmentLength)))),
                        pts, (total + R.value(sx, sy)) / double(count + 1) / double(R.maximum)};
      out.push_back(std::move(w));
    }
    return out;
  }

private:
  WrinkleDetectorOptions opt_;
};

}  // namespace morphage
