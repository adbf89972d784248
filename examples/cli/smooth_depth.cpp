// `morphage smooth-depth`: mean curvature flow of a depth map with missing data (thesis 2.2.1).
#include <morphage/io/npy.hpp>
#include <morphage/registration/mean_curvature_flow.hpp>

#include <cmath>
#include <cstdio>
#include <string>

#include "command.hpp"
#include "progress_bar.hpp"

namespace morphage_cli {
namespace {

/// Reads a 2-D .npy of any supported dtype (numpy bool masks included).
morphage::NpyArray readNpy2D(const std::string& path) {
  morphage::NpyArray a = morphage::readNpy(path);
  if (a.shape.size() != 2) throw morphage::InvalidArgument(path + ": expected a 2-D array (H x W), got shape " + a.shapeString());
  return a;
}

void run(const std::string& in, const std::string& maskPath, int iterations, double step, double spacing, const std::string& out) {
  const auto D = readNpy2D(in);
  const auto M = readNpy2D(maskPath);
  if (M.shape != D.shape)
    throw morphage::InvalidArgument(maskPath + ": mask shape " + M.shapeString() + " differs from the depth map's " + D.shapeString());
  const std::size_t H = D.shape[0], W = D.shape[1];
  const std::vector<double> d = D.toVector<double>();
  const std::vector<double> m = M.toVector<double>();
  morphage::Image<double> depth(W, H, 1, 0.0);
  morphage::Image<std::uint8_t> mask(W, H, 1, 0);
  std::size_t missing = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    depth.pixels()[i] = d[i];
    // non-finite depths count as missing whatever the mask says
    mask.pixels()[i] = (m[i] != 0 && std::isfinite(d[i])) ? 1 : 0;
    missing += mask.pixels()[i] ? 0 : 1;
  }
  morphage::MeanCurvatureFlowOptions o;
  o.iterations = iterations;
  o.step = step;
  o.spacing = spacing;
  morphage::MeanCurvatureFlowReport rep;
  {
    ProgressBar bar("smooth-depth");
    rep = morphage::meanCurvatureFlow(depth.view(), morphage::ImageView<const std::uint8_t>(mask.view()), o, bar.callback());
  }
  std::vector<double> res(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) res[i] = mask.pixels()[i] ? depth.pixels()[i] : d[i];
  if (D.type == morphage::NpyType::Float32) {
    std::vector<float> f(res.begin(), res.end());
    morphage::writeNpy(out, f.data(), {H, W});
  } else {
    morphage::writeNpy(out, res.data(), {H, W});
  }
  std::fprintf(stderr, "smooth-depth: %zux%zu, %zu missing, %d steps of %g, %ld CG iterations, max residual %.2g\n", W, H, missing,
               rep.iterations, step, rep.cgIterations, rep.maxResidual);
}

void setup(CLI::App& app) {
  auto* c = app.add_subcommand("smooth-depth", "Mean curvature flow of a depth map (H x W .npy) with a validity mask");
  auto in = std::make_shared<std::string>();
  auto mask = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto iterations = std::make_shared<int>(100);
  auto step = std::make_shared<double>(0.02);
  auto spacing = std::make_shared<double>(1.0);
  c->add_option("--in", *in, "depth map, H x W float32/float64 .npy")->required();
  c->add_option("--mask", *mask, "validity mask, H x W .npy (nonzero = valid; bool/uint8/int/float)")->required();
  c->add_option("--iterations", *iterations, "time steps")->capture_default_str();
  c->add_option("--step", *step, "time step")->capture_default_str();
  c->add_option("--spacing", *spacing, "grid spacing in depth units")->capture_default_str();
  c->add_option("--out", *out, "smoothed depth map (.npy, the input's float type; missing entries copied)")->required();
  c->callback([=] { run(*in, *mask, *iterations, *step, *spacing, *out); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setup);

}  // namespace morphage_cli
