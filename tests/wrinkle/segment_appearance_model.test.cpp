// The learned segment appearance (thesis 5.5.4-5.5.5) on a SYNTHETIC population whose wrinkle
// depth and darkening grow linearly with age: the fitted intensity slope matches the generating
// one, synthesised wrinkles are deeper and darker at 70 than at 40, where the curves are, and
// deterministic for a seed; bad input is refused.
#include <catch2/catch.hpp>

#include <morphage/core/random.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/wrinkle/io/segment_appearance_io.hpp>
#include <morphage/wrinkle/segment_appearance_model.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "support/test_support.hpp"

namespace {

struct SamTestFace {
  morphage::Image<float> displacement, shading;
  double age = 0;
  std::vector<morphage::BezierBand<double>> curves;
  std::vector<double> depths;  // per curve
};

constexpr std::size_t samTestSize = 160;
constexpr double samTestDepthPerYear = 0.01;  // groove depth c (a - 20), in map units
constexpr double samTestDark = 1.0;           // shading ratio 1 - dark * depth at the groove (>= 0.4 at 80)

// A face of age `age`: four gently curved horizontal wrinkles at template heights (jittered),
// each a Gaussian groove (per-channel widths) whose depth varies along the curve and by person.
SamTestFace samTestFace(double age, morphage::Random& rng) {
  SamTestFace f;
  f.age = age;
  const std::size_t S = samTestSize;
  f.displacement = morphage::Image<float>(S, S, 3, 0.f);
  f.shading = morphage::Image<float>(S, S, 3, 1.f);
  const double rows[4] = {30, 62, 96, 128};
  for (double r : rows) {
    const double y = r + rng.normal() * 1.5, x0 = 22 + rng.normal() * 2, x1 = 138 + rng.normal() * 2, bend = rng.normal() * 3;
    f.curves.emplace_back(morphage::BezierBand<double>::Points{{x0, y}, {x0 + (x1 - x0) / 3, y + bend}, {x0 + 2 * (x1 - x0) / 3, y + bend}, {x1, y}},
                          12.0);
    f.depths.push_back(samTestDepthPerYear * (age - 20) * (1 + 0.08 * rng.normal()));
  }
  const double width[3] = {2.2, 1.7, 1.3};
  for (std::size_t c = 0; c < f.curves.size(); ++c) {
    const auto pts = f.curves[c].resample(200);
    for (std::size_t yy = 0; yy < S; ++yy)
      for (std::size_t xx = 0; xx < S; ++xx) {
        const Eigen::Vector2d q(xx + 0.5, yy + 0.5);
        double best = 1e30;
        std::size_t bi = 0;
        for (std::size_t i = 0; i < pts.size(); ++i) {
          const double d2 = (pts[i] - q).squaredNorm();
          if (d2 < best) best = d2, bi = i;
        }
        if (best > 64) continue;
        const double t = double(bi) / double(pts.size() - 1);
        const double taper = std::min(1.0, std::min(t, 1 - t) / 0.15);
        const double along = 1 + 0.2 * std::sin(9 * t + double(c));
        const double d = f.depths[c] * taper * along;
        for (std::size_t ch = 0; ch < 3; ++ch) {
          f.displacement(xx, yy, ch) -= float(d * std::exp(-best / (2 * width[ch] * width[ch])));
          f.shading(xx, yy, ch) *= float(1 - samTestDark * d * std::exp(-best / (2 * 1.6 * 1.6)) * (ch == 0 ? 0.8 : 1.0));
        }
      }
  }
  return f;
}

// The training examples of a set of faces (views into their maps).
std::vector<morphage::WrinkleAppearanceExample> samTestExamples(const std::vector<SamTestFace>& faces) {
  std::vector<morphage::WrinkleAppearanceExample> ex;
  for (const auto& f : faces)
    ex.push_back({morphage::ImageView<const float>(f.displacement.view()), morphage::ImageView<const float>(f.shading.view()), f.age,
                  f.curves});
  return ex;
}

// Small segments for small test maps: 32 x 16, overlap 8, a coarse 2-level coefficient map.
morphage::SegmentAppearanceOptions samTestOptions(int components) {
  morphage::SegmentAppearanceOptions o;
  o.segmentLength = 32;
  o.segmentWidth = 16;
  o.overlap = 8;
  o.components = components;
  o.mapLevels = 2;
  return o;
}

}  // namespace

