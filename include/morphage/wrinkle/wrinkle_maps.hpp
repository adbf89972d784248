/// \file wrinkle_maps.hpp
/// The distance map and the length map (thesis 5.2.4): per texture pixel, the expected distance
/// between neighbouring wrinkles and the expected wrinkle length, both by multilevel B-spline
/// approximation of values measured on labeled curves; the length's linear age trend is removed
/// before the fit and added back at synthesis (eq. 5.7, Figure 5.8).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/wrinkle/bspline_scattered_approx.hpp"
#include "morphage/wrinkle/labeled_curves.hpp"

namespace morphage {

/// Distance map M_d and length map M_l on a W x H texture, stored [i][j] (u index slowest,
/// cell (i, j) at pixel centre (i + 0.5, j + 0.5)), plus the length trend
/// l(a) = lengthIntercept + lengthSlope * a and a region label map (the region of the nearest
/// labeled sample point, index into `regionNames`, for naming sampled wrinkles).
///
/// `length` holds the de-trended length map plus the trend at `referenceAge` (the mean age of
/// the labeled wrinkles), i.e. the expected length in pixels at that age; `lengthAt(u, v, a)`
/// adds lengthSlope * (a - referenceAge).
class WrinkleMaps {
public:
  /// Training options.
  struct Options {
    int pointsPerCurve = 50;            ///< equidistant points per spline (the p_i of 5.2.4)
    double distanceThreshold = -1;      ///< drop distances above this (pixels); < 0: 0.15 max(W, H)
    int levels = -1;                    ///< B-spline levels; < 0: finest span ~16 pixels
    double minDistance = 2;             ///< clamp of the distance map from below (pixels)
    double minLength = 4;               ///< clamp of the length map from below (pixels)
  };

  /// What training measured.
  struct Report {
    std::size_t distancePoints = 0, lengthPoints = 0, droppedDistances = 0;
    double distanceRms = 0, lengthRms = 0;  ///< B-spline fit residuals at the points (pixels)
  };

  int width = 0, height = 0;
  std::vector<float> distance;  ///< W*H, [i][j]
  std::vector<float> length;    ///< W*H, [i][j], at referenceAge
  double lengthIntercept = 0, lengthSlope = 0, referenceAge = 0;
  std::vector<std::string> regionNames;
  std::vector<std::uint8_t> region;  ///< W*H, [i][j], index into regionNames (255: none)

  /// Builds both maps from labeled faces.
  static WrinkleMaps train(const LabeledCurveSet& set) { return train(set, Options()); }
  static WrinkleMaps train(const LabeledCurveSet& set, const Options& opt, Report* report = nullptr,
                           const ProgressCallback& progress = {}) {
    set.validate();
    if (opt.pointsPerCurve < 2) throw InvalidArgument("WrinkleMaps::train: pointsPerCurve must be >= 2");
    WrinkleMaps m;
    m.width = set.width;
    m.height = set.height;
    const int W = set.width, H = set.height;
    const double thr = opt.distanceThreshold >= 0 ? opt.distanceThreshold : 0.15 * std::max(W, H);
    int levels = opt.levels;
    if (levels < 0) levels = std::max(1, int(std::lround(std::log2(std::max(1.0, std::min(W, H) / 16.0)))) + 1);
    const int n = opt.pointsPerCurve;

    // Resample every wrinkle once.
    struct Curve {
      std::size_t face;
      double age, len;
      std::vector<Eigen::Vector2d> pts;
      Eigen::Vector2d lo, hi;
      int region;
    };
    std::vector<Curve> curves;
    std::vector<std::size_t> faceStart;
    for (std::size_t f = 0; f < set.faces.size(); ++f) {
      faceStart.push_back(curves.size());
      for (const auto& w : set.faces[f].wrinkles) {
        Curve c;
        c.face = f;
        c.age = set.faces[f].age;
        const auto pts = w.curve().resample(n);
        c.pts.assign(pts.begin(), pts.end());
        c.len = 0;
        for (int i = 1; i < n; ++i) c.len += (c.pts[std::size_t(i)] - c.pts[std::size_t(i - 1)]).norm();  // eq. 5.7
        c.lo = c.hi = c.pts[0];
        for (const auto& p : c.pts) {
          c.lo = c.lo.cwiseMin(p);
          c.hi = c.hi.cwiseMax(p);
        }
        auto it = std::find(m.regionNames.begin(), m.regionNames.end(), w.region);
        if (it == m.regionNames.end()) {
          if (m.regionNames.size() < 255) m.regionNames.push_back(w.region);
          it = m.regionNames.end() - 1;
        }
        c.region = int(it - m.regionNames.begin());
        curves.push_back(std::move(c));
      }
    }
    faceStart.push_back(curves.size());
    reportProgress(progress, "distances", 0, 3);

    // Distance of every point to the closest point of the other splines of the same face.
    std::vector<std::vector<double>> dist(curves.size());
    parallel_for(std::size_t(0), curves.size(), [&](std::size_t ci) {
      const Curve& c = curves[ci];
      const std::size_t f0 = faceStart[c.face], f1 = faceStart[c.face + 1];
      dist[ci].assign(c.pts.size(), std::numeric_limits<double>::infinity());
      for (std::size_t pi = 0; pi < c.pts.size(); ++pi) {
        const Eigen::Vector2d p = c.pts[pi];
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t o = f0; o < f1; ++o) {
          if (o == ci) continue;
          const Curve& d = curves[o];
          const double bx = std::max({0.0, d.lo.x() - p.x(), p.x() - d.hi.x()});
          const double by = std::max({0.0, d.lo.y() - p.y(), p.y() - d.hi.y()});
          if (bx * bx + by * by >= best * best) continue;
          for (std::size_t k = 0; k + 1 < d.pts.size(); ++k)
            best = std::min(best, segmentDistance(p, d.pts[k], d.pts[k + 1]));
        }
        dist[ci][pi] = best;
      }
    });

