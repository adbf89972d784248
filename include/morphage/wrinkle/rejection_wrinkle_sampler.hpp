/// \file rejection_wrinkle_sampler.hpp
/// Sampling wrinkle constellations (thesis 5.4, Algorithm 3, 5.4.1): rejection sampling of
/// (u, v, phi) against the occurrence map, tracing in both directions, acceptance by the
/// length map, deletion of probability around accepted wrinkles with widths from the distance
/// map, the count from the count model, and ordering by mean probability (eq. 5.11).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/random.hpp"
#include "morphage/wrinkle/bezier_band.hpp"
#include "morphage/wrinkle/count_model.hpp"
#include "morphage/wrinkle/labeled_curves.hpp"
#include "morphage/wrinkle/parzen_map3d.hpp"
#include "morphage/wrinkle/wrinkle_maps.hpp"

namespace morphage {

/// Algorithm 3 on a learned occurrence map, distance/length maps and count model.
///
/// One attempt: draw x = (u, v, phi) uniformly and t uniformly in [0, max M_p); keep x when
/// M_p(x) > t (so x follows M_p). Trace from x in both directions: at each step take the angle
/// of largest M_p within +-maxTurn of the current heading, advance `stepLength` pixels, stop
/// when M_p falls below t, at the texture border, or when the curve is longer than the length
/// map allows. The traced polyline is accepted when |length - M_l(x, age)| <= lengthTolerance
/// M_l(x, age), its fitted C1 spline stays in the texture and keeps clear of all accepted
/// wrinkles. Then the probability along it is deleted: at points spaced 0.5 sigma apart a
/// kernel with sigma_s = deletionScale * M_d(p) and the map's sigma_phi is subtracted, scaled so
/// that the map drops to about zero on the curve.
///
/// Separation ("occupied area"): each wrinkle occupies the points within separation * M_d(p) / 2
/// of its curve points p (the green areas of thesis Figure 5.10); occupied areas of two accepted
/// wrinkles never overlap: for points p on one and q on the other,
/// |p - q| >= separation * (M_d(p) + M_d(q)) / 2. This is checked exactly on the fitted splines
/// (points at most 1 pixel apart, plus a 1 pixel margin).
///
/// The run stops when the requested count is reached or after maxAttempts draws (reported).
/// When 20,000 draws in a row bring no acceptance the length tolerance widens by 25 % of its
/// value, up to twice (crowded faces would otherwise stall below the drawn count).
/// Results are ordered by mean probability on the unmodified map (eq. 5.11), so the first k
/// wrinkles are the k most probable: an age progression shows a growing, stable subset.
/// The same seed gives the same result on every platform and thread count.
class RejectionWrinkleSampler {
public:
  struct Options {
    double stepLength = 2.0;        ///< tracing step (pixels)
    double maxTurn = 0.12;          ///< maximal direction change per step (radians)
    int turnSamples = 3;            ///< candidate angles on each side of the heading
    double lengthTolerance = 0.35;  ///< relative length tolerance for acceptance
    double separation = 1.0;        ///< occupied radius = separation * M_d / 2
    double deletionScale = 1.0;     ///< deletion kernel width = deletionScale * M_d
    double segmentLength = 40.0;    ///< pixels per fitted cubic segment
    long maxAttempts = 4000000;     ///< bound on seed draws per run
    double minLength = 6.0;         ///< shortest accepted wrinkle (pixels)
  };

  /// What a run did.
  struct Report {
    int requested = 0, accepted = 0, userWrinkles = 0;
    long attempts = 0;           ///< seed draws
    long seeds = 0;              ///< draws with M_p(x) > t (traced)
    long rejectedLength = 0, rejectedBorder = 0, rejectedOverlap = 0;
    bool reachedCount = false;
    double maxToleranceUsed = 0;  ///< widest relative length tolerance applied
  };

  /// One sampled (or included user) wrinkle.
  struct Wrinkle {
    BezierBand<double> curve;
    double probability = 0;  ///< eq. 5.11 on the unmodified map
    std::string region;
    bool user = false;
  };

  struct Result {
    std::vector<Wrinkle> wrinkles;  ///< ordered by probability, most probable first
    Report report;
  };

