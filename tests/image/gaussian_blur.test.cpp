// Tests for image/gaussian_blur.hpp against a brute-force 2-D convolution written here with its
// own border rules, and scipy.ndimage.gaussian_filter as a peer.
#include <catch2/catch.hpp>

#include <morphage/image/gaussian_blur.hpp>
#include <morphage/io/npy.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <vector>

#include "support/test_support.hpp"

namespace {

// reflect by repeated mirroring (independent of the library's modulo formula)
long long gblurTestReflect(long long i, long long n) {
  while (i < 0 || i >= n) i = i < 0 ? -i - 1 : 2 * n - 1 - i;
  return i;
}

std::vector<double> gblurTestKernel(double s) {
  const int r = std::max(1, int(std::ceil(4 * s)));
  std::vector<double> k;
  double sum = 0;
  for (int i = -r; i <= r; ++i) k.push_back(std::exp(-0.5 * i * i / (s * s))), sum += k.back();
  for (auto& v : k) v /= sum;
  return k;
}

// brute-force 2-D sum of the outer-product kernel
double gblurTestBrute(const morphage::Image<double>& im, long long x, long long y, std::size_t c, double s,
                      morphage::BlurBorder b) {
  const auto k = gblurTestKernel(s);
  const long long r = (long long)k.size() / 2, W = (long long)im.width(), H = (long long)im.height();
  double acc = 0, wsum = 0;
  for (long long j = -r; j <= r; ++j)
    for (long long i = -r; i <= r; ++i) {
      long long xx = x + i, yy = y + j;
      const double w = k[std::size_t(i + r)] * k[std::size_t(j + r)];
      const bool in = xx >= 0 && yy >= 0 && xx < W && yy < H;
      if (!in) {
        if (b == morphage::BlurBorder::Zero || b == morphage::BlurBorder::Normalize) continue;
        if (b == morphage::BlurBorder::Reflect) xx = gblurTestReflect(xx, W), yy = gblurTestReflect(yy, H);
        else xx = std::min(std::max(xx, 0LL), W - 1), yy = std::min(std::max(yy, 0LL), H - 1);
      }
      acc += w * im(std::size_t(xx), std::size_t(yy), c);
      wsum += w;
    }
  return b == morphage::BlurBorder::Normalize ? acc / wsum : acc;
}

morphage::Image<double> gblurTestImage(std::size_t W, std::size_t H, std::size_t C) {
  morphage::Image<double> im(W, H, C);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x)
      for (std::size_t c = 0; c < C; ++c)
        im(x, y, c) = std::sin(0.37 * x + 1.3 * c) * std::cos(0.21 * y) + ((x * 7 + y * 13 + c) % 5) * 0.1 + (x > W / 2 ? 1.0 : 0.0);
  return im;
}

}  // namespace

TEST_CASE("gaussianBlur matches a brute-force 2-D convolution for every border rule", "[image][gaussian_blur]") {
  const auto im = gblurTestImage(23, 17, 2);
  for (double s : {0.6, 1.7, 3.0, 9.0}) {  // 9: kernel radius larger than the image
    for (auto b : {morphage::BlurBorder::Reflect, morphage::BlurBorder::Replicate, morphage::BlurBorder::Zero,
                   morphage::BlurBorder::Normalize}) {
      const auto out = morphage::gaussianBlur(im, s, b);
      double maxErr = 0;
      for (std::size_t y = 0; y < im.height(); ++y)
        for (std::size_t x = 0; x < im.width(); ++x)
          for (std::size_t c = 0; c < 2; ++c)
            maxErr = std::max(maxErr, std::abs(out(x, y, c) - gblurTestBrute(im, (long long)x, (long long)y, c, s, b)));
      INFO("sigma " << s << " border " << int(b));
      CHECK(maxErr < 1e-12);
    }
  }
}

TEST_CASE("gaussianBlur in float, in place, sigma 0 and constants", "[image][gaussian_blur]") {
  morphage::Image<float> f(31, 9, 3, 0.25f);
  morphage::gaussianBlur(morphage::ImageView<const float>(f.view()), f.view(), 2.5, morphage::BlurBorder::Reflect);
  for (float v : f.pixels()) CHECK(v == Approx(0.25f).epsilon(1e-5));
  const auto im = gblurTestImage(12, 10, 1);
  const auto same = morphage::gaussianBlur(im, 0.0);
  CHECK(same.pixels() == im.pixels());
  CHECK_THROWS_AS(morphage::gaussianBlur(im, -1.0), morphage::InvalidArgument);
  morphage::Image<double> wrong(3, 3, 1);
  CHECK_THROWS_AS(morphage::gaussianBlur(im.view(), wrong.view(), 1.0), morphage::InvalidArgument);
}

TEST_CASE("gaussianBlur agrees with scipy.ndimage.gaussian_filter (reflect)", "[image][gaussian_blur]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  const auto im = gblurTestImage(40, 30, 1);
  const std::string in = morphage_test::tmpPath("gblur_in.npy"), outp = morphage_test::tmpPath("gblur_scipy.npy");
  morphage::writeNpy(in, im.data(), {30, 40});
  const std::string py = morphage_test::tmpPath("gblur_peer.py");
  morphage_test::writeTestFile(py, "import numpy as np, scipy.ndimage as nd, sys\n"
                                   "a=np.load(sys.argv[1]); np.save(sys.argv[2], nd.gaussian_filter(a, 2.0, mode='reflect', truncate=4.0))\n");
  REQUIRE(morphage_test::run(morphage_test::python() + " " + py + " " + in + " " + outp) == 0);
  const auto ref = morphage::readNpyMatrix<double>(outp);
  const auto out = morphage::gaussianBlur(im, 2.0, morphage::BlurBorder::Reflect);
  double maxErr = 0;
  for (std::size_t y = 0; y < 30; ++y)
    for (std::size_t x = 0; x < 40; ++x) maxErr = std::max(maxErr, std::abs(out(x, y) - ref(Eigen::Index(y), Eigen::Index(x))));
  CHECK(maxErr < 1e-12);
}

