// The `morphage svr train|predict|grid` commands, driven as users drive them, against the
// library's own trainer and gradient on the same synthetic data.
#include <morphage/io/npy.hpp>
#include <morphage/learn/libsvm_format.hpp>
#include <morphage/learn/nu_svr.hpp>
#include <morphage/learn/svr_gradient.hpp>

#include <fstream>
#include <sstream>
#include <string>

#include "learn/learn_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using learntest::makeData;
using learntest::RowMatrix;

TEST_CASE("morphage svr train/predict/grid through the CLI", "[learn][cli]") {
  RowMatrix X, Xt;
  Eigen::VectorXd y, yt;
  makeData(120, 7, 51, X, y);
  makeData(30, 7, 52, Xt, yt);
  const std::string xp = morphage_test::tmpPath("learn_cli_X.npy"), yp = morphage_test::tmpPath("learn_cli_y.npy");
  const std::string xtp = morphage_test::tmpPath("learn_cli_Xt.npy");
  writeNpy(xp, X);
  writeNpy(yp, y);
  writeNpy(xtp, Xt);
  const std::string model = morphage_test::tmpPath("learn_cli.model"), out = morphage_test::tmpPath("learn_cli_pred.npy");
  const std::string grad = morphage_test::tmpPath("learn_cli_grad.npy"), grid = morphage_test::tmpPath("learn_cli_grid.json");
  const std::string cli = morphage_test::cli();
  REQUIRE(morphage_test::run(cli + " svr train --x " + xp + " --y " + yp + " --nu 0.4 --c 8 --gamma 0.0625 --eps 0.001 --out " +
                             model + " 2>/dev/null") == 0);
  const auto m = readLibsvmModel<double>(model);
  NuSVRParams p;
  p.nu = 0.4;
  p.C = 8;
  p.gamma = 0.0625;
  const auto direct = trainNuSVR(X, y, p.roundedToFloat());  // the CLI's default precision
  REQUIRE(m.rho == direct.rho);
  REQUIRE(morphage_test::run(cli + " svr predict --model " + model + " --x " + xtp + " --out " + out + " --grad " + grad) == 0);
  const Eigen::VectorXd pv = readNpyVector<double>(out);
  const auto G = readNpyMatrix<double>(grad);
  REQUIRE(pv.size() == 30);
  REQUIRE(G.rows() == 30);
  REQUIRE(G.cols() == 7);
  const SVRGradient<double> sg(direct);
  for (Eigen::Index i = 0; i < 30; ++i) {
    REQUIRE(pv[i] == Approx(direct.predict(Xt.row(i))).epsilon(1e-12));
    const Eigen::VectorXd g = sg.gradient(Xt.row(i).transpose());
    REQUIRE((G.row(i).transpose() - g).norm() < 1e-10 * g.norm());  // rounding scales with the gradient
  }
  REQUIRE(morphage_test::run(cli + " svr grid --x " + xp + " --y " + yp + " --folds 4 --seed 3 --c-range 0:4:2 " +
                             "--gamma-range -6:-2:2 --out " + grid + " 2>/dev/null") == 0);
  std::ifstream gj(grid);
  std::stringstream ss;
  ss << gj.rdbuf();
  const std::string js = ss.str();
  REQUIRE(js.find("\"mse\"") != std::string::npos);
  REQUIRE(js.find("\"correlation\"") != std::string::npos);
  // Bad input fails with exit status 1.
  REQUIRE(morphage_test::run(cli + " svr train --x " + xp + " --y " + xtp + " --nu 0.5 --c 1 --gamma 1 --out " + model +
                             " 2>/dev/null") != 0);
}
