// The SYNTHETIC wrinkle population generator: valleys deepen linearly with age (the documented
// depth model, checked at the deepest texel of each face), textures darken in the grooves, every
// face is reproducible from the seed, and a skin patch is quilted into the base.
#include <catch2/catch.hpp>

#include <morphage/synth/synthetic_wrinkle_population.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

TEST_CASE("SyntheticWrinklePopulation: depth linear in age, darker grooves, reproducible", "[synth][wrinkle_population]") {
  morphage::SyntheticWrinklePopulation::Options o;
  o.size = 128;
  o.personSd = 0;
  o.wrinkleSd = 0;
  o.appearance.alongVariation = 0;
  const morphage::SyntheticWrinklePopulation gen(o);
  const morphage::LabeledCurveSet set = gen.curves(30, 7);
  REQUIRE(set.faces.size() == 30);
  CHECK(set.faces[3].id == "face0003");
  CHECK(set.width == 128);
  // without spreads every wrinkle has strength 1: the deepest valley is depth (a - 20) / 50 for
  // a wrinkle long enough to reach full taper (the green channel is the reference width)
  std::size_t checked = 0;
  for (std::size_t i = 0; i < set.faces.size(); ++i) {
    const auto& f = set.faces[i];
    if (f.wrinkles.empty()) continue;
    const auto face = gen.face(f, i, 7);
    REQUIRE(face.displacement.width() == 128);
    REQUIRE(face.texture.channels() == 3);
    float deepest = 0;
    for (std::size_t k = 0; k < 128 * 128; ++k) deepest = std::min(deepest, face.displacement.data()[3 * k + 1]);
    const double expect = 0.05 * (f.age - 20) / 50;
    INFO("face " << i << " age " << f.age << ": deepest " << deepest << ", expected about " << expect);
    // crossings take the deeper valley, never the sum; a short curve may stay below full depth
    CHECK(-deepest <= expect * 1.0001 + 1e-6);
    CHECK(-deepest >= 0.7 * expect);
    ++checked;
    // grooves are darker than the skin around them
    std::size_t worst = 0;
    for (std::size_t k = 1; k < 128 * 128; ++k)
      if (face.displacement.data()[3 * k + 1] < face.displacement.data()[3 * worst + 1]) worst = k;
    const std::size_t wx = worst % 128, wy = worst / 128;
    const std::size_t nx = std::min<std::size_t>(127, wx + 20);
    if (f.age > 40) CHECK(face.texture(wx, wy, 1) < face.texture(nx, wy, 1));
  }
  CHECK(checked > 20);
  // reproducible face by face
  const auto a = gen.face(set.faces[5], 5, 7), b = gen.face(set.faces[5], 5, 7), c = gen.face(set.faces[5], 5, 8);
  CHECK(a.displacement.pixels() == b.displacement.pixels());
  CHECK(a.texture.pixels() == b.texture.pixels());
  CHECK(a.texture.pixels() != c.texture.pixels());
  // a skin patch is quilted into the base: every base value comes from the patch's range
  morphage::Image<float> patch(96, 96, 3);
  for (std::size_t y = 0; y < 96; ++y)
    for (std::size_t x = 0; x < 96; ++x)
      for (std::size_t ch = 0; ch < 3; ++ch) patch(x, y, ch) = float(0.3 + 0.1 * ch + 0.05 * std::sin(0.3 * x) * std::cos(0.2 * y));
  morphage::LabeledFace smooth = set.faces[0];
  smooth.wrinkles.clear();
  const auto q = gen.face(smooth, 0, 7, patch);
  const auto mm = std::minmax_element(q.texture.pixels().begin(), q.texture.pixels().end());
  CHECK(*mm.first >= 0.25f - 1e-6f);
  CHECK(*mm.second <= 0.55f + 1e-6f);
  CHECK_THROWS_AS(gen.face(smooth, 0, 7, morphage::Image<float>(10, 10, 3)), morphage::InvalidArgument);
  morphage::SyntheticWrinklePopulation::Options bad;
  bad.size = 4;
  CHECK_THROWS_AS(morphage::SyntheticWrinklePopulation(bad), morphage::InvalidArgument);
}