  RejectionWrinkleSampler(const ParzenMap3D<float>& occurrence, const WrinkleMaps& maps, const WrinkleCountModel& count)
      : RejectionWrinkleSampler(occurrence, maps, count, Options()) {}
  RejectionWrinkleSampler(const ParzenMap3D<float>& occurrence, const WrinkleMaps& maps,
                          const WrinkleCountModel& count, const Options& opt)
      : map_(occurrence), maps_(maps), count_(count), opt_(opt) {
    maps_.validate();
    if (occurrence.width() != maps.width || occurrence.height() != maps.height)
      throw InvalidArgument("RejectionWrinkleSampler: occurrence map is " + std::to_string(occurrence.width()) + "x" +
                            std::to_string(occurrence.height()) + " but distance/length maps are " +
                            std::to_string(maps.width) + "x" + std::to_string(maps.height));
    auto check = [](bool ok, const char* name, double value, const char* expected) {
      if (!ok || !std::isfinite(value))
        throw InvalidArgument(std::string("RejectionWrinkleSampler: option ") + name + " is " + std::to_string(value) +
                              ", expected " + expected);
    };
    check(opt.stepLength > 0, "stepLength", opt.stepLength, "> 0 pixels");
    check(opt.maxTurn >= 0, "maxTurn", opt.maxTurn, ">= 0 radians");
    check(opt.turnSamples >= 0, "turnSamples", opt.turnSamples, ">= 0");
    check(opt.lengthTolerance > 0, "lengthTolerance", opt.lengthTolerance, "> 0");
    check(opt.separation >= 0, "separation (--separation)", opt.separation, ">= 0");
    check(opt.deletionScale > 0, "deletionScale", opt.deletionScale, "> 0");
    check(opt.segmentLength > 0, "segmentLength", opt.segmentLength, "> 0 pixels");
    check(opt.maxAttempts >= 1, "maxAttempts (--max-attempts)", double(opt.maxAttempts), ">= 1");
    check(opt.minLength >= 0, "minLength", opt.minLength, ">= 0 pixels");
    maxP_ = double(map_.maximum());
  }

  const Options& options() const noexcept { return opt_; }

  /// A constellation for `age`: the count drawn from the count model (seeded), user wrinkles
  /// (labeled or detected, texture pixels) included first and counted.
  Result sample(double age, std::uint64_t seed, const std::vector<BezierBand<double>>& user = {}) const {
    Random rng(seed);
    const int n = count_.draw(age, rng);
    return run(std::max<int>(n, int(user.size())), age, rng, user);
  }

  /// Exactly `count` wrinkles (or as many as maxAttempts allows) for `age`.
  Result sampleCount(int count, double age, std::uint64_t seed, const std::vector<BezierBand<double>>& user = {}) const {
    if (count < 0) throw InvalidArgument("RejectionWrinkleSampler::sampleCount: count must be >= 0");
    Random rng(seed);
    return run(std::max<int>(count, int(user.size())), age, rng, user);
  }

  /// Successive occurrence (5.4.1): one constellation for the oldest age, and for each age
  /// the number of its most probable wrinkles to show, round(m(age)) (at most all of them).
  Result sampleProgression(const std::vector<double>& ages, std::uint64_t seed, std::vector<int>& shown) const {
    if (ages.empty()) throw InvalidArgument("RejectionWrinkleSampler::sampleProgression: no ages");
    const double maxAge = *std::max_element(ages.begin(), ages.end());
    Result r = sample(maxAge, seed);
    shown.clear();
    for (double a : ages)
      shown.push_back(std::min(int(r.wrinkles.size()), int(std::lround(count_.mean(a)))));
    return r;
  }

  /// Wrinkles of one face at several ages (successive occurrence, 5.4.1).
  struct Progression {
    Result oldest;                                     ///< the constellation at the oldest age, most probable first
    std::vector<double> ages;                          ///< as given
    std::vector<int> counts;                           ///< per age: the first counts[i] wrinkles of `oldest` are present
    std::vector<std::vector<BezierBand<double>>> curves;  ///< per age: those wrinkles, shortened to the age's length
  };

