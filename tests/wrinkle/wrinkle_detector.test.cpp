// Wrinkle detection (thesis 5.8) on a synthetic image with known wrinkle curves plus strong
// non-wrinkle structure where the occurrence prior is low (a dark disk, like an eye, and a dark
// vertical strand, like hair): precision and recall at 3 px against the true curves, with the
// prior better than without; the oriented response peaks at the line's angle; bad input.
#include <catch2/catch.hpp>

#include <morphage/core/random.hpp>
#include <morphage/render/texture_sampler.hpp>
#include <morphage/synth/synthetic_wrinkle_population.hpp>
#include <morphage/wrinkle/wrinkle_detector.hpp>
#include <morphage/wrinkle/wrinkle_model.hpp>

#include <cmath>
#include <vector>

namespace {

using DetTestBand = morphage::BezierBand<double>;

std::vector<DetTestBand> detTestCurves() {
  return {DetTestBand({{30, 40}, {60, 36}, {100, 36}, {140, 42}}), DetTestBand({{35, 62}, {70, 58}, {110, 58}, {150, 64}}),
          DetTestBand({{40, 120}, {55, 135}, {70, 150}, {80, 168}}), DetTestBand({{150, 118}, {140, 134}, {128, 150}, {120, 166}}),
          DetTestBand({{60, 95}, {80, 92}, {100, 92}, {125, 96}})};
}

// distance from p to a densely resampled curve set
double detTestDistance(const std::vector<std::vector<Eigen::Vector2d>>& sets, const Eigen::Vector2d& p) {
  double best = 1e30;
  for (const auto& s : sets)
    for (const auto& q : s) best = std::min(best, (q - p).squaredNorm());
  return std::sqrt(best);
}

struct DetTestScore {
  double precision = 0, recall = 0;
};

DetTestScore detTestScore(const std::vector<morphage::DetectedWrinkle>& found, const std::vector<DetTestBand>& truth) {
  std::vector<std::vector<Eigen::Vector2d>> t, f;
  for (const auto& c : truth) {
    const auto r = c.resample(int(c.length()) + 1);
    t.emplace_back(r.begin(), r.end());
  }
  for (const auto& w : found) {
    const auto r = w.curve.resample(std::max(2, int(w.curve.length()) + 1));
    f.emplace_back(r.begin(), r.end());
  }
  DetTestScore s;
  std::size_t n = 0, ok = 0;
  for (const auto& c : f)
    for (const auto& p : c) ok += detTestDistance(t, p) <= 3 ? 1 : 0, ++n;
  s.precision = n ? double(ok) / double(n) : 0;
  n = ok = 0;
  for (const auto& c : t)
    for (std::size_t k = 0; k < c.size(); ++k) ok += detTestDistance(f, c[k]) <= 3 ? 1 : 0, ++n;
  s.recall = n ? double(ok) / double(n) : 0;
  return s;
}

/// Subtracts a Gaussian valley (depth, sigma in px) along each curve from img.
void detTestDrawValleys(morphage::Image<float>& img, const std::vector<DetTestBand>& curves, double depth, double sigma) {
  const int W = int(img.width()), H = int(img.height());
  for (const auto& c : curves) {
    const auto pts = c.resample(400);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        double d2 = 1e30;
        for (const auto& p : pts) d2 = std::min(d2, (p - Eigen::Vector2d(x + 0.5, y + 0.5)).squaredNorm());
        img(std::size_t(x), std::size_t(y)) -= float(depth * std::exp(-d2 / (2 * sigma * sigma)));
      }
  }
}

}  // namespace

