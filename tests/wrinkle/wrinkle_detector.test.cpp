// Wrinkle detection (thesis 5.8) on a synthetic image with known wrinkle curves plus strong
// non-wrinkle structure where the occurrence prior is low (a dark disk, like an eye, and a dark
// vertical strand, like hair): precision and recall at 3 px against the true curves, with the
// prior better than without; the oriented response peaks at the line's angle; bad input.
#include <catch2/catch.hpp>

#include <morphage/core/random.hpp>
#include <morphage/wrinkle/wrinkle_detector.hpp>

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

}  // namespace

TEST_CASE("WrinkleDetector: the prior keeps wrinkles and drops other edges", "[wrinkle][detection]") {
  const int S = 192;
  const auto truth = detTestCurves();
  morphage::Image<float> img(S, S, 1, 0.6f);
  morphage::Random rng(9);
  // wrinkles: Gaussian valleys of depth 0.12, sigma 1.3 px
  for (const auto& c : truth) {
    const auto pts = c.resample(400);
    for (int y = 0; y < S; ++y)
      for (int x = 0; x < S; ++x) {
        double d2 = 1e30;
        for (const auto& p : pts) d2 = std::min(d2, (p - Eigen::Vector2d(x + 0.5, y + 0.5)).squaredNorm());
        img(std::size_t(x), std::size_t(y)) -= float(0.12 * std::exp(-d2 / (2 * 1.3 * 1.3)));
      }
  }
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
  const morphage::WrinkleDetector det;
  const auto withPrior = det.detect(morphage::ImageView<const float>(img.view()), &prior);
  const auto without = det.detect(morphage::ImageView<const float>(img.view()));
  const DetTestScore a = detTestScore(withPrior, truth), b = detTestScore(without, truth);
  INFO("with prior: " << withPrior.size() << " curves, precision " << a.precision << ", recall " << a.recall
                      << "; without: " << without.size() << " curves, precision " << b.precision << ", recall " << b.recall);
  CHECK(a.precision >= 0.9);
  CHECK(a.recall >= 0.8);
  CHECK(a.precision > b.precision);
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