TEST_CASE("SegmentAppearanceModel: intensity grows with age at the generating rate; synthesis deepens and darkens",
          "[wrinkle][appearance_model]") {
  morphage::Random rng(17);
  std::vector<SamTestFace> faces;
  for (int i = 0; i < 36; ++i) faces.push_back(samTestFace(25 + 55.0 * (i + 0.5) / 36, rng));
  const auto ex = samTestExamples(faces);
  double depthSum = 0;
  std::size_t depthCount = 0;
  for (const auto& f : faces)
    for (double d : f.depths) depthSum += d, ++depthCount;
  const auto o = samTestOptions(12);
  const auto model = morphage::SegmentAppearanceModel::train(ex, o);
  CHECK(model.trainingSegments() >= 36 * 4 * 2);
  CHECK(model.shape().pca.numComponents() == 12);
  // Intensities are relative to the map (about the mean wrinkle), so the generating slope in
  // intensity per year is c / (mean depth).
  const double genSlope = samTestDepthPerYear / (depthSum / double(depthCount));
  for (const auto* part : {&model.shape(), &model.shading()}) {
    INFO("fitted slope " << part->slope << " per year, intercept " << part->intercept << ", generating " << genSlope);
    CHECK(std::abs(part->slope - genSlope) <= 0.1 * genSlope);
    // f(20) = 0: no wrinkle at the generator's onset age
    CHECK(std::abs(part->intercept + part->slope * 20) < 0.1);
  }
  // Synthesis on a novel curve set at 40 and at 70: deeper and darker, only near the curves.
  const std::vector<morphage::BezierBand<double>> curves{faces[3].curves[0], faces[7].curves[2]};
  const auto at40 = model.synthesize(curves, 40, 0.0, 5);
  const auto at70 = model.synthesize(curves, 70, 0.0, 5);
  auto minOf = [](const morphage::Image<float>& im, std::size_t ch) {
    float m = 1e30f;
    for (std::size_t y = 0; y < im.height(); ++y)
      for (std::size_t x = 0; x < im.width(); ++x) m = std::min(m, im(x, y, ch));
    return m;
  };
  for (std::size_t ch = 0; ch < 3; ++ch) {
    INFO("channel " << ch << ": deepest " << minOf(at40.displacement, ch) << " at 40, " << minOf(at70.displacement, ch)
                    << " at 70; darkest ratio " << minOf(at40.shading, ch) << " / " << minOf(at70.shading, ch));
    const double expect40 = samTestDepthPerYear * 20, expect70 = samTestDepthPerYear * 50;  // c (a - 20)
    CHECK(minOf(at70.displacement, ch) < 1.5 * minOf(at40.displacement, ch));
    CHECK(-minOf(at40.displacement, ch) > 0.5 * expect40);
    CHECK(-minOf(at70.displacement, ch) < 1.6 * expect70);
    CHECK(1 - minOf(at70.shading, ch) > 1.5 * (1 - minOf(at40.shading, ch)));
  }
  // far from the curves nothing changes
  CHECK(std::abs(at70.displacement(80, 2, 1)) < 1e-4f);
  CHECK(std::abs(at70.shading(80, 2, 1) - 1.f) < 1e-4f);
  // seeded randomness (eq. 5.15): the same seed, the same maps; another seed, other maps
  const auto r1 = model.synthesize(curves, 55, 0.5, 9), r2 = model.synthesize(curves, 55, 0.5, 9), r3 = model.synthesize(curves, 55, 0.5, 10);
  CHECK(r1.displacement.pixels() == r2.displacement.pixels());
  CHECK(r1.displacement.pixels() != r3.displacement.pixels());
  CHECK_THROWS_AS(model.synthesize(curves, 55, -1.0, 9), morphage::InvalidArgument);
}