  /// Nested constellations for `ages` (any order, each in [0, 150]): one constellation is sampled
  /// for the oldest age and ordered by probability (eq. 5.11); the count at every age is
  /// round(m(a) + s(a) z) with one z ~ N(0, 1) per face, clamped to [0, oldest], made
  /// non-decreasing in the age, so a wrinkle present at an age is present at every later one and
  /// each age's mean count over faces is the count model's m(a). Each present wrinkle is cut to
  /// the middle l(a) / l(a_max) of its length (length model, ratio clamped to [0.25, 1]).
  Progression sampleNested(const std::vector<double>& ages, std::uint64_t seed) const {
    Random rng(seed);
    const double z = rng.normal();
    return nested(ages, rng, z);
  }

  /// The same with the face's count quantile z given (count round(m(a) + s(a) z)); the
  /// constellation is drawn from `seed`.
  Progression sampleNested(const std::vector<double>& ages, std::uint64_t seed, double z) const {
    if (!std::isfinite(z)) throw InvalidArgument("RejectionWrinkleSampler::sampleNested: z is not finite");
    Random rng(seed);
    return nested(ages, rng, z);
  }

 private:
  Progression nested(const std::vector<double>& ages, Random& rng, double z) const {
    if (ages.empty()) throw InvalidArgument("RejectionWrinkleSampler::sampleNested: no ages");
    for (double a : ages)
      if (!std::isfinite(a) || a < 0 || a > 150)
        throw InvalidArgument("RejectionWrinkleSampler::sampleNested: age " + std::to_string(a) + " outside [0, 150]");
    const double maxAge = *std::max_element(ages.begin(), ages.end());
    auto countAt = [&](double a) {
      return int(std::max(0.0, std::round(count_.mean(a) + std::sqrt(count_.variance(a)) * z)));
    };
    Progression p;
    p.ages = ages;
    p.oldest = run(countAt(maxAge), maxAge, rng, {});
    const int have = int(p.oldest.wrinkles.size());
    std::vector<std::size_t> order(ages.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return ages[a] < ages[b]; });
    p.counts.assign(ages.size(), 0);
    int running = 0;
    for (std::size_t i : order) {
      running = std::max(running, std::min(have, countAt(ages[i])));
      p.counts[i] = running;
    }
    p.curves.resize(ages.size());
    for (std::size_t i = 0; i < ages.size(); ++i)
      for (int w = 0; w < p.counts[i]; ++w) {
        const BezierBand<double>& c = p.oldest.wrinkles[std::size_t(w)].curve;
        const Eigen::Vector2d mid = c.point(0.5 * c.segments());
        const double lOld = maps_.lengthAt(mid.x(), mid.y(), maxAge), lNow = maps_.lengthAt(mid.x(), mid.y(), ages[i]);
        const double ratio = lOld > 0 ? std::clamp(lNow / lOld, 0.25, 1.0) : 1.0;
        p.curves[i].push_back(c.centredPiece(ratio));
      }
    return p;
  }

 public:
  /// Mean occurrence probability along a curve (eq. 5.11), n = max(8, length) points.
  double meanProbability(const BezierBand<double>& c) const {
    const int n = std::max(8, int(std::ceil(c.length())));
    double s = 0;
    for (double t : c.resampleParameters(n)) {
      const Eigen::Vector2d p = c.point(t);
      s += map_.interpolate(p.x(), p.y(), c.angle(t));
    }
    return s / n;
  }

  /// True when the occupied areas of two curves (see class comment) do not overlap.
  bool separated(const BezierBand<double>& a, const BezierBand<double>& b) const {
    const auto pa = densePoints(a), pb = densePoints(b);
    for (const auto& p : pa)
      for (const auto& q : pb)
        if ((p.first - q.first).norm() < opt_.separation * 0.5 * (p.second + q.second)) return false;
    return true;
  }

private:
  using Pt = std::pair<Eigen::Vector2d, double>;  // point, M_d there

  std::vector<Pt> densePoints(const BezierBand<double>& c) const {
    const int n = std::max(2, int(std::ceil(c.length())) + 1);  // spacing <= 1 pixel
    std::vector<Pt> out;
    for (const auto& p : c.resample(n)) out.push_back({p, maps_.distanceAt(p.x(), p.y())});
    return out;
  }

