// nu-SVR trainer, LIBSVM model/data files and cross-validation, tested against LIBSVM's own
// svm-train / svm-predict (Debian libsvm-tools) on synthetic attribute data: coefficients drawn
// from N(0, I) with a smooth nonlinear attribute plus noise (synthetic, documented as such).
#include <morphage/learn/grid_search.hpp>
#include <morphage/learn/libsvm_format.hpp>
#include <morphage/learn/linear_regression.hpp>
#include <morphage/learn/nu_svr.hpp>
#include <morphage/learn/svr_gradient.hpp>
#include <morphage/core/random.hpp>
#include <morphage/io/npy.hpp>

#include <chrono>
#include <fstream>
#include <sstream>

#include "support/test_support.hpp"

using namespace morphage;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

namespace {

/// Synthetic attribute data: rows ~ N(0, I_d); y = 40 + 8 tanh(x0) + 3 x1 x2 + 2 sin(x3) + noise.
void makeData(int n, int d, std::uint64_t seed, RowMatrix& X, Eigen::VectorXd& y, double noise = 0.5) {
  Random r(seed);
  X.resize(n, d);
  y.resize(n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < d; ++j) X(i, j) = r.normal();
    y[i] = 40 + 8 * std::tanh(X(i, 0)) + 3 * X(i, 1) * X(i, 2 % d) + 2 * std::sin(X(i, 3 % d)) + noise * r.normal();
  }
}

std::vector<double> readColumn(const std::string& path) {
  std::ifstream in(path);
  std::vector<double> v;
  double x;
  while (in >> x) v.push_back(x);
  return v;
}

double stddev(const Eigen::VectorXd& y) { return std::sqrt((y.array() - y.mean()).square().mean()); }

