// nu-SVR trainer tested against LIBSVM's own svm-train / svm-predict (Debian libsvm-tools) on
// synthetic attribute data: predictions, iteration count, support set and coefficients; the LRU
// kernel cache and shrinking; input checks; speed against svm-train.
#include <morphage/learn/libsvm_format.hpp>
#include <morphage/learn/nu_svr.hpp>
#include <morphage/learn/svr_gradient.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "learn/learn_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using learntest::makeData;
using learntest::RowMatrix;

namespace {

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
    writeLibsvmData(train, X, y);
    writeLibsvmData(test, Xt, yt);
    NuSVRParams p;
    p.nu = c.nu;
    p.C = c.C;
    p.gamma = c.gamma;
    p.eps = c.eps;
    NuSVRReport rep;
    const auto ours = trainNuSVR(X, y, p, &rep);
    REQUIRE(rep.converged);
    const std::string om = morphage_test::tmpPath("learn_ours.model"), rm = morphage_test::tmpPath("learn_ref.model");
    writeLibsvmModel(om, ours);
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
    const auto ref = readLibsvmModel<double>(rm);
    NuSVRReport frep;
    const auto same = trainNuSVR(X, y, p.roundedToFloat(), &frep);
    REQUIRE(frep.iterations == refIter);
    REQUIRE(ref.numSupportVectors() == same.numSupportVectors());
    REQUIRE(ref.rho == Approx(same.rho).epsilon(1e-12));
    REQUIRE(ref.gamma == same.gamma);
    REQUIRE((ref.coef - same.coef).cwiseAbs().maxCoeff() < 1e-9 * p.C);

    // Our evaluators agree with svm-predict on the reference model.
    // Rounding of a kernel expansion scales with sum |coef| + |rho|, not with the prediction.
    const double expansion = ref.coef.cwiseAbs().sum() + std::abs(ref.rho);
    const SVRGradient<double> G(ref, 20);
    const Eigen::VectorXd v = G.values(Xt);
    for (Eigen::Index i = 0; i < 100; ++i) {
      REQUIRE(v[i] == Approx(b[std::size_t(i)]).epsilon(1e-12).margin(1e-12 * expansion));
      REQUIRE(ref.predict(Xt.row(i)) == Approx(b[std::size_t(i)]).epsilon(1e-12).margin(1e-12 * expansion));
    }
  }
}

TEST_CASE("nu-SVR: the LRU kernel cache gives the same model as the precomputed matrix", "[learn]") {
  RowMatrix X;
  Eigen::VectorXd y;
  makeData(200, 8, 5, X, y);
  NuSVRParams p;
  p.C = 20;
  p.gamma = 0.125;
  NuSVRReport full, cached;
  const auto a = trainNuSVR(X, y, p, &full);
  p.cacheMB = 0.05;  // 16 columns of 200 floats
  const auto b = trainNuSVR(X, y, p, &cached);
  REQUIRE(full.kernelPrecomputed);
  REQUIRE_FALSE(cached.kernelPrecomputed);
  REQUIRE(full.iterations == cached.iterations);
  REQUIRE(a.rho == Approx(b.rho).epsilon(1e-12));
  REQUIRE(a.numSupportVectors() == b.numSupportVectors());
  REQUIRE((a.coef - b.coef).cwiseAbs().maxCoeff() < 1e-9 * p.C);  // coefficients lie in [-C, C]
  // No shrinking reaches the same optimum within the tolerance.
  p.shrinking = false;
  p.cacheMB = 100;
  NuSVRReport ns;
  const auto c = trainNuSVR(X, y, p, &ns);
  REQUIRE(ns.converged);
  const Eigen::VectorXd va = SVRGradient<double>(a, 8).values(X);
  const Eigen::VectorXd vc = SVRGradient<double>(c, 8).values(X);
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
  NuSVRParams p;
  p.nu = 0;
  CHECK_THROWS_AS(trainNuSVR(X, y, p), InvalidArgument);
  p.nu = 0.5;
  p.C = -1;
  CHECK_THROWS_AS(trainNuSVR(X, y, p), InvalidArgument);
  p.C = 1;
  CHECK_THROWS_AS(trainNuSVR(X, Eigen::VectorXd(2), p), InvalidArgument);
  X(1, 1) = std::nan("");
  CHECK_THROWS_AS(trainNuSVR(X, y, p), InvalidArgument);
}

TEST_CASE("nu-SVR trains in at most half of svm-train's time on 773 x 199", "[learn][slow][peer]") {
  if (!morphage_test::havePeer("svm-train")) return;
  RowMatrix X;
  Eigen::VectorXd y;
  makeData(773, 199, 61, X, y);
  const std::string train = morphage_test::tmpPath("learn_big.txt");
  writeLibsvmData(train, X, y);
  NuSVRParams p;
  p.nu = 0.5;
  p.C = 16;
  p.gamma = 1.0 / 256;
  double ours = 1e9, theirs = 1e9;
  for (int rep = 0; rep < 3; ++rep) {
    auto t0 = std::chrono::steady_clock::now();
    const auto m = trainNuSVR(X, y, p);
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
