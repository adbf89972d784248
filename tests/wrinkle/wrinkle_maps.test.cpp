// WrinkleMaps: the expected-distance map, the length map and its linear age trend, and the
// region map, on faces with two parallel lines of known gap and growing length.
#include <morphage/wrinkle/labeled_curves.hpp>
#include <morphage/wrinkle/wrinkle_maps.hpp>

#include "support/test_support.hpp"

using namespace morphage;

namespace {

// Faces with two horizontal lines `gap` pixels apart, length growing with age.
LabeledCurveSet parallelLines(double gap) {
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

}  // namespace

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