    Report rep;
    std::vector<Eigen::Vector2d> dp;
    std::vector<double> dv;
    for (std::size_t ci = 0; ci < curves.size(); ++ci)
      for (std::size_t pi = 0; pi < curves[ci].pts.size(); ++pi) {
        const double d = dist[ci][pi];
        if (!std::isfinite(d)) continue;
        if (d > thr) {
          ++rep.droppedDistances;
          continue;
        }
        dp.push_back(clampTo(curves[ci].pts[pi], W, H));
        dv.push_back(d);
      }
    rep.distancePoints = dp.size();
    reportProgress(progress, "distance map", 1, 3);
    m.distance = fitMap(dp, dv, W, H, levels, thr > 0 ? 0.5 * thr : 10.0, &rep.distanceRms);
    for (float& x : m.distance) x = float(std::max(double(x), opt.minDistance));

    // Length trend: linear regression of length on age over all wrinkles.
    double sa = 0, sl = 0, saa = 0, sal = 0;
    for (const Curve& c : curves) {
      sa += c.age;
      sl += c.len;
      saa += c.age * c.age;
      sal += c.age * c.len;
    }
    const double nc = double(curves.size());
    if (nc > 0) {
      const double ma = sa / nc, ml = sl / nc, var = saa / nc - ma * ma;
      m.lengthSlope = var > 1e-12 ? (sal / nc - ma * ml) / var : 0.0;
      m.lengthIntercept = ml - m.lengthSlope * ma;
      m.referenceAge = ma;
    }
    std::vector<Eigen::Vector2d> lp;
    std::vector<double> lv;
    for (const Curve& c : curves) {
      const double detrended = c.len - m.lengthSlope * (c.age - m.referenceAge);
      for (const auto& p : c.pts) {
        lp.push_back(clampTo(p, W, H));
        lv.push_back(detrended);
      }
    }
    rep.lengthPoints = lp.size();
    reportProgress(progress, "length map", 2, 3);
    const double fallbackLen = nc > 0 ? m.lengthIntercept + m.lengthSlope * m.referenceAge : 0.1 * std::max(W, H);
    m.length = fitMap(lp, lv, W, H, levels, fallbackLen, &rep.lengthRms);
    for (float& x : m.length) x = float(std::max(double(x), opt.minLength));

