// `morphage bspline`: multilevel cubic B-spline approximation (Lee, Wolberg, Shin) of rows
// (u, v, value) on [0, W] x [0, H], evaluated on the W x H pixel centres (index [i][j]).
#include <morphage/io/npy.hpp>
#include <morphage/wrinkle/bspline_scattered_approx.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "command.hpp"
#include "common.hpp"

namespace morphage_cli {


namespace {

void run(const std::string& points, const std::string& size, int levels, int order, const std::string& out) {
  if (order != 3) throw morphage_cli::OptionError("--order " + std::to_string(order) + ": only cubic (3) is implemented");
  const auto sz = parseSize(size, 2, "--size");
  if (levels < 1 || levels > 30) throw morphage_cli::OptionError("--levels must be in 1..30, got " + std::to_string(levels));
  morphage::OutputSet::checkWritable(out);
  {
    // Output grid (double), the finest control lattice (spans0 * 2^(levels-1) + 3 per side,
    // numerator, denominator and the sum of levels) and the points.
    const int mn = std::min(sz[0], sz[1]);
    const double fine = std::ldexp(1.0, levels - 1);
    const double lattice = (double(sz[0]) / mn * fine + 3) * (double(sz[1]) / mn * fine + 3);
    const auto h = morphage::readNpyHeader(points);
    requireMemory(8.0 * double(sz[0]) * double(sz[1]) + 3 * 8.0 * lattice + 2 * double(h.numElements) * 8.0,
                  "bspline " + size + " with " + std::to_string(levels) + " levels");
  }
  const auto X = morphage::readNpyMatrix<double>(points);
  if (X.cols() != 3)
    throw morphage::InvalidArgument(points + ": expected rows (u, v, value), got " + std::to_string(X.cols()) + " columns");
  if (X.rows() == 0) throw morphage::InvalidArgument(points + ": no points");
  const int mn = std::min(sz[0], sz[1]);
  // Level 0: one span along the shorter side, proportionally more along the longer (as LWS).
  const std::array<int, 2> spans0 = {std::max(1, int(std::lround(double(sz[0]) / mn))),
                                     std::max(1, int(std::lround(double(sz[1]) / mn)))};
  morphage::BSplineScatteredApprox<2, 1, double> bs({0.0, 0.0}, {double(sz[0]), double(sz[1])}, spans0, levels);
  const auto rep = bs.fit(X.leftCols(2), X.rightCols(1));
  const std::vector<double> grid = bs.evaluateGrid({sz[0], sz[1]}, {0.5, 0.5}, {1.0, 1.0});
  morphage::writeNpy(out, grid.data(), {std::size_t(sz[0]), std::size_t(sz[1])});
  std::fprintf(stderr, "bspline: %ld points, %d levels (final lattice %dx%d spans), rms residual %.4g\n", long(X.rows()),
               levels, rep.finalSpans[0], rep.finalSpans[1], rep.rmsPerLevel.back());
}

void setup(CLI::App& app) {
  auto* c = app.add_subcommand("bspline", "Multilevel B-spline scattered data approximation onto a W x H grid");
  auto points = std::make_shared<std::string>();
  auto size = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto levels = std::make_shared<int>(1);
  auto order = std::make_shared<int>(3);
  c->add_option("--points", *points, "rows (u, v, value) as .npy")->required();
  c->add_option("--size", *size, "domain and grid WxH")->required();
  c->add_option("--levels", *levels, "number of levels (spans double per level)")->required();
  c->add_option("--order", *order, "B-spline order (3 = cubic)")->capture_default_str();
  c->add_option("--out", *out, "output .npy (float64, W x H)")->required();
  c->callback([=] { run(*points, *size, *levels, *order, *out); });
}

}  // namespace

MORPHAGE_CLI_COMMAND(setup);

}  // namespace morphage_cli