std::string fmt(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

TEST_CASE("LIBSVM model files round-trip exactly and reject malformed input", "[learn][libsvm]") {
  RowMatrix X;
  Eigen::VectorXd y;
  makeData(60, 5, 3, X, y);
  X(0, 2) = 0.0;  // a zero feature is omitted and must read back as zero
  learn::NuSVRParams p;
  p.C = 4;
  p.gamma = 0.1;
  const auto m = learn::trainNuSVR(X, y, p);
  const std::string path = morphage_test::tmpPath("learn_roundtrip.model");
  learn::writeLibsvmModel(path, m);
  const auto back = learn::readLibsvmModel<double>(path);
  REQUIRE(back.sv.rows() == m.sv.rows());
  REQUIRE(back.dimension() <= m.dimension());
  REQUIRE(back.gamma == m.gamma);
  REQUIRE(back.rho == m.rho);
  REQUIRE((back.coef - m.coef).cwiseAbs().maxCoeff() == 0.0);
  REQUIRE((back.sv - m.sv.leftCols(back.dimension())).cwiseAbs().maxCoeff() == 0.0);
  const std::string text = learn::formatLibsvmModel(m);
  REQUIRE(text.find("svm_type nu_svr\nkernel_type rbf\n") == 0);

  const std::string good = "svm_type nu_svr\nkernel_type rbf\ngamma 0.5\nnr_class 2\ntotal_sv 2\nrho 0.25\nSV\n"
                           "1.5 1:1 3:2 \n-1.5 2:1 \n";
  const auto g = learn::parseLibsvmModel<double>(good);
  REQUIRE(g.dimension() == 3);
  REQUIRE(g.sv(0, 1) == 0.0);
  REQUIRE(g.sv(1, 1) == 1.0);
  Eigen::Vector3d x(0.5, 0.0, 1.0);
  const double expect = 1.5 * std::exp(-0.5 * (0.25 + 1.0)) - 1.5 * std::exp(-0.5 * (0.25 + 1 + 1)) - 0.25;
  REQUIRE(g.predict(x) == Approx(expect).epsilon(1e-14));
  CHECK_THROWS_AS(learn::parseLibsvmModel<double>("svm_type c_svc\n"), ParseError);
  CHECK_THROWS_AS(learn::parseLibsvmModel<double>(
                      "svm_type nu_svr\nkernel_type linear\ngamma 1\nnr_class 2\ntotal_sv 0\nrho 0\nSV\n"),
                  ParseError);
  std::string tooFew = good;
  tooFew.replace(tooFew.find("total_sv 2"), 10, "total_sv 3");
  CHECK_THROWS_AS(learn::parseLibsvmModel<double>(tooFew), ParseError);
  std::string badIdx = good;
  badIdx.replace(badIdx.find("1:1 3:2"), 7, "3:1 1:2");
  CHECK_THROWS_AS(learn::parseLibsvmModel<double>(badIdx), ParseError);
  CHECK_THROWS_AS(learn::parseLibsvmModel<double>("svm_type nu_svr\nbogus 1\n"), ParseError);
}

TEST_CASE("nu-SVR agrees with svm-train and svm-predict on unseen data", "[learn][libsvm][peer]") {
  if (!morphage_test::havePeer("svm-train") || !morphage_test::havePeer("svm-predict")) return;
  RowMatrix X, Xt;
  Eigen::VectorXd y, yt;
  makeData(300, 20, 11, X, y);
  makeData(100, 20, 12, Xt, yt);  // held out
  struct Case { double nu, C, gamma, eps; };
  // gamma values exactly representable in float: Debian's svm-train parses options as float.
  for (const Case c : {Case{0.5, 10, 1.0 / 32, 1e-3}, Case{0.3, 100, 1.0 / 64, 1e-3}, Case{0.7, 1, 1.0 / 16, 1e-2}}) {
    CAPTURE(c.nu, c.C, c.gamma, c.eps);
    const std::string train = morphage_test::tmpPath("learn_train.txt"), test = morphage_test::tmpPath("learn_test.txt");
    learn::writeLibsvmData(train, X, y);
    learn::writeLibsvmData(test, Xt, yt);
    learn::NuSVRParams p;
    p.nu = c.nu;
    p.C = c.C;
    p.gamma = c.gamma;
    p.eps = c.eps;
    learn::NuSVRReport rep;
    const auto ours = learn::trainNuSVR(X, y, p, &rep);
    REQUIRE(rep.converged);
    const std::string om = morphage_test::tmpPath("learn_ours.model"), rm = morphage_test::tmpPath("learn_ref.model");
    learn::writeLibsvmModel(om, ours);
    const std::string log = morphage_test::tmpPath("learn_svmtrain.log");
    const std::string cmd = "svm-train -s 4 -t 2 -n " + fmt(c.nu) + " -c " + fmt(c.C) + " -g " + fmt(c.gamma) +
                            " -e " + fmt(c.eps) + " " + train + " " + rm + " >" + log;
    REQUIRE(morphage_test::run(cmd) == 0);
    long refIter = -1;
    {
      std::ifstream lf(log);
      std::string line;
      while (std::getline(lf, line))
        if (line.find("#iter = ") != std::string::npos) refIter = std::stol(line.substr(line.find("#iter = ") + 8));
    }
    const std::string op = morphage_test::tmpPath("learn_ours.pred"), rp = morphage_test::tmpPath("learn_ref.pred");
    REQUIRE(morphage_test::run("svm-predict " + test + " " + om + " " + op + " >/dev/null") == 0);
    REQUIRE(morphage_test::run("svm-predict " + test + " " + rm + " " + rp + " >/dev/null") == 0);
    const auto a = readColumn(op), b = readColumn(rp);
    REQUIRE(a.size() == 100);
    REQUIRE(b.size() == 100);
    double maxDiff = 0;
    for (std::size_t i = 0; i < a.size(); ++i) maxDiff = std::max(maxDiff, std::fabs(a[i] - b[i]));
    const double sd = stddev(yt);
    CAPTURE(maxDiff, sd);
    REQUIRE(maxDiff <= 1e-3 * sd);
    // Same solver, same path: with svm-train's float-parsed parameters the iteration count,
    // support set, offset and coefficients match LIBSVM's.
    const auto ref = learn::readLibsvmModel<double>(rm);
    learn::NuSVRReport frep;
    const auto same = learn::trainNuSVR(X, y, p.roundedToFloat(), &frep);
    REQUIRE(frep.iterations == refIter);
    REQUIRE(ref.numSupportVectors() == same.numSupportVectors());
    REQUIRE(ref.rho == Approx(same.rho).epsilon(1e-12));
    REQUIRE(ref.gamma == same.gamma);
    REQUIRE((ref.coef - same.coef).cwiseAbs().maxCoeff() < 1e-9 * p.C);

    // Our evaluators agree with svm-predict on the reference model.
    const learn::SVRGradient<double> G(ref, 20);
    const Eigen::VectorXd v = G.values(Xt);
    for (Eigen::Index i = 0; i < 100; ++i) {
      REQUIRE(v[i] == Approx(b[std::size_t(i)]).epsilon(1e-12).margin(1e-10));
      REQUIRE(ref.predict(Xt.row(i)) == Approx(b[std::size_t(i)]).epsilon(1e-12).margin(1e-10));
    }
  }
}

TEST_CASE("nu-SVR: the LRU kernel cache gives the same model as the precomputed matrix", "[learn]") {
  RowMatrix X;
  Eigen::VectorXd y;
  makeData(200, 8, 5, X, y);
  learn::NuSVRParams p;
  p.C = 20;
  p.gamma = 0.125;
  learn::NuSVRReport full, cached;
  const auto a = learn::trainNuSVR(X, y, p, &full);
  p.cacheMB = 0.05;  // 16 columns of 200 floats
  const auto b = learn::trainNuSVR(X, y, p, &cached);
  REQUIRE(full.kernelPrecomputed);
  REQUIRE_FALSE(cached.kernelPrecomputed);
  REQUIRE(full.iterations == cached.iterations);
  REQUIRE(a.rho == Approx(b.rho).epsilon(1e-12));
  REQUIRE(a.numSupportVectors() == b.numSupportVectors());
  REQUIRE((a.coef - b.coef).cwiseAbs().maxCoeff() < 1e-9);
  // No shrinking reaches the same optimum within the tolerance.
  p.shrinking = false;
  p.cacheMB = 100;
  learn::NuSVRReport ns;
  const auto c = learn::trainNuSVR(X, y, p, &ns);
  REQUIRE(ns.converged);
  const Eigen::VectorXd va = learn::SVRGradient<double>(a, 8).values(X);
  const Eigen::VectorXd vc = learn::SVRGradient<double>(c, 8).values(X);
  REQUIRE((va - vc).cwiseAbs().maxCoeff() < 1e-2 * stddev(y));
  // The dual constraints hold: sum coef = 0, sum |coef| <= C l nu.
  REQUIRE(std::fabs(a.coef.sum()) < 1e-9 * p.C);
  REQUIRE(a.coef.cwiseAbs().sum() <= p.C * 200 * p.nu * (1 + 1e-12));
  REQUIRE(a.coef.cwiseAbs().maxCoeff() <= p.C);
}

TEST_CASE("nu-SVR rejects bad input", "[learn]") {
  RowMatrix X(3, 2);
  X << 1, 2, 3, 4, 5, 6;
  Eigen::VectorXd y(3);
  y << 1, 2, 3;
  learn::NuSVRParams p;
  p.nu = 0;
  CHECK_THROWS_AS(learn::trainNuSVR(X, y, p), InvalidArgument);
  p.nu = 0.5;
  p.C = -1;
  CHECK_THROWS_AS(learn::trainNuSVR(X, y, p), InvalidArgument);
  p.C = 1;
  CHECK_THROWS_AS(learn::trainNuSVR(X, Eigen::VectorXd(2), p), InvalidArgument);
  X(1, 1) = std::nan("");
  CHECK_THROWS_AS(learn::trainNuSVR(X, y, p), InvalidArgument);
}

TEST_CASE("SVRGradient matches central differences", "[learn][gradient]") {
  RowMatrix X;
  Eigen::VectorXd y;
  makeData(150, 12, 21, X, y);
  learn::NuSVRParams p;
  p.C = 10;
  p.gamma = 0.05;
  const auto m = learn::trainNuSVR(X, y, p);
  const learn::SVRGradient<double> G(m);
  Random r(9);
  RowMatrix P(6, 12);
  for (Eigen::Index i = 0; i < P.size(); ++i) P.data()[i] = r.normal();
  RowMatrix grads;
  const Eigen::VectorXd vals = G.valuesAndGradients(P, grads);
  for (Eigen::Index s = 0; s < P.rows(); ++s) {
    const Eigen::VectorXd c = P.row(s).transpose();
    Eigen::VectorXd g;
    const double v = G.valueAndGradient(c, g);
    REQUIRE(v == Approx(m.predict(c)).epsilon(1e-12));
    REQUIRE(vals[s] == Approx(v).epsilon(1e-12));
    const double h = 1e-5;
    Eigen::VectorXd fd(12);
    for (int k = 0; k < 12; ++k) {
      Eigen::VectorXd cp = c, cm = c;
      cp[k] += h;
      cm[k] -= h;
      fd[k] = (G.value(cp) - G.value(cm)) / (2 * h);
    }
    CAPTURE(s, (g - fd).norm(), g.norm());
    REQUIRE((g - fd).norm() <= 1e-6 * g.norm());
    REQUIRE((grads.row(s).transpose() - g).norm() <= 1e-12 * g.norm());
  }
  // float evaluation follows double within float precision.
  const learn::SVRGradient<float> Gf(m);
  const Eigen::VectorXf cf = P.row(0).transpose().cast<float>();
  Eigen::VectorXf gf;
  const float vf = Gf.valueAndGradient(cf, gf);
  REQUIRE(vf == Approx(vals[0]).epsilon(1e-4));
  REQUIRE((gf.cast<double>() - grads.row(0).transpose()).norm() <= 1e-3 * grads.row(0).norm());
  CHECK_THROWS_AS(G.value(Eigen::VectorXd(5)), InvalidArgument);
}

TEST_CASE("k-fold assignment is deterministic and balanced; ranges follow grid.py", "[learn][cv]") {
  const auto a = learn::kFoldAssignment(103, 10, 7), b = learn::kFoldAssignment(103, 10, 7);
  const auto c = learn::kFoldAssignment(103, 10, 8);
  REQUIRE(a == b);
  REQUIRE(a != c);
  std::vector<int> count(10, 0);
  for (int f : a) ++count[std::size_t(f)];
  for (int k : count) REQUIRE((k == 10 || k == 11));
  REQUIRE(learn::rangeInclusive(-5, 15, 2).size() == 11);
  REQUIRE(learn::rangeInclusive(3, -15, -2).back() == -15);
  REQUIRE(learn::rangeInclusive(0, 1, 0.25).size() == 5);
  CHECK_THROWS_AS(learn::rangeInclusive(0, 1, -1), InvalidArgument);
}

TEST_CASE("grid search with cross-validation picks a good cell, reproducibly", "[learn][cv]") {
  RowMatrix X;
  Eigen::VectorXd y;
  makeData(160, 6, 31, X, y, 0.3);
  const auto res = learn::gridSearchNuSVR(X, y, {-1, 3, 7}, {-7, -3, 1}, {0.5}, 5, 1);
  REQUIRE(res.cells.size() == 9);
  // The best cell explains the signal far better than the worst.
  double worst = 0;
  for (const auto& c : res.cells) worst = std::max(worst, c.mse);
  REQUIRE(res.cells[res.best].mse < 0.5 * worst);
  REQUIRE(res.cells[res.best].correlation > 0.8);
  // Same seed, same numbers (thread count does not matter: cells are independent).
  const auto again = learn::gridSearchNuSVR(X, y, {-1, 3, 7}, {-7, -3, 1}, {0.5}, 5, 1);
  for (std::size_t i = 0; i < res.cells.size(); ++i) REQUIRE(again.cells[i].mse == res.cells[i].mse);
}

TEST_CASE("linear regression recovers an exact linear attribute", "[learn][linear]") {
  RowMatrix X;
  Eigen::VectorXd y;
  makeData(80, 6, 41, X, y);
  Eigen::VectorXd w(6);
  w << 1, -2, 0.5, 3, 0, 4;
  const Eigen::VectorXd a = (X * w).array() + 7.0;
  const auto lr = learn::LinearRegression<double>::fit(X, a);
  REQUIRE((lr.weights - w).norm() < 1e-10);
  REQUIRE(lr.bias == Approx(7.0).epsilon(1e-12));
  // Ridge shrinks the weights.
  const auto rr = learn::LinearRegression<double>::fit(X, a, 100.0);
  REQUIRE(rr.weights.norm() < w.norm());
}

TEST_CASE("morphage svr train/predict/grid through the CLI", "[learn][cli]") {
  RowMatrix X, Xt;
  Eigen::VectorXd y, yt;
  makeData(120, 7, 51, X, y);
  makeData(30, 7, 52, Xt, yt);
  const std::string xp = morphage_test::tmpPath("learn_cli_X.npy"), yp = morphage_test::tmpPath("learn_cli_y.npy");
  const std::string xtp = morphage_test::tmpPath("learn_cli_Xt.npy");
  io::writeNpy(xp, X);
  io::writeNpy(yp, y);
  io::writeNpy(xtp, Xt);
  const std::string model = morphage_test::tmpPath("learn_cli.model"), out = morphage_test::tmpPath("learn_cli_pred.npy");
  const std::string grad = morphage_test::tmpPath("learn_cli_grad.npy"), grid = morphage_test::tmpPath("learn_cli_grid.json");
  const std::string cli = morphage_test::cli();
  REQUIRE(morphage_test::run(cli + " svr train --x " + xp + " --y " + yp + " --nu 0.4 --c 8 --gamma 0.0625 --eps 0.001 --out " +
                             model + " 2>/dev/null") == 0);
  const auto m = learn::readLibsvmModel<double>(model);
  learn::NuSVRParams p;
  p.nu = 0.4;
  p.C = 8;
  p.gamma = 0.0625;
  const auto direct = learn::trainNuSVR(X, y, p.roundedToFloat());  // the CLI's default precision
  REQUIRE(m.rho == direct.rho);
  REQUIRE(morphage_test::run(cli + " svr predict --model " + model + " --x " + xtp + " --out " + out + " --grad " + grad) == 0);
  const Eigen::VectorXd pv = io::readNpyVector<double>(out);
  const auto G = io::readNpyMatrix<double>(grad);
  REQUIRE(pv.size() == 30);
  REQUIRE(G.rows() == 30);
  REQUIRE(G.cols() == 7);
  const learn::SVRGradient<double> sg(direct);
  for (Eigen::Index i = 0; i < 30; ++i) {
    REQUIRE(pv[i] == Approx(direct.predict(Xt.row(i))).epsilon(1e-12));
    REQUIRE((G.row(i).transpose() - sg.gradient(Xt.row(i).transpose())).norm() < 1e-10);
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

TEST_CASE("nu-SVR trains in at most half of svm-train's time on 773 x 199", "[learn][slow][peer]") {
  if (!morphage_test::havePeer("svm-train")) return;
  RowMatrix X;
  Eigen::VectorXd y;
  makeData(773, 199, 61, X, y);
  const std::string train = morphage_test::tmpPath("learn_big.txt");
  learn::writeLibsvmData(train, X, y);
  learn::NuSVRParams p;
  p.nu = 0.5;
  p.C = 16;
  p.gamma = 1.0 / 256;
  double ours = 1e9, theirs = 1e9;
  for (int rep = 0; rep < 3; ++rep) {
    auto t0 = std::chrono::steady_clock::now();
    const auto m = learn::trainNuSVR(X, y, p);
    auto t1 = std::chrono::steady_clock::now();
    REQUIRE(morphage_test::run("svm-train -s 4 -t 2 -n 0.5 -c 16 -g 0.00390625 -e 0.001 " + train + " " +
                               morphage_test::tmpPath("learn_big.model") + " >/dev/null") == 0);
    auto t2 = std::chrono::steady_clock::now();
    ours = std::min(ours, std::chrono::duration<double>(t1 - t0).count());
    theirs = std::min(theirs, std::chrono::duration<double>(t2 - t1).count());
    REQUIRE(m.numSupportVectors() > 0);
  }
  CAPTURE(ours, theirs);
  WARN("nu-SVR 773x199: ours " << ours << " s, svm-train " << theirs << " s");
  REQUIRE(ours <= 0.5 * theirs);
}
