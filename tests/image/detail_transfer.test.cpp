#include <catch2/catch.hpp>

#include <morphage/core/random.hpp>
#include <morphage/image/detail_transfer.hpp>
#include <morphage/io/npy.hpp>

#include <cmath>
#include <string>

#include "support/test_support.hpp"

using namespace morphage;

namespace {

// Smooth low-frequency image plus (optionally) fine high-frequency detail.
Image<double> detailTransferPattern(std::size_t W, std::size_t H, bool smooth, bool detail) {
  Image<double> im(W, H, 1);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) {
      double v = 1.0;
      if (smooth) v = 0.6 + 0.3 * std::sin(2 * M_PI * double(x) / double(W)) * std::cos(2 * M_PI * double(y) / double(H));
      if (detail) v *= 1.0 + 0.2 * std::sin(2 * M_PI * double(x) / 3.0) * std::sin(2 * M_PI * double(y) / 4.0);
      im(x, y) = v;
    }
  return im;
}

double detailTransferMaxDiff(const Image<double>& a, const Image<double>& b, std::size_t margin) {
  double m = 0;
  for (std::size_t y = margin; y + margin < a.height(); ++y)
    for (std::size_t x = margin; x + margin < a.width(); ++x) m = std::max(m, std::abs(a(x, y) - b(x, y)));
  return m;
}

}  // namespace

TEST_CASE("shadingRatio: a constant image has ratio 1; zero blur gives 1, not NaN", "[image][detail_transfer]") {
  const Image<float> c(40, 30, 3, 0.37f);
  const auto r = shadingRatio(c, 3.0);
  for (float v : r.pixels()) REQUIRE(v == Approx(1.0f).epsilon(1e-5));
  const auto z = shadingRatio(Image<float>(20, 20, 1, 0.0f), 2.0);
  for (float v : z.pixels()) REQUIRE(v == 1.0f);
  CHECK_THROWS_AS(shadingRatio(c, 0.0), InvalidArgument);
  CHECK_THROWS_AS(shadingRatio(Image<float>(), 1.0), InvalidArgument);
  Image<float> n(10, 10, 1, 1.0f);
  n(2, 2) = std::nanf("");
  CHECK_THROWS_AS(shadingRatio(n, 1.0), InvalidArgument);
}

TEST_CASE("detailTransfer: B's low frequencies and A's high frequencies", "[image][detail_transfer]") {
  const std::size_t W = 128, H = 96;
  const double sigma = 6.0;
  // A: a different smooth base times fine detail; B: smooth only
  Image<double> A = detailTransferPattern(W, H, false, true);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) A(x, y) *= 0.5 + 0.3 * double(x) / double(W);
  const Image<double> B = detailTransferPattern(W, H, true, false);
  const Image<double> T = detailTransfer(A, B, sigma);
  // low frequencies: T's are blur_sigma(B)'s (compared after a further 2 sigma low-pass)
  const double lowErr = detailTransferMaxDiff(gaussianBlur(T, 2 * sigma), gaussianBlur(gaussianBlur(B, sigma), 2 * sigma),
                                              4 * std::size_t(sigma));
  CHECK(lowErr < 0.002);
  // and within B's own curvature error of B's (a smooth B changes little under blur_sigma)
  CHECK(detailTransferMaxDiff(gaussianBlur(T, 2 * sigma), gaussianBlur(B, 2 * sigma), 4 * std::size_t(sigma)) < 0.03);
  // high frequencies: the fine-scale ratio T / blur_2(T) ~ A / blur_2(A) (numpy measured 0.012)
  const auto rT = shadingRatio(T, 2.0), rA = shadingRatio(A, 2.0);
  const double highErr = detailTransferMaxDiff(rT, rA, 4 * std::size_t(sigma));
  CHECK(highErr < 0.02);
  // and the detail is really there (not a trivially smooth output): ratio spread ~ 0.2
  double lo = 1e9, hi = -1e9;
  for (double v : rT.pixels()) lo = std::min(lo, v), hi = std::max(hi, v);
  CHECK(hi - lo > 0.3);
  // shape checks
  CHECK_THROWS_AS(detailTransfer(Image<double>(10, 10, 1, 1.0), Image<double>(11, 10, 1, 1.0), 1.0), InvalidArgument);
  CHECK(detailTransfer(Image<double>(10, 10, 1, 1.0), Image<double>(10, 10, 3, 0.5), 1.0).channels() == 3);
}

TEST_CASE("shadingRatio: matches numpy/scipy gaussian_filter (mode reflect, truncate 4)", "[image][detail_transfer]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  Random rng(4);
  Image<double> im(50, 40, 1);
  for (double& v : im.pixels()) v = 0.2 + rng.uniform();
  const std::string in = morphage_test::tmpPath("detail_transfer_in.npy"), out = morphage_test::tmpPath("detail_transfer_ref.npy");
  writeNpy(in, im.data(), {40, 50});
  const std::string cmd = "\"" + morphage_test::python() + "\" -c \"import numpy as np; from scipy.ndimage import gaussian_filter as g; "
                          "a=np.load('" + in + "'); np.save('" + out + "', a/g(a, 2.5, mode='reflect', truncate=4.0))\"";
  REQUIRE(morphage_test::run(cmd) == 0);
  const auto ref = readNpy(out).toVector<double>();
  const auto r = shadingRatio(im, 2.5);
  REQUIRE(ref.size() == r.size());
  double m = 0;
  for (std::size_t i = 0; i < ref.size(); ++i) m = std::max(m, std::abs(ref[i] - r.pixels()[i]));
  CHECK(m < 1e-9);
}
