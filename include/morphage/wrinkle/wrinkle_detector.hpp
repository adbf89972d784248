/// \file wrinkle_detector.hpp
/// Wrinkle detection in a texture (thesis 5.8): steerable second-derivative-of-Gaussian filters
/// (the three-filter basis of Freeman and Adelson, G_xx, G_xy, G_yy) give, for every pixel and
/// every angle bin phi_l of the occurrence map, the response of a dark line with tangent angle
/// phi_l: the second derivative across it, R(phi) = s^2 (sin^2 phi I_xx - 2 sin phi cos phi I_xy +
/// cos^2 phi I_yy), kept where positive (a valley). Multiplied by the wrinkle occurrence prior at
/// the same orientation, M_f(x, phi) = R(x, phi) M_p(x, phi) (eq. 5.17; the prior saturated at
/// `priorKnee` of its maximum, see the options), it favours the lines where wrinkles occur over
/// other edges (eyes, hair). The best angle per pixel, non-maximum
/// suppression across the line, and a threshold relative to the strongest response give ridge
/// pixels; curves are traced from the strongest ones along their angle (as the sampler traces,
/// but starting at the maximum response) while the response stays above a lower threshold, and
/// fitted with cubic Bezier splines. Conventions: pixel (x, y) centred at (x + 0.5, y + 0.5), y
/// down, angles atan2(dy, dx) folded into [0, pi), as in the labeled curves and ParzenMap3D.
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
  double sigma = 1.5;          ///< scale of the Gaussian derivative filters, pixels (about the valley's sigma)
  double threshold = 0.2;      ///< ridge pixels: response >= threshold x the strongest response
  double continueFraction = 0.5;  ///< tracing continues while the response >= this x threshold x strongest
  double minLength = 12;       ///< shorter traced curves are dropped (pixels)
  double maxTurnDegrees = 25;  ///< largest angle change between tracing steps
  double separation = 3;       ///< pixels within this distance of a traced curve start no new curve
  int anglesWithoutPrior = 36; ///< angle bins when no occurrence map is given
  double segmentLength = 40;   ///< one cubic segment per this many pixels of a fitted curve
  /// The prior enters as min(1, M_p / (priorKnee max M_p)): where wrinkles are at all likely it
  /// counts fully, so wrinkles of sparsely sampled regions are not lost to the global threshold;
  /// where they never occur it is near 0. 1 gives the plain product of eq. 5.17 (up to scale).
  double priorKnee = 0.05;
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
    if (!(opt_.threshold > 0 && opt_.threshold < 1)) throw InvalidArgument("WrinkleDetector: threshold must be in (0, 1)");
    if (!(opt_.continueFraction > 0 && opt_.continueFraction <= 1))
      throw InvalidArgument("WrinkleDetector: continueFraction must be in (0, 1]");
    if (!(opt_.minLength >= 0 && opt_.maxTurnDegrees > 0 && opt_.maxTurnDegrees < 90 && opt_.separation >= 0 &&
          opt_.segmentLength > 0 && opt_.anglesWithoutPrior >= 4 && opt_.anglesWithoutPrior <= 360 && opt_.priorKnee > 0 &&
          opt_.priorKnee <= 1))
      throw InvalidArgument("WrinkleDetector: minLength, maxTurnDegrees (0..90), separation, segmentLength, angles or priorKnee "
                            "(0..1] out of range");
  }

  /// The response M_f: best value per pixel and its angle, after the prior (if any).
  struct Response {
    Image<float> value;  ///< W x H, >= 0
    Image<float> angle;  ///< W x H, tangent angle in [0, pi)
    float maximum = 0;
  };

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
    // Gaussian derivative kernels as correlation weights: k1(j) = -g'(j), k2(j) = g''(j).
    const double s = opt_.sigma;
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
    Response res{Image<float>(W, H, 1, 0.f), Image<float>(W, H, 1, 0.f), 0.f};
    parallel_for<std::size_t>(0, H, [&](std::size_t y) {
      for (std::size_t x = 0; x < W; ++x) {
        double best = 0;
        int bl = 0;
        for (int l = 0; l < A; ++l) {
          // second derivative across a line of tangent angle phi (normal (-sin, cos))
          double v = s * s * (s2[std::size_t(l)] * Ixx(x, y) - 2 * cs[std::size_t(l)] * Ixy(x, y) + c2[std::size_t(l)] * Iyy(x, y));
          if (!(v > 0)) continue;
          if (prior) v *= std::min(1.0, double((*prior)(int(x), int(y), l)) / knee);
          if (v > best) best = v, bl = l;
        }
        res.value(x, y) = float(best);
        res.angle(x, y) = float((bl + 0.5) * kPi / A);
      }
    }, std::size_t(8));
    for (float v : res.value.pixels()) res.maximum = std::max(res.maximum, v);
    return res;
  }

  /// Detected curves, strongest first.
  std::vector<DetectedWrinkle> detect(ImageView<const float> image, const ParzenMap3D<float>* prior = nullptr) const {
    return detect(response(image, prior));
  }

  /// Detected curves from a response computed before (e.g. also drawn into a picture).
  std::vector<DetectedWrinkle> detect(const Response& R) const {
    std::vector<DetectedWrinkle> out;
    if (!(R.maximum > 0)) return out;
    const std::size_t W = R.value.width(), H = R.value.height();
    const float hi = float(opt_.threshold) * R.maximum, lo = float(opt_.continueFraction) * hi;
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
    const int sep = int(std::ceil(opt_.separation));
    auto markUsed = [&](const Eigen::Vector2d& p) {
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
          total += bestV, ++count;
          dir = d;  // the local line direction: the re-centring offsets across it are not a turn
          p = q;
        }
      }
      std::vector<Eigen::Vector2d> pts(halves[1].rbegin(), halves[1].rend());
      pts.push_back(start);
      pts.insert(pts.end(), halves[0].begin(), halves[0].end());
      double len = 0;
      for (std::size_t k = 1; k < pts.size(); ++k) len += (pts[k] - pts[k - 1]).norm();
      for (const auto& p : pts) markUsed(p);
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
