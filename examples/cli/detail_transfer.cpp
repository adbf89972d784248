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
#include "float_image_file.hpp"

namespace morphage_cli {

namespace {

void detailRun(const std::string& source, const std::string& target, double sigma, const std::string& out) {
  const std::string oext = lowerExtension(out);
  if (oext != ".png" && oext != ".npy") throw morphage_cli::OptionError("--out must end in .png or .npy, got " + out);
  morphage::OutputSet::checkWritable(out);
  if (!(std::isfinite(sigma) && sigma > 0 && sigma <= 10000))
    throw morphage_cli::OptionError("--sigma must be in (0, 10000] pixels, got " + std::to_string(sigma));
  // From the headers, before anything is decoded: both inputs, the blurred copies and the result.
  const FloatImageFileSize sa = floatImageFileSize(source), sb = floatImageFileSize(target);
  requireMemory(sa.readBytes + sb.readBytes + 4.0 * 4.0 * sb.samples, "detail-transfer");
  const FloatImageFile a = readFloatImageFile(source);
  const FloatImageFile b = readFloatImageFile(target);
  const auto t0 = std::chrono::steady_clock::now();
  const morphage::Image<float> c = morphage::detailTransfer(a.image, b.image, sigma);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  morphage::OutputSet files;
  files.addBytes(out, encodeFloatImageFile(out, c, b.sixteen, b.npy2d));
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
