// Grid search for nu-SVR attribute regression with 10-fold cross-validation (thesis 4.2.1,
// Figure 4.1): for four attributes (sex, weight, height, age) of a SYNTHETIC population
// (coefficients ~ N(0, I) over 30 model coefficients, attributes smooth nonlinear functions of
// them plus noise: no real face data with attributes exists here), search C and gamma, then plot
// the cross-validated predictions (y) against the true values (x) at the best cell.
// Writes <out>/svr_grid_scatter.png (four panels, as Figure 4.1) and one PNG per attribute.
//   example_020_svr_grid [out_dir]
#include <morphage/core/random.hpp>
#include <morphage/image/image.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/learn/grid_search.hpp>

#include <cstdio>
#include <string>
#include <filesystem>

using namespace morphage;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

namespace {

/// Scatter plot (predicted over true) into a size x size panel of `img` at (ox, oy).
void scatter(Image<std::uint8_t>& img, std::size_t ox, std::size_t oy, std::size_t size, const Eigen::VectorXd& truth,
             const Eigen::VectorXd& pred) {
  double lo = std::min(truth.minCoeff(), pred.minCoeff()), hi = std::max(truth.maxCoeff(), pred.maxCoeff());
  const double pad = 0.05 * (hi - lo);
  lo -= pad;
  hi += pad;
  auto put = [&](long x, long y, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    if (x < 0 || y < 0 || x >= long(size) || y >= long(size)) return;
    img(ox + std::size_t(x), oy + std::size_t(y), 0) = r;
    img(ox + std::size_t(x), oy + std::size_t(y), 1) = g;
    img(ox + std::size_t(x), oy + std::size_t(y), 2) = b;
  };
  for (std::size_t i = 0; i < size; ++i) {  // frame and the diagonal (perfect prediction)
    put(long(i), 0, 0, 0, 0);
    put(long(i), long(size) - 1, 0, 0, 0);
    put(0, long(i), 0, 0, 0);
    put(long(size) - 1, long(i), 0, 0, 0);
    put(long(i), long(size - 1 - i), 170, 170, 170);
  }
  auto px = [&](double v) { return long((v - lo) / (hi - lo) * double(size - 1) + 0.5); };
  for (Eigen::Index i = 0; i < truth.size(); ++i) {
    const long x = px(truth[i]), y = long(size) - 1 - px(pred[i]);
    for (long dy = -1; dy <= 1; ++dy)
      for (long dx = -1; dx <= 1; ++dx) put(x + dx, y + dy, 20, 60, 200);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string out = argc > 1 ? argv[1] : "out";
  std::filesystem::create_directories(out);
  const int n = 400, k = 30;
  Random rng(4);
  RowMatrix X(n, k);
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = rng.normal();
  const char* names[4] = {"sex", "weight", "height", "age"};
  std::vector<Eigen::VectorXd> ys(4, Eigen::VectorXd(n));
  for (int i = 0; i < n; ++i) {
    const auto x = X.row(i);
    ys[0][i] = x(0) + 0.3 * x(1) + 0.3 * rng.normal() > 0 ? 1.0 : -1.0;  // sex: +1 male, -1 female
    ys[1][i] = 70 + 9 * x(1) + 4 * std::sin(x(2)) + 3 * x(0) + 3 * rng.normal();
    ys[2][i] = 170 + 7 * x(0) + 4 * x(3) - 2 * x(1) * x(1) + 3 * rng.normal();
    ys[3][i] = 45 + 12 * std::tanh(0.6 * x(4) + 0.3 * x(5)) + 4 * x(6) * x(7) / (1 + x(6) * x(6)) + 4 * rng.normal();
  }
  const auto cs = rangeInclusive(-1, 9, 2), gs = rangeInclusive(-11, -3, 2);
  const std::size_t panel = 256, gap = 8;
  Image<std::uint8_t> all(4 * panel + 5 * gap, panel + 2 * gap, 3, 255);
  for (int a = 0; a < 4; ++a) {
    const auto res = gridSearchNuSVR(X, ys[std::size_t(a)], cs, gs, {0.5}, 10, 1);
    const auto& b = res.cells[res.best];
    NuSVRParams p;
    p.C = b.C;
    p.gamma = b.gamma;
    const auto cv = crossValidateNuSVR(X, ys[std::size_t(a)], p, kFoldAssignment(n, 10, 1));
    std::printf("%-7s best log2C %4.0f log2gamma %4.0f: 10-fold MSE %.4g, correlation %.3f\n", names[a], b.log2C,
                b.log2Gamma, cv.mse, cv.correlation);
    Image<std::uint8_t> one(panel, panel, 3, 255);
    scatter(one, 0, 0, panel, ys[std::size_t(a)], cv.predictions);
    writePNG(out + "/svr_grid_" + names[a] + ".png", one);
    scatter(all, gap + std::size_t(a) * (panel + gap), gap, panel, ys[std::size_t(a)], cv.predictions);
  }
  writePNG(out + "/svr_grid_scatter.png", all);
  std::printf("wrote %s/svr_grid_scatter.png (panels: sex, weight, height, age; x true, y predicted)\n", out.c_str());
  return 0;
}
