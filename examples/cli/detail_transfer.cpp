// `morphage detail-transfer`: the fine shading of --source on the low frequencies of --target
// (thesis 5.5.1): C = A / blur_sigma(A) * blur_sigma(B), Gaussian blur with mirrored borders,
// ratio 1 where blur(A) ~ 0. Inputs .png/.jpg (8 or 16 bit, scaled to [0, 1]) or .npy (H x W or
// H x W x C); the source has 1 channel or the target's count. Output .png (16 bit when the
// target was a 16-bit PNG; clamped to [0, 1]) or .npy (float32).
#include <morphage/image/detail_transfer.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/npy.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>

#include "command.hpp"
#include "common.hpp"

namespace morphage_cli {

namespace {

struct DetailLoaded {
  morphage::Image<float> image;
  bool sixteen = false;  // a 16-bit PNG
  bool npy2d = false;    // an H x W .npy
};

DetailLoaded detailRead(const std::string& path) {
  DetailLoaded r;
  const std::string ext = lowerExtension(path);
  if (ext == ".npy") {
    const morphage::NpyArray a = morphage::readNpy(path);
    if (a.shape.size() != 2 && a.shape.size() != 3)
      throw morphage::InvalidArgument(path + ": expected an H x W or H x W x C array, got shape " + a.shapeString());
    const std::size_t H = a.shape[0], W = a.shape[1], C = a.shape.size() == 3 ? a.shape[2] : 1;
    if (C == 0 || C > 64) throw morphage::InvalidArgument(path + ": channel count must be 1..64, got " + std::to_string(C));
    r.npy2d = a.shape.size() == 2;
    const std::vector<float> v = a.toVector<float>();
    r.image = morphage::Image<float>(W, H, C);
    std::copy(v.begin(), v.end(), r.image.data());
    return r;
  }
  if (ext != ".png" && ext != ".jpg" && ext != ".jpeg")
    throw morphage::InvalidArgument(path + ": input must be .png, .jpg or .npy");
  const morphage::ImageInfo info = morphage::readImageInfo(path);
  r.sixteen = info.format == "png" && info.bitDepth == 16;
  if (r.sixteen) {
    const auto im = morphage::readImage16(path);
    r.image = morphage::Image<float>(im.width(), im.height(), im.channels());
    for (std::size_t i = 0; i < im.size(); ++i) r.image.pixels()[i] = float(im.pixels()[i]) / 65535.0f;
  } else {
    const auto im = morphage::readImage(path);
    r.image = morphage::Image<float>(im.width(), im.height(), im.channels());
    for (std::size_t i = 0; i < im.size(); ++i) r.image.pixels()[i] = float(im.pixels()[i]) / 255.0f;
  }
  return r;
}

std::string detailEncode(const std::string& out, const morphage::Image<float>& img, bool sixteen, bool npy2d) {
  const std::string ext = lowerExtension(out);
  if (ext == ".npy") {
    if (npy2d && img.channels() == 1) return morphage::encodeNpy(img.data(), {img.height(), img.width()});
    return morphage::encodeNpy(img.data(), {img.height(), img.width(), img.channels()});
  }
  if (img.channels() > 4)
    throw morphage::InvalidArgument(out + ": a PNG holds 1..4 channels, the image has " + std::to_string(img.channels()) +
                                    " (write .npy)");
  auto quantise = [&](auto tag) {
    using T = decltype(tag);
    const double full = double(std::numeric_limits<T>::max());
    morphage::Image<T> q(img.width(), img.height(), img.channels());
    for (std::size_t i = 0; i < q.size(); ++i)
      q.pixels()[i] = T(std::lround(std::min(1.0, std::max(0.0, double(img.pixels()[i]))) * full));
    return q;
  };
  if (sixteen) return morphage::encodePNG(morphage::ImageView<const std::uint16_t>(quantise(std::uint16_t()).view()));
  return morphage::encodePNG(morphage::ImageView<const std::uint8_t>(quantise(std::uint8_t()).view()));
}

void detailRun(const std::string& source, const std::string& target, double sigma, const std::string& out) {
  const std::string oext = lowerExtension(out);
  if (oext != ".png" && oext != ".npy") throw morphage::InvalidArgument("--out must end in .png or .npy, got " + out);
  morphage::AtomicFileSet::checkWritable(out);
  if (!(std::isfinite(sigma) && sigma > 0 && sigma <= 10000))
    throw morphage::InvalidArgument("--sigma must be in (0, 10000] pixels, got " + std::to_string(sigma));
  const DetailLoaded a = detailRead(source);
  const DetailLoaded b = detailRead(target);
  requireMemory(4.0 * 4.0 * double(b.image.size()), "detail-transfer");
  const auto t0 = std::chrono::steady_clock::now();
  const morphage::Image<float> c = morphage::detailTransfer(a.image, b.image, sigma);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  morphage::AtomicFileSet files;
  files.addBytes(out, detailEncode(out, c, b.sixteen, b.npy2d));
  files.commit();
  std::fprintf(stderr, "detail-transfer: %zux%zux%zu, sigma %g, %.3f s\n", c.width(), c.height(), c.channels(), sigma, secs);
}

void detailSetup(CLI::App& app) {
  auto* c = app.add_subcommand("detail-transfer", "Shading ratio of --source times the blurred --target (thesis 5.5.1)");
  auto source = std::make_shared<std::string>();
  auto target = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto sigma = std::make_shared<double>(0.0);
  c->add_option("--source", *source, "image whose fine detail is transferred (.png, .jpg, .npy)")->required();
  c->add_option("--target", *target, "image giving the low frequencies (same size)")->required();
  c->add_option("--sigma", *sigma, "Gaussian sigma in pixels")->required();
  c->add_option("--out", *out, "output .png or .npy")->required();
  c->callback([=] { detailRun(*source, *target, *sigma, *out); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(detailSetup);

}  // namespace morphage_cli
