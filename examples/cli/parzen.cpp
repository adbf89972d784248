// `morphage parzen`: the wrinkle occurrence density (thesis 5.2.3) on a W x H x A grid from
// labeled curves (K equidistant points per curve) or from rows (u, v, phi radians) of an .npy.
#include <morphage/io/npy.hpp>
#include <morphage/wrinkle/io/labeled_curves_json.hpp>
#include <morphage/wrinkle/parzen_map3d.hpp>

#include <chrono>
#include <cstdio>
#include <string>

#include "command.hpp"
#include "common.hpp"
#include "progress_bar.hpp"

namespace morphage_cli {


namespace {

void run(const std::string& curves, int pointsPerCurve, const std::string& points, const std::string& size,
         double sigmaS, double sigmaPhi, bool exact, const std::string& out) {
  const auto sz = parseSize(size, 3, "--size");
  morphage::OutputSet::checkWritable(out);
  if (pointsPerCurve < 2 || pointsPerCurve > 100000)
    throw morphage_cli::OptionError("--points-per-curve must be in 2..100000, got " + std::to_string(pointsPerCurve));
  // The map (float) and the fast path's lattice and convolution buffers (about three maps).
  const double cells = double(sz[0]) * double(sz[1]) * double(sz[2]);
  requireMemory(4.0 * 4.0 * cells, "parzen " + size);
  std::vector<morphage::ParzenMap3D<float>::Sample> samples;
  if (!curves.empty()) {
    const morphage::LabeledCurveSet set = morphage::readLabeledCurves(curves);
    if (set.width > sz[0] || set.height > sz[1])
      std::fprintf(stderr, "parzen: warning: the curves' texture is %dx%d, the grid %dx%d: curves beyond the grid only "
                   "contribute their kernels' tails\n", set.width, set.height, sz[0], sz[1]);
    requireMemory(24.0 * double(set.numWrinkles()) * pointsPerCurve, "parzen samples");
    samples = morphage::occurrenceSamples(set, pointsPerCurve);
  } else {
    const auto X = morphage::readNpyMatrix<double>(points);
    if (X.rows() > 0 && X.cols() != 3)
      throw morphage::InvalidArgument(points + ": expected rows (u, v, phi), got " + std::to_string(X.cols()) + " columns");
    samples.resize(std::size_t(X.rows()));
    for (Eigen::Index i = 0; i < X.rows(); ++i) samples[std::size_t(i)] = {X(i, 0), X(i, 1), X(i, 2)};
  }
  ProgressBar bar("parzen");
  const auto t0 = std::chrono::steady_clock::now();
  const auto map = morphage::ParzenMap3D<float>::build(
      samples, sz[0], sz[1], sz[2], sigmaS, sigmaPhi,
      exact ? morphage::ParzenMap3D<float>::Method::Exact : morphage::ParzenMap3D<float>::Method::Fast, bar.callback());
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  bar.finish();
  morphage::writeNpy(out, map.data().data(), {std::size_t(sz[0]), std::size_t(sz[1]), std::size_t(sz[2])});
  std::fprintf(stderr, "parzen: %zu points (x2 mirrored) -> %dx%dx%d in %.3f s (%s", samples.size(), sz[0], sz[1],
               sz[2], secs, map.usedExact() ? (exact ? "exact" : "exact: the fast path cannot meet its bound here") : "fast");
  const double bound = morphage::ParzenMap3D<float>::fastErrorBound(sigmaS, map.fastSpacing(), sigmaPhi);
  if (map.usedExact()) std::fprintf(stderr, ", error bound %.1e of the maximum", bound);
  else std::fprintf(stderr, ", lattice spacing %d, error bound %.1e of the maximum", map.fastSpacing(), bound);
  std::fprintf(stderr, ")\n");
}

void setup(CLI::App& app) {
  auto* c = app.add_subcommand("parzen", "Wrinkle occurrence density on a W x H x A grid (index order [i][j][l])");
  auto curves = std::make_shared<std::string>();
  auto points = std::make_shared<std::string>();
  auto size = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto k = std::make_shared<int>(50);
  auto sigmaS = std::make_shared<double>(10.0);
  auto sigmaPhi = std::make_shared<double>(2.0);
  auto exact = std::make_shared<bool>(false);
  auto* oc = c->add_option("--curves", *curves, "labeled curves JSON");
  auto* op = c->add_option("--points", *points, "rows (u, v, phi in radians) as .npy");
  oc->excludes(op);
  c->add_option("--points-per-curve", *k, "equidistant points per curve")->capture_default_str()->needs(oc);
  c->add_option("--size", *size, "grid WxHxA")->required();
  c->add_option("--sigma-s", *sigmaS, "spatial sigma in pixels")->required();
  c->add_option("--sigma-phi", *sigmaPhi, "angle sigma in bins of pi/A")->required();
  c->add_flag("--exact", *exact, "evaluate the formula per cell (slow reference)");
  c->add_option("--out", *out, "output .npy (float32, W x H x A)")->required();
  c->callback([=] {
    if (curves->empty() == points->empty()) throw morphage_cli::OptionError("parzen: give exactly one of --curves or --points");
    run(*curves, *k, *points, *size, *sigmaS, *sigmaPhi, *exact, *out);
  });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setup);

}  // namespace morphage_cli
