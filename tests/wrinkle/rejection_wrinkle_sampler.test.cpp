// Count model, distance/length maps, the synthetic curve generator and the rejection sampler.
#include <morphage/core/random.hpp>
#include <morphage/wrinkle/count_model.hpp>
#include <morphage/wrinkle/rejection_wrinkle_sampler.hpp>
#include <morphage/wrinkle/synthetic_curves.hpp>
#include <morphage/wrinkle/wrinkle_maps.hpp>
#include <morphage/wrinkle/wrinkle_model.hpp>

#include <cmath>
#include <set>

#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("WrinkleCountModel recovers the polynomials of eq. 5.9-5.10", "[wrinkle][count]") {
  Random rng(1);
  std::vector<double> ages, counts;
  for (int i = 0; i < 20000; ++i) {
    const double a = rng.uniform(20, 85);
    const double m = 0.004 * a * a + 0.1 * a, v = 0.002 * a * a + 0.05 * a;
    ages.push_back(a);
    counts.push_back(rng.normal(m, std::sqrt(v)));
  }
  const auto cm = WrinkleCountModel::fit(ages, counts);
  REQUIRE(cm.meanCoefficients().size() == 3);
  REQUIRE(cm.meanCoefficients()[0] == 0.0);
  REQUIRE(cm.meanCoefficients()[2] == Approx(0.004).epsilon(0.03));
  REQUIRE(cm.meanCoefficients()[1] == Approx(0.1).epsilon(0.1));
  REQUIRE(cm.mean(60) == Approx(0.004 * 3600 + 6).epsilon(0.01));
  REQUIRE(cm.variance(60) == Approx(0.002 * 3600 + 3).epsilon(0.1));
  // draws have the model's mean
  Random r2(5);
  double s = 0;
  for (int i = 0; i < 20000; ++i) s += cm.draw(60, r2);
  REQUIRE(s / 20000 == Approx(cm.mean(60)).epsilon(0.01));
  REQUIRE_THROWS_AS(WrinkleCountModel::fit({1, 1, 1}, {1, 2, 3}), InvalidArgument);
}

// Faces with two horizontal lines `gap` pixels apart, length growing with age.
static LabeledCurveSet parallelLines(double gap) {
  LabeledCurveSet set;
  set.width = 200;
  set.height = 160;
  for (int f = 0; f < 30; ++f) {
    LabeledFace face;
    face.age = 20 + 2 * f;
    const double len = 40 + 0.5 * face.age;
    for (int k = 0; k < 2; ++k) {
      LabeledWrinkle w;
      w.region = k ? "HF" : "PO";
      const double y = 60 + k * gap, x0 = 100 - len / 2;
      for (int c = 0; c < 4; ++c) w.controlPoints.emplace_back(x0 + len * c / 3.0, y);
      face.wrinkles.push_back(w);
    }
    set.faces.push_back(face);
  }
  return set;
}

TEST_CASE("WrinkleMaps: distance map, length map and its age trend", "[wrinkle][maps]") {
  const auto set = parallelLines(18.0);
  WrinkleMaps::Report rep;
  WrinkleMaps::Options opt;
  const auto m = WrinkleMaps::train(set, opt, &rep);
  REQUIRE(rep.distancePoints > 0);
  // between and on the lines the expected distance is the gap
  REQUIRE(m.distanceAt(100, 60) == Approx(18.0).epsilon(0.05));
  REQUIRE(m.distanceAt(100, 78) == Approx(18.0).epsilon(0.05));
  // length trend: slope 0.5 pixel per year, exact for this data
  REQUIRE(m.lengthSlope == Approx(0.5).epsilon(1e-6));
  REQUIRE(m.lengthAt(100, 69, 40) == Approx(60.0).epsilon(0.03));
  REQUIRE(m.lengthAt(100, 69, 70) == Approx(75.0).epsilon(0.03));
  REQUIRE(m.regionAt(100, 61) == "PO");
  REQUIRE(m.regionAt(100, 77) == "HF");
}

TEST_CASE("SyntheticCurveGenerator: SYNTHETIC curves per region, age-dependent, reproducible", "[wrinkle][synthetic]") {
  const SyntheticCurveGenerator gen;
  const auto a = gen.population(300, 20, 85, 42), b = gen.population(300, 20, 85, 42);
  REQUIRE(a.numWrinkles() == b.numWrinkles());
  REQUIRE(a.faces[17].wrinkles[0].controlPoints[1] == b.faces[17].wrinkles[0].controlPoints[1]);
  a.validate();
  std::set<std::string> seen;
  double young = 0, old = 0, lenYoung = 0, lenOld = 0;
  int ny = 0, no = 0, wy = 0, wo = 0;
  for (const auto& f : a.faces) {
    for (const auto& w : f.wrinkles) {
      seen.insert(w.region);
      for (const auto& p : w.controlPoints) {
        REQUIRE(p.x() >= 0);
        REQUIRE(p.x() <= 512);
        REQUIRE(p.y() >= 0);
        REQUIRE(p.y() <= 512);
      }
      if (f.age < 40) lenYoung += w.curve().length(), ++wy;
      if (f.age > 65) lenOld += w.curve().length(), ++wo;
    }
    if (f.age < 40) young += double(f.wrinkles.size()), ++ny;
    if (f.age > 65) old += double(f.wrinkles.size()), ++no;
  }
  REQUIRE(seen.size() == 12);
  for (const auto& c : wrinkleRegionCodes()) REQUIRE(seen.count(c) == 1);
  REQUIRE(old / no > 2 * young / ny);
  REQUIRE(lenOld / wo > lenYoung / wy);
}

// A small trained model shared by the sampler tests.
static const WrinkleModel& smallModel() {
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
static double clearance(const BezierBand<double>& a, const BezierBand<double>& b, const WrinkleMaps& maps) {
  double worst = 1e300;
  const auto pa = a.resample(std::max(2, int(2 * a.length()) + 1)), pb = b.resample(std::max(2, int(2 * b.length()) + 1));
  for (const auto& p : pa)
    for (const auto& q : pb)
      worst = std::min(worst, (p - q).norm() - 0.5 * (maps.distanceAt(p.x(), p.y()) + maps.distanceAt(q.x(), q.y())));
  return worst;
}

TEST_CASE("RejectionWrinkleSampler: repeatable, separated, ordered by probability", "[wrinkle][sampler]") {
  const auto& m = smallModel();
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
  const auto& m = smallModel();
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
  const auto& m = smallModel();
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