TEST_CASE("SegmentAppearanceModel: bad training input is refused", "[wrinkle][appearance_model]") {
  morphage::Random rng(3);
  const SamTestFace a = samTestFace(40, rng), b = samTestFace(60, rng);
  const auto o = samTestOptions(20);
  CHECK_THROWS_WITH(morphage::SegmentAppearanceModel::train({}, o), Catch::Contains("no example faces"));
  morphage::Image<float> small(50, 50, 3, 0.f);
  std::vector<morphage::WrinkleAppearanceExample> ex{
      {morphage::ImageView<const float>(a.displacement.view()), morphage::ImageView<const float>(a.shading.view()), 40, a.curves},
      {morphage::ImageView<const float>(small.view()), morphage::ImageView<const float>(b.shading.view()), 60, b.curves}};
  CHECK_THROWS_WITH(morphage::SegmentAppearanceModel::train(ex, o), Catch::Contains("face 1"));
  ex[1].displacement = morphage::ImageView<const float>(b.displacement.view());
  ex[1].age = 40;
  CHECK_THROWS_WITH(morphage::SegmentAppearanceModel::train(ex, o), Catch::Contains("same age"));
  // curves entirely outside the maps leave no usable segment
  auto far = a.curves;
  for (auto& c : far) {
    auto cp = c.controlPoints();
    for (auto& p : cp) p.x() += 1000;
    c = morphage::BezierBand<double>(cp, c.width());
  }
  ex[1].age = 60;
  ex[0].curves = far;
  ex[1].curves = far;
  CHECK_THROWS_WITH(morphage::SegmentAppearanceModel::train(ex, o), Catch::Contains("usable segments"));
}

TEST_CASE("SegmentAppearanceModel: saved and loaded, it synthesises the same maps", "[wrinkle][appearance_model]") {
  morphage::Random rng(5);
  std::vector<SamTestFace> faces;
  for (int i = 0; i < 8; ++i) faces.push_back(samTestFace(30 + 6.0 * i, rng));
  const auto ex = samTestExamples(faces);
  const auto o = samTestOptions(6);
  const auto model = morphage::SegmentAppearanceModel::train(ex, o);
  const std::string dir = morphage_test::tmpPath("segment_appearance_model");

  morphage::saveSegmentAppearanceModel(dir, model);
  const auto loaded = morphage::loadSegmentAppearanceModel(dir);
  CHECK(loaded.segmenter().segmentLength() == 32);
  CHECK(loaded.shape().slope == model.shape().slope);
  const auto a = model.synthesize(faces[2].curves, 60, 0.3, 4), b = loaded.synthesize(faces[2].curves, 60, 0.3, 4);
  double maxDiff = 0;
  for (std::size_t i = 0; i < a.displacement.size(); ++i)
    maxDiff = std::max(maxDiff, double(std::abs(a.displacement.data()[i] - b.displacement.data()[i])));
  for (std::size_t i = 0; i < a.shading.size(); ++i) maxDiff = std::max(maxDiff, double(std::abs(a.shading.data()[i] - b.shading.data()[i])));
  CHECK(maxDiff < 1e-6);
  // a damaged file is named
  morphage::writeNpy(dir + "/shape_beta.npy", std::vector<double>{1.0, 2.0}.data(), {2});
  CHECK_THROWS_WITH(morphage::loadSegmentAppearanceModel(dir), Catch::Contains("shape_beta.npy"));
  CHECK_THROWS_AS(morphage::loadSegmentAppearanceModel(dir + "/missing"), morphage::IOError);
}