    // Region labels: the region of the nearest labeled point, by propagating nearest seeds in
    // two raster passes (8-neighbour, approximate Voronoi; only used to name sampled wrinkles).
    m.region.assign(std::size_t(W) * std::size_t(H), 255);
    if (!curves.empty()) {
      const std::size_t N = std::size_t(W) * std::size_t(H);
      std::vector<Eigen::Vector2d> seed(N, Eigen::Vector2d(1e30, 1e30));
      auto d2 = [&](std::size_t k, int i, int j) { return (seed[k] - Eigen::Vector2d(i + 0.5, j + 0.5)).squaredNorm(); };
      for (const Curve& c : curves)
        for (const auto& p : c.pts) {
          const int i = std::clamp(int(p.x()), 0, W - 1), j = std::clamp(int(p.y()), 0, H - 1);
          const std::size_t k = std::size_t(i) * std::size_t(H) + std::size_t(j);
          const Eigen::Vector2d old = seed[k];
          if ((p - Eigen::Vector2d(i + 0.5, j + 0.5)).squaredNorm() < (old - Eigen::Vector2d(i + 0.5, j + 0.5)).squaredNorm()) {
            seed[k] = p;
            m.region[k] = std::uint8_t(c.region);
          }
        }
      auto relax = [&](int i, int j, int di, int dj) {
        const int a = i + di, b = j + dj;
        if (a < 0 || b < 0 || a >= W || b >= H) return;
        const std::size_t k = std::size_t(i) * std::size_t(H) + std::size_t(j), o = std::size_t(a) * std::size_t(H) + std::size_t(b);
        if (m.region[o] == 255) return;
        const Eigen::Vector2d q(i + 0.5, j + 0.5);
        if (m.region[k] == 255 || (seed[o] - q).squaredNorm() < d2(k, i, j)) {
          seed[k] = seed[o];
          m.region[k] = m.region[o];
        }
      };
      for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
          relax(i, j, -1, 0);
          relax(i, j, 0, -1);
          relax(i, j, -1, -1);
          relax(i, j, 1, -1);
        }
      for (int j = H - 1; j >= 0; --j)
        for (int i = W - 1; i >= 0; --i) {
          relax(i, j, 1, 0);
          relax(i, j, 0, 1);
          relax(i, j, 1, 1);
          relax(i, j, -1, 1);
        }
    }
    reportProgress(progress, "maps", 3, 3);
    if (report) *report = rep;
    return m;
  }

  /// Bilinear M_d at (u, v) pixels (clamped to the cell centres).
  double distanceAt(double u, double v) const { return bilinear(distance, u, v); }
  /// M_l at (u, v) for a person of `age` years: map plus lengthSlope * (age - referenceAge).
  double lengthAt(double u, double v, double age) const {
    return std::max(1.0, bilinear(length, u, v) + lengthSlope * (age - referenceAge));
  }
  /// Region name at (u, v), or "" when unknown.
  std::string regionAt(double u, double v) const {
    if (region.empty()) return "";
    const int i = std::clamp(int(std::floor(u)), 0, width - 1), j = std::clamp(int(std::floor(v)), 0, height - 1);
    const std::uint8_t r = region[std::size_t(i) * std::size_t(height) + std::size_t(j)];
    return r < regionNames.size() ? regionNames[r] : std::string();
  }

  /// Throws InvalidArgument when the arrays do not match the size or hold non-finite values.
  void validate() const {
    const std::size_t n = std::size_t(width) * std::size_t(height);
    if (width < 1 || height < 1) throw InvalidArgument("WrinkleMaps: size must be positive");
    if (distance.size() != n || length.size() != n)
      throw InvalidArgument("WrinkleMaps: distance/length maps have " + std::to_string(distance.size()) + "/" +
                            std::to_string(length.size()) + " values, expected " + std::to_string(n));
    if (!region.empty() && region.size() != n)
      throw InvalidArgument("WrinkleMaps: region map has " + std::to_string(region.size()) + " values, expected " +
                            std::to_string(n));
    morphage::requireFinite(distance.data(), n, "WrinkleMaps distance");
    morphage::requireFinite(length.data(), n, "WrinkleMaps length");
  }

  /// Distance from p to the segment [a, b].
  static double segmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const Eigen::Vector2d ab = b - a;
    const double l2 = ab.squaredNorm();
    const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
    return (a + t * ab - p).norm();
  }

private:
  double bilinear(const std::vector<float>& m, double u, double v) const {
    const double x = std::clamp(u - 0.5, 0.0, double(width - 1)), y = std::clamp(v - 0.5, 0.0, double(height - 1));
    const int i0 = std::min(int(x), width - 1), j0 = std::min(int(y), height - 1);
    const int i1 = std::min(i0 + 1, width - 1), j1 = std::min(j0 + 1, height - 1);
    const double fx = x - i0, fy = y - j0;
    auto at = [&](int i, int j) { return double(m[std::size_t(i) * std::size_t(height) + std::size_t(j)]); };
    return (at(i0, j0) * (1 - fy) + at(i0, j1) * fy) * (1 - fx) + (at(i1, j0) * (1 - fy) + at(i1, j1) * fy) * fx;
  }

  static Eigen::Vector2d clampTo(const Eigen::Vector2d& p, int W, int H) {
    return Eigen::Vector2d(std::clamp(p.x(), 0.0, double(W)), std::clamp(p.y(), 0.0, double(H)));
  }

  // B-spline approximation on [0, W] x [0, H] evaluated at the pixel centres, [i][j].
  static std::vector<float> fitMap(const std::vector<Eigen::Vector2d>& pts, const std::vector<double>& vals, int W,
                                   int H, int levels, double fallback, double* rms) {
    std::vector<float> out(std::size_t(W) * std::size_t(H), float(fallback));
    if (pts.empty()) {
      *rms = 0;
      return out;
    }
    const int mn = std::min(W, H);
    const std::array<int, 2> spans0 = {std::max(1, int(std::lround(double(W) / mn))), std::max(1, int(std::lround(double(H) / mn)))};
    BSplineScatteredApprox<2, 1, double> bs({0.0, 0.0}, {double(W), double(H)}, spans0, levels);
    Eigen::MatrixXd P(Eigen::Index(pts.size()), 2), V(Eigen::Index(pts.size()), 1);
    for (std::size_t k = 0; k < pts.size(); ++k) {
      P.row(Eigen::Index(k)) = pts[k].transpose();
      V(Eigen::Index(k), 0) = vals[k];
    }
    const auto rep = bs.fit(P, V);
    *rms = rep.rmsPerLevel.empty() ? 0 : rep.rmsPerLevel.back();
    const std::vector<double> g = bs.evaluateGrid({W, H}, {0.5, 0.5}, {1.0, 1.0});
    for (std::size_t k = 0; k < out.size(); ++k) out[k] = float(g[k]);
    return out;
  }
};

}  // namespace morphage
