// SyntheticCurveGenerator: SYNTHETIC labelled wrinkle curves for every region, inside the
// texture, more and longer with age, reproducible for a seed.
#include <morphage/synth/synthetic_curves.hpp>

#include <set>
#include <string>

#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("SyntheticCurveGenerator: SYNTHETIC curves per region, age-dependent, reproducible", "[synth][synthetic]") {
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