  // Bucket grid of the occupied points of accepted wrinkles.
  struct Occupancy {
    double cell = 16;
    int gw = 1, gh = 1;
    double maxRadius = 0;
    std::vector<std::vector<Pt>> buckets;
    void init(int W, int H, double c) {
      cell = c;
      gw = std::max(1, int(std::ceil(W / c)) + 1);
      gh = std::max(1, int(std::ceil(H / c)) + 1);
      buckets.assign(std::size_t(gw) * std::size_t(gh), {});
    }
    int bx(double x) const { return std::clamp(int(std::floor(x / cell)), 0, gw - 1); }
    int by(double y) const { return std::clamp(int(std::floor(y / cell)), 0, gh - 1); }
    void add(const std::vector<Pt>& pts, double sep) {
      for (const auto& p : pts) {
        buckets[std::size_t(bx(p.first.x())) * std::size_t(gh) + std::size_t(by(p.first.y()))].push_back(p);
        maxRadius = std::max(maxRadius, sep * 0.5 * p.second);
      }
    }
    bool clear(const std::vector<Pt>& pts, double sep) const {
      for (const auto& p : pts) {
        const double reach = sep * 0.5 * p.second + maxRadius + 1.0;
        const int x0 = bx(p.first.x() - reach), x1 = bx(p.first.x() + reach);
        const int y0 = by(p.first.y() - reach), y1 = by(p.first.y() + reach);
        for (int x = x0; x <= x1; ++x)
          for (int y = y0; y <= y1; ++y)
            for (const auto& q : buckets[std::size_t(x) * std::size_t(gh) + std::size_t(y)])
              if ((p.first - q.first).norm() < sep * 0.5 * (p.second + q.second) + 1.0) return false;
      }
      return true;
    }
  };

  static double fold(double a) { return BezierBand<double>::foldAngle(a); }

  // Traces from (x, heading) until M_p < t; returns the points after x.
  std::vector<Eigen::Vector2d> trace(const ParzenMap3D<float>& M, Eigen::Vector2d x, double heading, double t,
                                     double maxLen) const {
    std::vector<Eigen::Vector2d> pts;
    const double W = map_.width(), H = map_.height();
    double len = 0;
    const int K = opt_.turnSamples;
    while (len <= maxLen) {
      double best = -1, bestH = heading;
      for (int k = -K; k <= K; ++k) {
        const double h = heading + (K ? opt_.maxTurn * k / K : 0.0);
        const double p = M.interpolate(x.x(), x.y(), fold(h));
        if (p > best + 1e-300) {  // first maximum wins: ties resolve the same everywhere
          best = p;
          bestH = h;
        }
      }
      heading = bestH;
      x += opt_.stepLength * Eigen::Vector2d(std::cos(heading), std::sin(heading));
      if (x.x() < 0 || x.y() < 0 || x.x() > W || x.y() > H) break;
      if (M.interpolate(x.x(), x.y(), fold(heading)) < t) break;
      pts.push_back(x);
      len += opt_.stepLength;
    }
    return pts;
  }

  void deleteAlong(ParzenMap3D<float>& M, const BezierBand<double>& c) const {
    const double L = c.length();
    double s = 0;
    while (s <= L + 1e-9) {
      const double t = c.parameterAtLength(s);
      const Eigen::Vector2d p = c.point(t);
      const double phi = c.angle(t);
      const double sigma = std::max(1.0, opt_.deletionScale * maps_.distanceAt(p.x(), p.y()));
      const double spacing = 0.5 * sigma;
      // Kernels every `spacing` along a line sum to peak * sigma sqrt(2 pi) / spacing; scale the
      // peak so the sum equals the local density (times a safety factor of 1.5).
      const double local = M.interpolate(p.x(), p.y(), phi);
      const double amp = 1.5 * local * spacing / (sigma * 2.5066282746310002);
      if (amp > 0) M.subtractKernel(p.x(), p.y(), phi, sigma, map_.sigmaPhi(), amp);
      s += spacing;
    }
  }

