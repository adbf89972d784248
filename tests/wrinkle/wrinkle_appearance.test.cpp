// WrinkleAppearance: the drawn groove against its closed form (Gaussian cross-section, per-channel
// widths, taper, age intensity), compositing by the deeper groove, detail amplitude, JSON round trip.
#include <morphage/wrinkle/wrinkle_appearance.hpp>

#include <cmath>

#include "support/test_support.hpp"

using namespace morphage;

namespace {
BezierBand<double> appearanceLine(double x0, double y0, double x1, double y1) {
  BezierBand<double>::Points p;
  for (int k = 0; k <= 3; ++k) p.emplace_back(x0 + (x1 - x0) * k / 3.0, y0 + (y1 - y0) * k / 3.0);
  return BezierBand<double>(p, 4.0);
}
}  // namespace

TEST_CASE("WrinkleAppearance draws the closed-form groove", "[wrinkle][appearance]") {
  WrinkleAppearance app;
  app.depth = 0.2;
  app.widthFraction = 2.0 / 128;  // sigma = 2 texels on a 128 map
  const int S = 128;
  const double age = 60, f = app.intensity(age);
  CHECK(f == Approx((60.0 - 25.0) / (70.0 - 25.0)));
  const auto L = app.draw({appearanceLine(20, 64.5, 108, 64.5)}, {1.5}, age, S);
  REQUIRE(L.displacement.channels() == 3);
  // Texel centres are at +0.5: row 64 lies on the curve (y = 64.5) at the middle (taper 1).
  for (int c = 0; c < 3; ++c) {
    const double k = app.channelWidth[c], sw = 2.0 * k;
    CHECK(L.displacement(64, 64, std::size_t(c)) == Approx(-0.2 * 1.5 * f / k).epsilon(1e-4));
    for (int dy = 1; dy <= 4; ++dy) {
      const double expect = -0.2 * 1.5 * f / k * std::exp(-dy * dy / (2 * sw * sw));
      CHECK(L.displacement(64, std::size_t(64 + dy), std::size_t(c)) == Approx(expect).epsilon(1e-4));
    }
  }
  CHECK(L.groove(64, 64) == Approx(std::min(1.0, 1.5 * f)).epsilon(1e-5));
  // The taper removes the ends; far texels are untouched.
  CHECK(L.displacement(19, 64, 1) == Approx(0.0).margin(1e-9));  // before the start: taper 0
  {  // inside the first quarter: the smoothstep taper of the arc-length fraction
    const double e = ((30.5 - 20) / 88) / 0.25, taper = e * e * (3 - 2 * e);
    CHECK(L.displacement(30, 64, 1) == Approx(L.displacement(64, 64, 1) * taper).epsilon(1e-4));
  }
  CHECK(L.displacement(64, 100, 1) == 0.0f);
  CHECK(L.displacement(5, 5, 0) == 0.0f);
  // Where two grooves cross, the deeper wins (min), not the sum.
  const auto X = app.draw({appearanceLine(20, 64.5, 108, 64.5), appearanceLine(64.5, 20, 64.5, 108)}, {1.5, 0.5}, age, S);
  CHECK(X.displacement(64, 64, 1) == Approx(L.displacement(64, 64, 1)));
  // Younger than the onset: nothing; strength 0: nothing.
  const auto Y = app.draw({appearanceLine(20, 64.5, 108, 64.5)}, {1.0}, 20, S);
  CHECK(Y.displacement(64, 64, 1) == 0.0f);
  const auto Z = app.draw({appearanceLine(20, 64.5, 108, 64.5)}, {0.0}, 70, S);
  CHECK(Z.groove(64, 64) == 0.0f);
}

TEST_CASE("WrinkleAppearance: detail amplitude, JSON round trip and errors", "[wrinkle][appearance]") {
  WrinkleAppearance app;
  Image<float> D(8, 8, 3), E(8, 8, 1);
  E(3, 4) = 1.0f;
  app.addDetail(D, E, 70);  // intensity 1: full detailDepth
  CHECK(D(3, 4, 0) == Approx(app.detailDepth));
  CHECK(D(2, 4, 0) == 0.0f);
  Image<float> D2(8, 8, 3);
  app.addDetail(D2, E, 20);  // before the onset: the young fraction
  CHECK(D2(3, 4, 2) == Approx(app.detailDepth * app.detailYoung));
  Image<float> wrong(4, 4, 1);
  CHECK_THROWS_AS(app.addDetail(D, wrong, 50), InvalidArgument);

  app.depth = 0.7;
  app.channelWidth[0] = 1.9;
  const WrinkleAppearance back = WrinkleAppearance::fromJson(app.toJson());
  CHECK(back.depth == 0.7);
  CHECK(back.channelWidth[0] == 1.9);
  CHECK(back.onsetAge == app.onsetAge);
  JsonValue bad = app.toJson();
  bad.set("darkening", 1.5);
  CHECK_THROWS_WITH(WrinkleAppearance::fromJson(bad), Catch::Contains("darkening"));
  bad = app.toJson();
  bad.set("reference_age", 10.0);
  CHECK_THROWS_WITH(WrinkleAppearance::fromJson(bad), Catch::Contains("reference_age"));
  CHECK_THROWS_AS(app.draw({appearanceLine(0, 0, 9, 9)}, {}, 50, 16), InvalidArgument);
}
