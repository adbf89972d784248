// `morphage quilt`: texture synthesis by image quilting (Efros and Freeman 2001; thesis 5.6).
// .png/.jpg (8 or 16 bit, scaled to [0, 1]) or .npy (H x W or H x W x C, any float/int type) in;
// .png (16 bit when the input was a 16-bit PNG, else 8 bit; values clamped to [0, 1]) or .npy
// (float32, the input's layout) out.
#include <morphage/image/image_quilting.hpp>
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
#include "progress_bar.hpp"

namespace morphage_cli {

namespace {

void quiltRun(const std::string& input, const std::string& size, int patch, int overlap, double tolerance,
              std::uint64_t seed, int searchLevels, int refine, bool noCut, const std::string& out) {
  const auto sz = parseSize(size, 2, "--size");
  const std::string oext = lowerExtension(out);
  if (oext != ".png" && oext != ".npy") throw morphage_cli::OptionError("--out must end in .png or .npy, got " + out);
  morphage::OutputSet::checkWritable(out);
  if (patch < 1 || patch > 4096) throw morphage_cli::OptionError("--patch must be in 1..4096, got " + std::to_string(patch));
  if (overlap < 0 || overlap >= patch)
    throw morphage_cli::OptionError("--overlap must be in 0..patch-1, got " + std::to_string(overlap) + " with --patch " +
                                    std::to_string(patch));
  if (refine < 1 || refine > 100000) throw morphage_cli::OptionError("--refine must be in 1..100000, got " + std::to_string(refine));
  morphage::ImageQuiltingOptions o;
  o.patchSize = std::size_t(patch);
  o.overlap = std::size_t(overlap);
  o.tolerance = tolerance;
  o.seed = seed;
  o.boundaryCut = !noCut;
  o.refineCandidates = std::size_t(refine);
  if (searchLevels < 0) {  // automatic: 4x coarse-to-fine where the patch allows it, else exhaustive
    o.searchLevels = (patch % 4 == 0 && overlap >= 4) ? 2 : 0;
  } else {
    if (searchLevels > 4) throw morphage_cli::OptionError("--search-levels must be in 0..4, got " + std::to_string(searchLevels));
    o.searchLevels = std::size_t(searchLevels);
  }
  requireMemory(4.0 * 3.0 * double(sz[0]) * double(sz[1]) * 4.0 + floatImageFileSize(input).readBytes, "quilt " + size);
  const FloatImageFile in = readFloatImageFile(input);
  requireMemory(4.0 * 3.0 * double(sz[0]) * double(sz[1]) * double(in.image.channels()), "quilt " + size);
  ProgressBar bar("quilt");
  o.progress = bar.callback();
  const auto t0 = std::chrono::steady_clock::now();
  const morphage::Image<float> q = morphage::imageQuilting(in.image, std::size_t(sz[0]), std::size_t(sz[1]), o);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bar.finish();
  morphage::OutputSet files;
  files.addBytes(out, encodeFloatImageFile(out, q, in.sixteen, in.npy2d));
  files.commit();
  std::fprintf(stderr, "quilt: %zux%zux%zu -> %dx%d, patch %d overlap %d, search %s, %.3f s\n", in.image.width(),
                 in.image.height(), in.image.channels(), sz[0], sz[1], patch, overlap,
                 o.searchLevels ? ("coarse-to-fine x" + std::to_string(1 << o.searchLevels)).c_str() : "exhaustive", secs);
}

void quiltSetup(CLI::App& app) {
  auto* c = app.add_subcommand("quilt", "Texture synthesis by image quilting (Efros and Freeman 2001)");
  auto input = std::make_shared<std::string>();
  auto size = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto patch = std::make_shared<int>(32);
  auto overlap = std::make_shared<int>(8);
  auto tol = std::make_shared<double>(0.1);
  auto seed = std::make_shared<std::uint64_t>(1);
  auto levels = std::make_shared<int>(-1);
  auto refine = std::make_shared<int>(16);
  auto noCut = std::make_shared<bool>(false);
  c->add_option("--input", *input, "input texture (.png, .jpg, .npy)")->required();
  c->add_option("--size", *size, "output WxH")->required();
  c->add_option("--patch", *patch, "patch side in pixels")->capture_default_str();
  c->add_option("--overlap", *overlap, "overlap in pixels")->capture_default_str();
  c->add_option("--tolerance", *tol, "candidates within (1 + tolerance) x the best error")->capture_default_str();
  c->add_option("--seed", *seed, "random seed")->capture_default_str();
  c->add_option("--search-levels", *levels,
                "0 exhaustive SSD; L: coarse search at 1/2^L then exact refinement; default: 2 when patch % 4 == 0 and "
                "overlap >= 4, else 0");
  c->add_option("--refine", *refine, "coarse candidates refined at full resolution")->capture_default_str();
  c->add_flag("--no-cut", *noCut, "paste whole patches (no minimum-error boundary cut)");
  c->add_option("--out", *out, "output .png or .npy")->required();
  c->callback([=] { quiltRun(*input, *size, *patch, *overlap, *tol, *seed, *levels, *refine, *noCut, *out); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(quiltSetup);

}  // namespace morphage_cli
