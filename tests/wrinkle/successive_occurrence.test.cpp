// Successive occurrence (thesis 5.4.1): exact sub-curves of a Bezier spline, and nested
// constellations over ages (RejectionWrinkleSampler::sampleNested).
#include <morphage/synth/synthetic_curves.hpp>
#include <morphage/wrinkle/bezier_band.hpp>
#include <morphage/wrinkle/rejection_wrinkle_sampler.hpp>
#include <morphage/wrinkle/wrinkle_model.hpp>

#include <set>

#include "support/test_support.hpp"

TEST_CASE("BezierBand::piece is the same curve; centredPiece keeps the middle by arc length",
          "[wrinkle][bezier][piece]") {
  using Band = morphage::BezierBand<double>;
  Band::Points cp = {{0, 0}, {10, 20}, {30, 25}, {40, 10}, {50, -5}, {70, 0}, {80, 30}};
  const Band c(cp, 2.0);
  for (const auto& [t0, t1] : std::vector<std::pair<double, double>>{{0.3, 1.7}, {0.1, 0.4}, {1.2, 2.0}, {0.0, 2.0}, {0.9, 1.1}}) {
    const Band p = c.piece(t0, t1);
    INFO(t0 << " .. " << t1);
    CHECK(p.width() == 2.0);
    CHECK((p.point(0) - c.point(t0)).norm() < 1e-9);
    CHECK((p.point(p.segments()) - c.point(t1)).norm() < 1e-9);
    CHECK(p.length() == Approx(c.arcLength(t1) - c.arcLength(t0)).epsilon(1e-6));
    // Every point of the piece lies on the original (closest point over a fine parameter scan).
    for (int i = 0; i <= 20; ++i) {
      const Eigen::Vector2d q = p.point(p.segments() * i / 20.0);
      double best = 1e300;
      for (int j = 0; j <= 20000; ++j) best = std::min(best, (c.point(t0 + (t1 - t0) * j / 20000.0) - q).norm());
      CHECK(best < 1e-2);
    }
  }
  const Band m = c.centredPiece(0.5);
  CHECK(m.length() == Approx(0.5 * c.length()).epsilon(1e-6));
  CHECK((m.point(0) - c.point(c.parameterAtLength(0.25 * c.length()))).norm() < 1e-6);
  CHECK_THROWS_AS(c.centredPiece(0), morphage::InvalidArgument);
  CHECK_THROWS_AS(c.piece(1.5, 1.5), morphage::InvalidArgument);
}

TEST_CASE("sampleNested: wrinkle sets nested over ages, counts non-decreasing, mean counts follow m(a)",
          "[wrinkle][sampler][nested]") {
  morphage::SyntheticCurveGenerator::Options o;
  o.width = o.height = 128;
  o.countScale = 0.003;
  const auto set = morphage::SyntheticCurveGenerator(o).population(80, 20, 85, 5);
  morphage::WrinkleModel::Options opt;
  opt.angles = 12;
  opt.sigmaS = 5;
  const auto model = morphage::WrinkleModel::train(set, opt);
  const morphage::RejectionWrinkleSampler sampler(model.occurrence, model.maps, model.count);
  const std::vector<double> ages = {60, 40, 80, 50};
  std::vector<double> sums(ages.size(), 0.0);
  const int seeds = 40;
  for (int seed = 0; seed < seeds; ++seed) {
    const auto p = sampler.sampleNested(ages, std::uint64_t(seed));
    REQUIRE(p.counts.size() == ages.size());
    // counts non-decreasing with age (40 <= 50 <= 60 <= 80), never more than sampled
    CHECK(p.counts[1] <= p.counts[3]);
    CHECK(p.counts[3] <= p.counts[0]);
    CHECK(p.counts[0] <= p.counts[2]);
    CHECK(p.counts[2] <= int(p.oldest.wrinkles.size()));
    for (std::size_t i = 0; i < ages.size(); ++i) {
      sums[i] += p.counts[i];
      REQUIRE(p.curves[i].size() == std::size_t(p.counts[i]));
      // shorter (or equal) at younger ages, never longer than at the oldest
      for (int w = 0; w < p.counts[i]; ++w) CHECK(p.curves[i][std::size_t(w)].length() <= p.oldest.wrinkles[std::size_t(w)].curve.length() + 1e-9);
    }
  }
  // The mean count is the count model's mean (up to the sampler reaching its count and the
  // sampling error of 40 faces: s(a) / sqrt(40) ~ 0.16 s(a)).
  for (std::size_t i = 0; i < ages.size(); ++i) {
    const double m = model.count.mean(ages[i]), sd = std::sqrt(model.count.variance(ages[i]));
    INFO("age " << ages[i] << ": mean count " << sums[i] / seeds << ", model " << m);
    CHECK(std::abs(sums[i] / seeds - m) <= 0.5 * sd + 0.1 * m + 0.5);
  }
  CHECK_THROWS_AS(sampler.sampleNested({}, 1), morphage::InvalidArgument);
  CHECK_THROWS_AS(sampler.sampleNested({40, 200}, 1), morphage::InvalidArgument);
}
