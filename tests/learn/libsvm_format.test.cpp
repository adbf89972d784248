// LIBSVM model files: exact round trip of a trained model, a hand-written model evaluated by
// the formula, and malformed input rejected with ParseError.
#include <morphage/core/error.hpp>
#include <morphage/learn/libsvm_format.hpp>
#include <morphage/learn/nu_svr.hpp>

#include <cmath>
#include <string>

#include "learn/learn_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using learntest::makeData;
using learntest::RowMatrix;

TEST_CASE("LIBSVM model files round-trip exactly and reject malformed input", "[learn][libsvm]") {
  RowMatrix X;
  Eigen::VectorXd y;
  makeData(60, 5, 3, X, y);
  X(0, 2) = 0.0;  // a zero feature is omitted and must read back as zero
  NuSVRParams p;
  p.C = 4;
  p.gamma = 0.1;
  const auto m = trainNuSVR(X, y, p);
  const std::string path = morphage_test::tmpPath("learn_roundtrip.model");
  writeLibsvmModel(path, m);
  const auto back = readLibsvmModel<double>(path);
  REQUIRE(back.sv.rows() == m.sv.rows());
  REQUIRE(back.dimension() <= m.dimension());
  REQUIRE(back.gamma == m.gamma);
  REQUIRE(back.rho == m.rho);
  REQUIRE((back.coef - m.coef).cwiseAbs().maxCoeff() == 0.0);
  REQUIRE((back.sv - m.sv.leftCols(back.dimension())).cwiseAbs().maxCoeff() == 0.0);
  const std::string text = formatLibsvmModel(m);
  REQUIRE(text.find("svm_type nu_svr\nkernel_type rbf\n") == 0);

  const std::string good = "svm_type nu_svr\nkernel_type rbf\ngamma 0.5\nnr_class 2\ntotal_sv 2\nrho 0.25\nSV\n"
                           "1.5 1:1 3:2 \n-1.5 2:1 \n";
  const auto g = parseLibsvmModel<double>(good);
  REQUIRE(g.dimension() == 3);
  REQUIRE(g.sv(0, 1) == 0.0);
  REQUIRE(g.sv(1, 1) == 1.0);
  Eigen::Vector3d x(0.5, 0.0, 1.0);
  const double expect = 1.5 * std::exp(-0.5 * (0.25 + 1.0)) - 1.5 * std::exp(-0.5 * (0.25 + 1 + 1)) - 0.25;
  REQUIRE(g.predict(x) == Approx(expect).epsilon(1e-14));
  CHECK_THROWS_AS(parseLibsvmModel<double>("svm_type c_svc\n"), ParseError);
  CHECK_THROWS_AS(parseLibsvmModel<double>(
                      "svm_type nu_svr\nkernel_type linear\ngamma 1\nnr_class 2\ntotal_sv 0\nrho 0\nSV\n"),
                  ParseError);
  std::string tooFew = good;
  tooFew.replace(tooFew.find("total_sv 2"), 10, "total_sv 3");
  CHECK_THROWS_AS(parseLibsvmModel<double>(tooFew), ParseError);
  std::string badIdx = good;
  badIdx.replace(badIdx.find("1:1 3:2"), 7, "3:1 1:2");
  CHECK_THROWS_AS(parseLibsvmModel<double>(badIdx), ParseError);
  CHECK_THROWS_AS(parseLibsvmModel<double>("svm_type nu_svr\nbogus 1\n"), ParseError);
}