TEST_CASE("gaussianBlurByLabel is a normalised convolution per region; the coarse grid approximates it", "[image][gaussian_blur]") {
  const std::size_t W = 96, H = 80;
  morphage::Image<double> im(W, H, 2);
  morphage::Image<std::int32_t> lab(W, H, 1, -1);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) {
      const double dx = double(x) - 40, dy = double(y) - 40;
      const int l = dx * dx + dy * dy < 30 * 30 ? (x < 40 ? 0 : 2) : (x > 90 ? -1 : 1);
      lab(x, y) = l;
      im(x, y, 0) = 10.0 * l + std::sin(0.05 * x) + 0.02 * y;
      im(x, y, 1) = -3.0 * l + std::cos(0.04 * y);
    }
  const double s = 5.0;
  const auto ex = morphage::gaussianBlurByLabel(im.view(), morphage::ImageView<const std::int32_t>(lab.view()), s);
  const auto k = gblurTestKernel(s);
  const long long r = (long long)k.size() / 2;
  double maxErr = 0;
  for (std::size_t y = 0; y < H; y += 3)
    for (std::size_t x = 0; x < W; x += 3) {
      const int l = lab(x, y);
      if (l < 0) {
        CHECK(ex(x, y, 0) == 0.0);
        continue;
      }
      double a = 0, m = 0;
      for (long long j = -r; j <= r; ++j)
        for (long long i = -r; i <= r; ++i) {
          const long long xx = (long long)x + i, yy = (long long)y + j;
          if (xx < 0 || yy < 0 || xx >= (long long)W || yy >= (long long)H || lab(std::size_t(xx), std::size_t(yy)) != l) continue;
          const double w = k[std::size_t(i + r)] * k[std::size_t(j + r)];
          a += w * im(std::size_t(xx), std::size_t(yy), 0), m += w;
        }
      maxErr = std::max(maxErr, std::abs(ex(x, y, 0) - a / m));
    }
  CHECK(maxErr < 1e-10);
  // coarse grid on a bigger sigma: no leakage between regions (values stay inside the region's
  // range) and close to the exact result
  const double s2 = 12.0;
  const auto ex2 = morphage::gaussianBlurByLabel(im.view(), morphage::ImageView<const std::int32_t>(lab.view()), s2);
  const auto cg = morphage::gaussianBlurByLabel(im.view(), morphage::ImageView<const std::int32_t>(lab.view()), s2, morphage::BlurMethod::CoarseGrid);
  double maxDiff = 0;
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) {
      const int l = lab(x, y);
      if (l < 0) continue;
      CHECK(std::abs(cg(x, y, 0) - 10.0 * l) < 2.7);  // region means differ by 10: leakage would show
      maxDiff = std::max(maxDiff, std::abs(cg(x, y, 0) - ex2(x, y, 0)));
    }
  INFO("coarse-grid vs exact max difference " << maxDiff);
  CHECK(maxDiff < 0.1);  // the smooth part has amplitude ~2.6
  morphage::Image<std::uint8_t> mask(W, H, 1, 0);
  for (std::size_t y = 0; y < H; ++y)
    for (std::size_t x = 0; x < W; ++x) mask(x, y) = lab(x, y) == 1;
  const auto mk = morphage::gaussianBlurMasked(im.view(), morphage::ImageView<const std::uint8_t>(mask.view()), s);
  for (std::size_t y = 0; y < H; y += 7)
    for (std::size_t x = 0; x < W; x += 7)
      if (lab(x, y) == 1) CHECK(mk(x, y, 1) == Approx(ex(x, y, 1)).margin(1e-12));
  // In place: the same values bit for bit, every method and sigma (0, exact, coarse grid), and
  // unlabelled pixels zeroed; a label image without any region zeroes everything.
  const morphage::ImageView<const std::int32_t> labels(lab.view());
  for (const double sg : {0.0, 1.5, 5.0, 12.0})
    for (const auto method : {morphage::BlurMethod::Exact, morphage::BlurMethod::CoarseGrid}) {
      INFO("sigma " << sg << ", method " << int(method));
      const auto ref = morphage::gaussianBlurByLabel(im.view(), labels, sg, method);
      morphage::Image<double> in = im;
      morphage::gaussianBlurByLabelInPlace(in.view(), labels, sg, method);
      std::size_t differing = 0;
      for (std::size_t i = 0; i < in.size(); ++i) differing += in.data()[i] != ref.data()[i] ? 1 : 0;
      CHECK(differing == 0);
    }
  morphage::Image<std::int32_t> none(W, H, 1, -1);
  morphage::Image<double> in = im;
  morphage::gaussianBlurByLabelInPlace(in.view(), morphage::ImageView<const std::int32_t>(none.view()), 5.0);
  CHECK(*std::max_element(in.data(), in.data() + in.size()) == 0.0);
  CHECK(*std::min_element(in.data(), in.data() + in.size()) == 0.0);
}