TEST_CASE("WrinkleDetector: the prior keeps wrinkles and drops other edges", "[wrinkle][detection]") {
  const int S = 192;
  const auto truth = detTestCurves();
  morphage::Image<float> img(S, S, 1, 0.6f);
  morphage::Random rng(9);
  detTestDrawValleys(img, truth, 0.12, 1.3);  // wrinkles: Gaussian valleys of depth 0.12, sigma 1.3 px
  // distractors where wrinkles never occur: a dark disk (an eye) and a dark vertical strand (hair)
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x) {
      const double dx = x + 0.5 - 165, dy = y + 0.5 - 25;
      if (dx * dx + dy * dy < 14 * 14) img(std::size_t(x), std::size_t(y)) -= 0.3f;
      const double hx = x + 0.5 - 14;
      if (y > 80) img(std::size_t(x), std::size_t(y)) -= float(0.2 * std::exp(-hx * hx / (2 * 1.3 * 1.3)));
      img(std::size_t(x), std::size_t(y)) += float(0.006 * rng.normal());
    }
  // the prior: a Parzen map of jittered copies of the wrinkles (a population's curves there)
  std::vector<morphage::ParzenMap3D<float>::Sample> samples;
  for (int copy = 0; copy < 20; ++copy)
    for (const auto& c : truth) {
      const Eigen::Vector2d off(2 * rng.normal(), 2 * rng.normal());
      const auto ts = c.resampleParameters(40);
      for (double t : ts) {
        const Eigen::Vector2d p = c.point(t) + off;
        samples.push_back({p.x(), p.y(), c.angle(t) + 0.05 * rng.normal()});
      }
    }
  const auto prior = morphage::ParzenMap3D<float>::build(samples, S, S, 18, 5.0, 1.5);
  // the defaults, and the thesis's plain single-scale oriented response (no blob suppression)
  morphage::WrinkleDetectorOptions plain;
  plain.scales = 1;
  plain.blobSuppression = 0;
  for (const auto& o : {morphage::WrinkleDetectorOptions{}, plain}) {
    const morphage::WrinkleDetector d(o);
    const auto withPrior = d.detect(morphage::ImageView<const float>(img.view()), &prior);
    const auto without = d.detect(morphage::ImageView<const float>(img.view()));
    const DetTestScore a = detTestScore(withPrior, truth), b = detTestScore(without, truth);
    INFO("scales " << o.scales << ", blob suppression " << o.blobSuppression << ": with prior " << withPrior.size()
                   << " curves, precision " << a.precision << ", recall " << a.recall << "; without: " << without.size()
                   << " curves, precision " << b.precision << ", recall " << b.recall);
    CHECK(a.precision >= 0.9);
    CHECK(a.recall >= 0.8);
    CHECK(a.precision > b.precision);
  }
  const morphage::WrinkleDetector det;
  // the strongest response on a wrinkle lies at its angle
  const auto R = det.response(morphage::ImageView<const float>(img.view()));
  const double angle = truth[4].angle(1.5);
  const Eigen::Vector2d p = truth[4].point(1.5);
  const double got = R.angle(std::size_t(p.x()), std::size_t(p.y()));
  CHECK(std::abs(std::remainder(got - angle, M_PI)) < 0.15);
}

TEST_CASE("WrinkleDetector: bad input", "[wrinkle][detection]") {
  morphage::WrinkleDetectorOptions o;
  o.threshold = 1.5;
  CHECK_THROWS_AS(morphage::WrinkleDetector(o), morphage::InvalidArgument);
  const morphage::WrinkleDetector det;
  morphage::Image<float> rgb(20, 20, 3);
  CHECK_THROWS_WITH(det.detect(morphage::ImageView<const float>(rgb.view())), Catch::Contains("one channel"));
  morphage::Image<float> img(20, 20, 1, 0.5f);
  img(3, 4) = std::nanf("");
  CHECK_THROWS_WITH(det.detect(morphage::ImageView<const float>(img.view())), Catch::Contains("(3, 4)"));
  img(3, 4) = 0.5f;
  const morphage::ParzenMap3D<float> wrong(30, 20, 8, 2.0, 1.0);
  CHECK_THROWS_WITH(det.detect(morphage::ImageView<const float>(img.view()), &wrong), Catch::Contains("30 x 20"));
  CHECK(det.detect(morphage::ImageView<const float>(img.view())).empty());  // a flat image has no wrinkle
}

TEST_CASE("WrinkleDetector: thin and wide valleys at the default scales", "[wrinkle][detection]") {
  // the same five curves drawn as valleys of width w (sigma, px) on a noisy flat image, 8-bit
  // quantised like a PNG; the multi-scale response finds them all
  const auto truth = detTestCurves();
  for (const double w : {1.0, 2.0, 4.0}) {
    const int S = 192;
    morphage::Image<float> img(S, S, 1, 0.6f);
    morphage::Random rng(12);
    detTestDrawValleys(img, truth, 0.1, w);
    for (float& v : img.pixels()) v = std::round(255.f * (v + float(0.004 * rng.normal()))) / 255.f;
    const morphage::WrinkleDetector det;
    const auto R = det.response(morphage::ImageView<const float>(img.view()));
    const auto found = det.detect(R);
    const DetTestScore sc = detTestScore(found, truth);
    INFO("valley sigma " << w << " px: " << found.size() << " curves, precision " << sc.precision << ", recall " << sc.recall);
    CHECK(sc.precision >= 0.9);
    CHECK(sc.recall >= 0.85);
  }
}