  Result run(int count, double age, Random& rng, const std::vector<BezierBand<double>>& user) const {
    Result res;
    Report& rep = res.report;
    rep.requested = count;
    ParzenMap3D<float> M = map_;  // probability deleted per run
    const double pi = kPi;
    const double W = map_.width(), H = map_.height();
    double maxD = 1;
    for (float d : maps_.distance) maxD = std::max(maxD, double(d));
    Occupancy occ;
    occ.init(map_.width(), map_.height(), std::max(4.0, opt_.separation * maxD));
    auto accept = [&](const BezierBand<double>& c, bool isUser) {
      Wrinkle w;
      w.curve = c;
      w.probability = meanProbability(c);
      const Eigen::Vector2d mid = c.point(0.5 * c.segments());
      w.region = maps_.regionAt(mid.x(), mid.y());
      w.user = isUser;
      occ.add(densePoints(c), opt_.separation);
      deleteAlong(M, c);
      res.wrinkles.push_back(std::move(w));
    };
    for (const auto& u : user) {
      accept(u, true);
      ++rep.userWrinkles;
    }
    if (maxP_ <= 0) {
      rep.reachedCount = int(res.wrinkles.size()) >= count;
      rep.accepted = int(res.wrinkles.size());
      return res;
    }
    long dry = 0;  // draws since the last acceptance
    while (int(res.wrinkles.size()) < count && rep.attempts < opt_.maxAttempts) {
      ++rep.attempts;
      ++dry;
      const double t = rng.uniform() * maxP_;
      const double u = rng.uniform() * W, v = rng.uniform() * H, phi = rng.uniform() * pi;
      if (!(M.interpolate(u, v, phi) > t)) continue;
      ++rep.seeds;
      const double target = maps_.lengthAt(u, v, age);
      // When acceptances dry up (a crowded face), the length tolerance widens in steps of 25 %
      // per 20,000 fruitless draws, up to twice its value (reported as maxToleranceUsed).
      const double tol = opt_.lengthTolerance * std::min(2.0, 1.0 + 0.25 * double(dry / 20000));
      rep.maxToleranceUsed = std::max(rep.maxToleranceUsed, tol);
      const double maxLen = target * (1 + tol) + opt_.stepLength;
      const Eigen::Vector2d x(u, v);
      std::vector<Eigen::Vector2d> right = trace(M, x, phi, t, maxLen);
      double lenR = double(right.size()) * opt_.stepLength;
      std::vector<Eigen::Vector2d> left = trace(M, x, phi + pi, t, std::max(0.0, maxLen - lenR));
      const double len = lenR + double(left.size()) * opt_.stepLength;
      if (std::abs(len - target) > tol * target || len < opt_.minLength) {
        ++rep.rejectedLength;
        continue;
      }
      BezierBand<double>::Points poly;
      for (auto it = left.rbegin(); it != left.rend(); ++it) poly.push_back(*it);
      poly.push_back(x);
      for (const auto& p : right) poly.push_back(p);
      const int segs = std::clamp(int(std::lround(len / opt_.segmentLength)), 1, std::max(1, int(poly.size() - 1) / 3));
      const BezierBand<double> c = BezierBand<double>::fitPolyline(poly, segs);
      const auto dense = densePoints(c);
      bool inside = true;
      for (const auto& p : dense)
        if (p.first.x() < 0 || p.first.y() < 0 || p.first.x() > W || p.first.y() > H) inside = false;
      if (!inside) {
        ++rep.rejectedBorder;
        continue;
      }
      if (!occ.clear(dense, opt_.separation)) {
        ++rep.rejectedOverlap;
        continue;
      }
      accept(c, false);
      dry = 0;
    }
    rep.accepted = int(res.wrinkles.size()) - rep.userWrinkles;
    rep.reachedCount = int(res.wrinkles.size()) >= count;
    std::stable_sort(res.wrinkles.begin(), res.wrinkles.end(),
                     [](const Wrinkle& a, const Wrinkle& b) { return a.probability > b.probability; });
    return res;
  }

  ParzenMap3D<float> map_;  // copies: a sampler never dangles on temporaries
  WrinkleMaps maps_;
  WrinkleCountModel count_;
  Options opt_;
  double maxP_ = 0;
};

}  // namespace morphage
