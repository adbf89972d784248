// SVRGradient: values and gradients of a trained nu-SVR against the model's prediction and
// central differences, batch against single evaluation, float against double.
#include <morphage/core/error.hpp>
#include <morphage/core/random.hpp>
#include <morphage/learn/nu_svr.hpp>
#include <morphage/learn/svr_gradient.hpp>

#include "learn/learn_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using learntest::makeData;
using learntest::RowMatrix;

TEST_CASE("SVRGradient matches central differences", "[learn][gradient]") {
  RowMatrix X;
  Eigen::VectorXd y;
  makeData(150, 12, 21, X, y);
  NuSVRParams p;
  p.C = 10;
  p.gamma = 0.05;
  const auto m = trainNuSVR(X, y, p);
  const SVRGradient<double> G(m);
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
  const SVRGradient<float> Gf(m);
  const Eigen::VectorXf cf = P.row(0).transpose().cast<float>();
  Eigen::VectorXf gf;
  const float vf = Gf.valueAndGradient(cf, gf);
  REQUIRE(vf == Approx(vals[0]).epsilon(1e-4));
  REQUIRE((gf.cast<double>() - grads.row(0).transpose()).norm() <= 1e-3 * grads.row(0).norm());
  CHECK_THROWS_AS(G.value(Eigen::VectorXd(5)), InvalidArgument);
}