TEST_CASE("WrinkleDetector: a synthetic population's faces with strong edges where the prior is low", "[wrinkle][detection]") {
  // SyntheticWrinklePopulation faces (256^2, quantised to 8 bits), the occurrence prior trained on
  // the population's curves, and per face six strong distractors placed where the prior is below
  // 1 % of its maximum for 25 px around: dark disks, dark lines and step edges
  const int S = 256;
  morphage::SyntheticWrinklePopulationOptions po;
  po.size = S;
  const morphage::SyntheticWrinklePopulation pop(po);
  const morphage::LabeledCurveSet set = pop.curves(40, 3);
  morphage::WrinkleModel::Options mo;
  mo.sigmaS = 5;
  const morphage::WrinkleModel model = morphage::WrinkleModel::train(set, mo);
  const auto& occ = model.occurrence;
  morphage::Image<float> prior(S, S, 1, 0.f);
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x)
      for (int l = 0; l < occ.angles(); ++l) prior(std::size_t(x), std::size_t(y)) = std::max(prior(std::size_t(x), std::size_t(y)), occ(x, y, l));
  const float pmax = occ.maximum();
  std::vector<Eigen::Vector2i> quiet;  // centres whose 25 px neighbourhood has a low prior
  for (int y = 0; y < S; y += 4)
    for (int x = 0; x < S; x += 4) {
      bool low = true;
      for (int dy = -25; dy <= 25 && low; dy += 5)
        for (int dx = -25; dx <= 25 && low; dx += 5) {
          const int xx = std::clamp(x + dx, 0, S - 1), yy = std::clamp(y + dy, 0, S - 1);
          low = prior(std::size_t(xx), std::size_t(yy)) < 0.01f * pmax;
        }
      if (low) quiet.emplace_back(x, y);
    }
  REQUIRE(quiet.size() > 20);
  morphage::Random rng(5);
  int tested = 0;
  double sumRecall = 0;
  for (std::size_t fi = 0; fi < set.faces.size() && tested < 4; ++fi) {
    const auto& face = set.faces[fi];
    if (face.age < 45 || face.wrinkles.size() < 4) continue;  // visible wrinkles
    ++tested;
    const auto maps = pop.face(face, fi, 3);
    morphage::Image<float> img(S, S, 1);
    for (std::size_t k = 0; k < img.size(); ++k) {
      const float* p = maps.texture.data() + 3 * k;
      const float lum = 0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2];
      img.data()[k] = morphage::srgbToLinear(std::round(255.f * morphage::linearToSrgb(lum)) / 255.f);
    }
    for (int k = 0; k < 6; ++k) {
      const Eigen::Vector2i c = quiet[std::size_t(rng.uniformInt(quiet.size()))];
      const double a = rng.uniform(0, M_PI), nx = -std::sin(a), ny = std::cos(a);
      for (int y = std::max(0, c.y() - 22); y < std::min(S, c.y() + 23); ++y)
        for (int x = std::max(0, c.x() - 22); x < std::min(S, c.x() + 23); ++x) {
          const double dx = x + 0.5 - c.x(), dy = y + 0.5 - c.y(), across = dx * nx + dy * ny, along = dx * ny - dy * nx;
          float& v = img(std::size_t(x), std::size_t(y));
          if (k % 3 == 0 && dx * dx + dy * dy < 8 * 8) v *= 0.4f;                                     // a disk
          if (k % 3 == 1 && std::abs(along) < 22) v *= float(1 - 0.5 * std::exp(-across * across / 2));  // a line
          if (k % 3 == 2 && across > 0 && dx * dx + dy * dy < 20 * 20) v *= 0.5f;                    // an edge
        }
    }
    std::vector<DetTestBand> truth;
    for (const auto& w : face.wrinkles) truth.push_back(w.curve());
    const morphage::WrinkleDetector det;
    const auto withPrior = det.detect(morphage::ImageView<const float>(img.view()), &occ);
    const auto without = det.detect(morphage::ImageView<const float>(img.view()));
    const DetTestScore a = detTestScore(withPrior, truth), b = detTestScore(without, truth);
    INFO("face " << face.id << " (age " << face.age << ", " << truth.size() << " wrinkles): with the prior " << withPrior.size()
                 << " curves, precision " << a.precision << ", recall " << a.recall << "; without " << without.size()
                 << " curves, precision " << b.precision);
    CHECK(a.precision >= 0.9);
    CHECK(a.precision > b.precision);
    sumRecall += a.recall;
  }
  REQUIRE(tested == 4);
  // the generator fades every groove over its first and last quarter: the ends are hardly visible
  CHECK(sumRecall / tested >= 0.8);
}
