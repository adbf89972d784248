// AttributeFitter: the energy's gradient against central differences, targets hit with fixed
// attributes kept, warm-started progressions, and speed with four SVRs of ~500 SVs. The attribute
// data are synthetic (coefficients ~ N(0, I), smooth nonlinear attributes plus noise).
#include <morphage/core/error.hpp>
#include <morphage/core/random.hpp>
#include <morphage/fitting/attribute_fitter.hpp>
#include <morphage/learn/linear_regression.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "fitting/fitting_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using fittest::kNames;
using fittest::makePopulation;
using fittest::Population;

TEST_CASE("AttributeFitter energy gradient matches central differences", "[fitting][gradient]") {
  const int k = 12;
  const Population pop = makePopulation(150, k, 0.5, 7);
  AttributeFitter fit(k);
  for (int a = 0; a < 3; ++a) fit.addAttribute(kNames[a], pop.svr[std::size_t(a)]);
  LinearRegression<double> lin;
  lin.weights = Eigen::VectorXd::LinSpaced(k, -1, 1);
  lin.bias = 2;
  fit.addAttribute("linear", lin);
  fit.setTarget("age", 60);
  fit.keep("weight");
  fit.setTarget("linear", 1.0, 0.5);
  fit.setIdentityWeight(0.1);
  fit.setPriorWeight(0.05);
  Random r(11);
  Eigen::MatrixXd M(5, k);
  for (Eigen::Index i = 0; i < M.size(); ++i) M.data()[i] = r.normal();
  Eigen::VectorXd beta(5);
  for (int i = 0; i < 5; ++i) beta[i] = r.normal();
  fit.setSkullTerm(M, beta, 0.3);
  // Measurement: distance between two "vertices" of a synthetic linear shape model.
  const int n = 12;
  Eigen::VectorXd mean(n), sd(k);
  Eigen::MatrixXd U(n, k);
  for (int i = 0; i < n; ++i) mean[i] = r.normal();
  for (Eigen::Index i = 0; i < U.size(); ++i) U.data()[i] = 0.2 * r.normal();
  for (int i = 0; i < k; ++i) sd[i] = 1.0 / (1 + i);
  fit.setShapeModel(mean, U, sd);
  fit.addMeasurement("d03", [](const Eigen::VectorXd& s, Eigen::VectorXd& g) {
    const Eigen::Vector3d d = s.segment<3>(0) - s.segment<3>(9);
    const double len = d.norm();
    g.segment<3>(0) += d / len;
    g.segment<3>(9) -= d / len;
    return len;
  }, 1.5, 2.0);
  Eigen::VectorXd a0(k), a(k);
  for (int i = 0; i < k; ++i) {
    a0[i] = r.normal();
    a[i] = a0[i] + 0.3 * r.normal();
  }
  Eigen::VectorXd g;
  const double E = fit.energy(a, a0, &g);
  REQUIRE(E > 0);
  Eigen::VectorXd fd(k);
  const double h = 1e-5;
  for (int i = 0; i < k; ++i) {
    Eigen::VectorXd ap = a, am = a;
    ap[i] += h;
    am[i] -= h;
    fd[i] = (fit.energy(ap, a0) - fit.energy(am, a0)) / (2 * h);
  }
  CAPTURE((g - fd).norm(), g.norm());
  REQUIRE((g - fd).norm() <= 1e-6 * g.norm());
  CHECK_THROWS_AS(fit.setTarget("nope", 1), InvalidArgument);
  CHECK_THROWS_AS(fit.energy(Eigen::VectorXd(3), a0), InvalidArgument);
}

TEST_CASE("AttributeFitter hits the target, keeps fixed attributes, warm-started progression", "[fitting]") {
  const int k = 20;
  const Population pop = makePopulation(300, k, 0.5, 13);
  AttributeFitter fit(k);
  for (int a = 0; a < 4; ++a) fit.addAttribute(kNames[a], pop.svr[std::size_t(a)]);
  const Eigen::VectorXd a0 = pop.X.row(3).transpose();
  const auto before = fit.predict(a0);
  const double target = before.at("age") + 10;
  fit.setTarget("age", target);
  fit.keep("weight");
  fit.keep("height");
  fit.keep("sex");
  fit.setIdentityWeight(0.01);
  const auto res = fit.fit(a0);
  CAPTURE(res.report.iterations, res.report.stopReason, res.report.energy);
  REQUIRE(res.report.converged);
  REQUIRE(res.report.energy < res.report.initialEnergy);
  REQUIRE(std::fabs(res.attributes.at("age") - target) <= 0.01 * pop.range[0]);
  REQUIRE(std::fabs(res.attributes.at("weight") - before.at("weight")) <= 0.01 * pop.range[1]);
  REQUIRE(res.targets.at("weight") == Approx(before.at("weight")).epsilon(1e-14));
  // The result is a stationary point of E.
  Eigen::VectorXd g;
  fit.energy(res.alpha, a0, &g);
  REQUIRE(g.cwiseAbs().maxCoeff() < 1e-6);

  const std::vector<double> ages{before.at("age") - 5, before.at("age") + 5, before.at("age") + 10};
  const auto prog = fit.progression(a0, "age", ages);
  REQUIRE(prog.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    REQUIRE(prog[i].report.converged);
    REQUIRE(std::fabs(prog[i].attributes.at("age") - ages[i]) <= 0.01 * pop.range[0]);
  }
  // The last step is the same problem as the direct fit: same minimum energy.
  REQUIRE(prog[2].report.energy == Approx(res.report.energy).epsilon(1e-6).margin(1e-10));
}

TEST_CASE("one attribute fit with four SVRs of ~500 SVs over 199 coefficients takes under 20 ms", "[fitting][slow]") {
  const int k = 199;
  const Population pop = makePopulation(773, k, 0.55, 23, 3.0);  // about 500 support vectors each
  AttributeFitter fit(k);
  for (int a = 0; a < 4; ++a) {
    fit.addAttribute(kNames[a], pop.svr[std::size_t(a)]);
    CAPTURE(a, pop.svr[std::size_t(a)].numSupportVectors());
    REQUIRE(pop.svr[std::size_t(a)].numSupportVectors() > 400);
  }
  const Eigen::VectorXd a0 = pop.X.row(0).transpose();
  const auto before = fit.predict(a0);
  fit.setTarget("age", before.at("age") + 20);
  fit.keep("weight");
  fit.keep("height");
  fit.keep("sex");
  double best = 1e9;
  AttributeFitResult res;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    res = fit.fit(a0);
    best = std::min(best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  CAPTURE(best, res.report.iterations, res.report.evaluations);
  WARN("attribute fit: " << best << " ms, " << res.report.iterations << " iterations");
  REQUIRE(res.report.converged);
  REQUIRE(std::fabs(res.attributes.at("age") - (before.at("age") + 20)) <= 0.01 * pop.range[0]);
  REQUIRE(best < 20.0);
}
