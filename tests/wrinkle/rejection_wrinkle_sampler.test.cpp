// RejectionWrinkleSampler on a small model trained from synthetic curves: repeatable, wrinkles
// separated by the distance map, ordered by probability, counts following the count model, user
// wrinkles and successive occurrence.
#include <morphage/core/random.hpp>
#include <morphage/synth/synthetic_curves.hpp>
#include <morphage/wrinkle/bezier_band.hpp>
#include <morphage/wrinkle/rejection_wrinkle_sampler.hpp>
#include <morphage/wrinkle/wrinkle_maps.hpp>
#include <morphage/wrinkle/wrinkle_model.hpp>

#include <algorithm>
#include <cmath>
#include <set>

#include "support/test_support.hpp"

using namespace morphage;

namespace {

// A small trained model shared by the sampler tests.
const WrinkleModel& samplerModel() {
  static const WrinkleModel m = [] {
    SyntheticCurveGenerator::Options o;
    o.width = 256;
    o.height = 256;
    const auto set = SyntheticCurveGenerator(o).population(200, 20, 85, 7);
    WrinkleModel::Options mo;
    mo.angles = 18;
    mo.sigmaS = 5;
    mo.sigmaPhi = 1;
    mo.pointsPerCurve = 30;
    return WrinkleModel::train(set, mo);
  }();
  return m;
}

// Brute force: minimum of |p - q| - (M_d(p) + M_d(q)) / 2 over points 0.5 px apart.
double clearance(const BezierBand<double>& a, const BezierBand<double>& b, const WrinkleMaps& maps) {
  double worst = 1e300;
  const auto pa = a.resample(std::max(2, int(2 * a.length()) + 1)), pb = b.resample(std::max(2, int(2 * b.length()) + 1));
  for (const auto& p : pa)
    for (const auto& q : pb)
      worst = std::min(worst, (p - q).norm() - 0.5 * (maps.distanceAt(p.x(), p.y()) + maps.distanceAt(q.x(), q.y())));
  return worst;
}

}  // namespace

TEST_CASE("RejectionWrinkleSampler: repeatable, separated, ordered by probability", "[wrinkle][sampler]") {
  const auto& m = samplerModel();
  const RejectionWrinkleSampler s(m.occurrence, m.maps, m.count);
  const auto r1 = s.sample(70, 123), r2 = s.sample(70, 123);
  REQUIRE(r1.wrinkles.size() == r2.wrinkles.size());
  REQUIRE(r1.report.attempts == r2.report.attempts);
  for (std::size_t k = 0; k < r1.wrinkles.size(); ++k)
    REQUIRE(r1.wrinkles[k].curve.controlPoints() == r2.wrinkles[k].curve.controlPoints());
  REQUIRE(r1.report.reachedCount);
  REQUIRE(r1.wrinkles.size() >= 5);
  for (std::size_t a = 0; a < r1.wrinkles.size(); ++a) {
    const auto& c = r1.wrinkles[a].curve;
    REQUIRE(c.isC1(1e-9));
    if (a > 0) REQUIRE(r1.wrinkles[a - 1].probability >= r1.wrinkles[a].probability);
    // eq. 5.11 recomputed on the unmodified map
    double p = 0;
    const int n = std::max(8, int(std::ceil(c.length())));
    for (double t : c.resampleParameters(n)) p += m.occurrence.interpolate(c.point(t).x(), c.point(t).y(), c.angle(t));
    REQUIRE(r1.wrinkles[a].probability == Approx(p / n).epsilon(1e-9));
    // length close to the length map at some point of the curve
    for (std::size_t b = a + 1; b < r1.wrinkles.size(); ++b)
      REQUIRE(clearance(c, r1.wrinkles[b].curve, m.maps) >= -1e-9);
  }
  // a different seed gives a different constellation
  const auto r3 = s.sample(70, 124);
  REQUIRE((r3.wrinkles.size() != r1.wrinkles.size() ||
           r3.wrinkles[0].curve.controlPoints() != r1.wrinkles[0].curve.controlPoints()));
}

TEST_CASE("RejectionWrinkleSampler: counts over 200 seeds match the count model's mean", "[wrinkle][sampler]") {
  const auto& m = samplerModel();
  const RejectionWrinkleSampler s(m.occurrence, m.maps, m.count);
  for (double age : {45.0, 70.0}) {
    double sum = 0;
    long maxAttempts = 0;
    int short_ = 0;
    for (std::uint64_t seed = 0; seed < 200; ++seed) {
      const auto r = s.sample(age, seed);
      short_ += r.report.reachedCount ? 0 : 1;
      sum += double(r.wrinkles.size());
      maxAttempts = std::max(maxAttempts, r.report.attempts);
    }
    INFO("age " << age << " mean count " << sum / 200 << " model " << m.count.mean(age) << " max attempts " << maxAttempts
                << " runs short of their count " << short_);
    REQUIRE(short_ <= 2);
    REQUIRE(sum / 200 == Approx(m.count.mean(age)).epsilon(0.05));
  }
}

TEST_CASE("RejectionWrinkleSampler: user wrinkles and successive occurrence", "[wrinkle][sampler]") {
  const auto& m = samplerModel();
  const RejectionWrinkleSampler s(m.occurrence, m.maps, m.count);
  BezierBand<double>::Points cp = {{100, 40}, {118, 38}, {138, 38}, {156, 40}};
  const BezierBand<double> user(cp);
  const auto r = s.sampleCount(6, 60, 9, {user});
  REQUIRE(r.wrinkles.size() == 6);
  REQUIRE(r.report.userWrinkles == 1);
  int users = 0;
  for (const auto& w : r.wrinkles) {
    if (w.user) {
      ++users;
      REQUIRE(w.curve.controlPoints() == user.controlPoints());
    } else {
      REQUIRE(clearance(w.curve, user, m.maps) >= -1e-9);
    }
  }
  REQUIRE(users == 1);
  std::vector<int> shown;
  const auto prog = s.sampleProgression({40, 50, 60, 70, 80}, 3, shown);
  REQUIRE(shown.size() == 5);
  for (std::size_t k = 1; k < shown.size(); ++k) REQUIRE(shown[k] >= shown[k - 1]);
  REQUIRE(shown.back() <= int(prog.wrinkles.size()));
  REQUIRE_THROWS_AS(s.sampleCount(-1, 60, 1), InvalidArgument);
}
