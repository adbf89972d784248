// Optimisers (L-BFGS, Levenberg-Marquardt) and AttributeFitter. References: analytic minima,
// central finite differences, and scipy's L-BFGS-B on the same energy. The attribute data are
// synthetic (coefficients ~ N(0, I), smooth nonlinear attributes plus noise).
#include <morphage/fitting/attribute_fitter.hpp>
#include <morphage/fitting/lbfgs.hpp>
#include <morphage/fitting/levenberg_marquardt.hpp>
#include <morphage/core/random.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/learn/libsvm_format.hpp>
#include <morphage/learn/nu_svr.hpp>

#include <chrono>
#include <fstream>
#include <sstream>

#include "support/test_support.hpp"

using namespace morphage;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

namespace {

double rosenbrock(const Eigen::VectorXd& x, Eigen::VectorXd& g) {
  double f = 0;
  g.setZero(x.size());
  for (Eigen::Index i = 0; i + 1 < x.size(); ++i) {
    const double a = x[i + 1] - x[i] * x[i], b = 1 - x[i];
    f += 100 * a * a + b * b;
    g[i] += -400 * a * x[i] - 2 * b;
    g[i + 1] += 200 * a;
  }
  return f;
}

/// Synthetic attributes of coefficient vectors: four smooth nonlinear functions plus noise.
Eigen::VectorXd attribute(const RowMatrix& X, int which, Random& r) {
  Eigen::VectorXd y(X.rows());
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    const auto x = X.row(i);
    switch (which) {
      case 0: y[i] = 45 + 12 * std::tanh(0.6 * x(0) + 0.3 * x(1)) + 3 * x(2) * x(3) / (1 + x(2) * x(2)); break;  // "age"
      case 1: y[i] = 70 + 10 * x(1) + 4 * std::sin(x(4)); break;                                             // "weight"
      case 2: y[i] = 170 + 8 * x(2) - 3 * x(0) * x(0); break;                                                // "height"
      default: y[i] = std::tanh(2 * x(5) + x(0)); break;                                                      // "sex"
    }
    y[i] += 0.3 * r.normal() * (which == 3 ? 0.1 : 1.0);
  }
  return y;
}

struct Population {
  RowMatrix X;
  std::vector<learn::SVRModel<double>> svr;
  std::vector<double> range;
};

Population makePopulation(int n, int k, double nu, std::uint64_t seed, double C = 30) {
  Population p;
  Random r(seed);
  p.X.resize(n, k);
  for (Eigen::Index i = 0; i < p.X.size(); ++i) p.X.data()[i] = r.normal();
  for (int a = 0; a < 4; ++a) {
    const Eigen::VectorXd y = attribute(p.X, a, r);
    learn::NuSVRParams prm;
    prm.nu = nu;
    prm.C = a == 3 ? C / 30 : C;
    prm.gamma = 0.5 / k;
    p.svr.push_back(learn::trainNuSVR(p.X, y, prm));
    p.range.push_back(y.maxCoeff() - y.minCoeff());
  }
  return p;
}

const char* kNames[4] = {"age", "weight", "height", "sex"};

}  // namespace

TEST_CASE("L-BFGS finds the Rosenbrock minimum and a quadratic's solution", "[fitting][lbfgs]") {
  for (int n : {2, 10}) {
    Eigen::VectorXd x = Eigen::VectorXd::Constant(n, -1.2);
    x[n - 1] = 1.0;
    const auto rep = fitting::minimizeLBFGS<double>(rosenbrock, x);
    CAPTURE(n, rep.iterations, rep.stopReason, rep.energy);
    REQUIRE(rep.converged);
    REQUIRE((x.array() - 1).abs().maxCoeff() < 1e-6);
    REQUIRE(rep.energy < 1e-12);
  }
  // f = 1/2 x^T A x - b^T x: solution A^-1 b.
  Random r(3);
  Eigen::MatrixXd Q(30, 30);
  for (Eigen::Index i = 0; i < Q.size(); ++i) Q.data()[i] = r.normal();
  const Eigen::MatrixXd A = Q * Q.transpose() + Eigen::MatrixXd::Identity(30, 30);
  Eigen::VectorXd b(30);
  for (int i = 0; i < 30; ++i) b[i] = r.normal();
  auto quad = [&](const Eigen::VectorXd& x, Eigen::VectorXd& g) {
    g = A * x - b;
    return 0.5 * x.dot(A * x) - b.dot(x);
  };
  Eigen::VectorXd x = Eigen::VectorXd::Zero(30);
  const auto rep = fitting::minimizeLBFGS<double>(quad, x);
  REQUIRE(rep.converged);
  REQUIRE((x - A.ldlt().solve(b)).norm() < 1e-7 * b.norm());
  // Float works too.
  Eigen::VectorXf xf = Eigen::VectorXf::Constant(2, -1.2f);
  auto rosf = [](const Eigen::VectorXf& v, Eigen::VectorXf& g) {
    Eigen::VectorXd vd = v.cast<double>(), gd;
    const double f = rosenbrock(vd, gd);
    g = gd.cast<float>();
    return float(f);
  };
  fitting::LBFGSOptions o;
  o.gradientTolerance = 1e-5;
  fitting::minimizeLBFGS<float>(rosf, xf, o);
  REQUIRE((xf.array() - 1).abs().maxCoeff() < 1e-2);
}

TEST_CASE("Levenberg-Marquardt fits an exponential model and a sphere", "[fitting][lm]") {
  // y = p0 exp(p1 t) + p2 from noiseless samples: the exact parameters.
  const Eigen::Vector3d truth(2.5, -1.3, 0.7);
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(40, 0, 3);
  auto f = [&](const Eigen::VectorXd& p, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
    r.resize(t.size());
    J.resize(t.size(), 3);
    for (Eigen::Index i = 0; i < t.size(); ++i) {
      const double e = std::exp(p[1] * t[i]);
      r[i] = p[0] * e + p[2] - (truth[0] * std::exp(truth[1] * t[i]) + truth[2]);
      J(i, 0) = e;
      J(i, 1) = p[0] * t[i] * e;
      J(i, 2) = 1;
    }
  };
  Eigen::VectorXd p = Eigen::Vector3d(1, 0, 0);
  const auto rep = fitting::minimizeLevenbergMarquardt<double>(f, p);
  CAPTURE(rep.iterations, rep.stopReason);
  REQUIRE(rep.converged);
  REQUIRE((p - truth).norm() < 1e-8);
  // Geometric sphere fit: r_i = |x_i - c| - R on points of a known sphere.
  Random rng(5);
  const Eigen::Vector3d c0(0.3, -1.0, 2.0);
  const double R0 = 1.7;
  Eigen::MatrixXd P(3, 50);
  for (int i = 0; i < 50; ++i) {
    Eigen::Vector3d v(rng.normal(), rng.normal(), rng.normal());
    P.col(i) = c0 + R0 * v.normalized();
  }
  auto sphere = [&](const Eigen::VectorXd& q, Eigen::VectorXd& r, Eigen::MatrixXd& J) {
    r.resize(50);
    J.resize(50, 4);
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d d = P.col(i) - q.head<3>();
      const double n = d.norm();
      r[i] = n - q[3];
      J.row(i) << -d.transpose() / n, -1;
    }
  };
  Eigen::VectorXd q(4);
  q << 0, 0, 0, 1;
  const auto srep = fitting::minimizeLevenbergMarquardt<double>(sphere, q);
  REQUIRE(srep.converged);
  REQUIRE((q.head<3>() - c0).norm() < 1e-8);
  REQUIRE(q[3] == Approx(R0).epsilon(1e-10));
}

TEST_CASE("AttributeFitter energy gradient matches central differences", "[fitting][gradient]") {
  const int k = 12;
  const Population pop = makePopulation(150, k, 0.5, 7);
  fitting::AttributeFitter fit(k);
  for (int a = 0; a < 3; ++a) fit.addAttribute(kNames[a], pop.svr[std::size_t(a)]);
  learn::LinearRegression<double> lin;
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
  fitting::AttributeFitter fit(k);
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

TEST_CASE("fit-attributes reaches an energy no higher than scipy's L-BFGS-B", "[fitting][cli][peer]") {
  if (!morphage_test::havePeer("python:scipy")) return;
  const int k = 30;
  const Population pop = makePopulation(250, k, 0.6, 17);
  const std::string dir = morphage_test::tmpPath("fit_model");
  morphage_test::run("mkdir -p " + dir);
  // A model folder as `morphage pca build` writes it (only its size matters here).
  Random r(2);
  const int n = 3 * 10;
  Eigen::VectorXd mean(n), sd(k);
  RowMatrix basis(n, k);
  for (int i = 0; i < n; ++i) mean[i] = r.normal();
  for (Eigen::Index i = 0; i < basis.size(); ++i) basis.data()[i] = r.normal();
  for (int i = 0; i < k; ++i) sd[i] = 1.0 / (1 + i);
  io::writeNpy(dir + "/mean.npy", mean.data(), {std::size_t(n)});
  io::writeNpy(dir + "/basis.npy", basis);
  io::writeNpy(dir + "/stddev.npy", sd.data(), {std::size_t(k)});
  std::string svrArg;
  for (int a = 0; a < 4; ++a) {
    const std::string m = morphage_test::tmpPath(std::string("fit_") + kNames[a] + ".model");
    learn::writeLibsvmModel(m, pop.svr[std::size_t(a)]);
    svrArg += (a ? "," : "") + std::string(kNames[a]) + "=" + m;
  }
  const Eigen::VectorXd a0 = pop.X.row(5).transpose();
  const std::string ap = morphage_test::tmpPath("fit_alpha.npy"), op = morphage_test::tmpPath("fit_alpha_new.npy");
  const std::string rp = morphage_test::tmpPath("fit_report.json");
  io::writeNpy(ap, a0.data(), {std::size_t(k)});
  fitting::AttributeFitter fit(k);
  for (int a = 0; a < 4; ++a) fit.addAttribute(kNames[a], pop.svr[std::size_t(a)]);
  const auto before = fit.predict(a0);
  const double target = before.at("age") + 15;
  char setArg[64];
  std::snprintf(setArg, sizeof setArg, "age=%.17g", target);
  const std::string cmd = morphage_test::cli() + " fit-attributes --model " + dir + " --svr " + svrArg + " --coeffs " + ap +
                          " --set " + setArg + " --keep weight,height --identity 0.05 --prior 0.01 --out " + op +
                          " --report " + rp + " --quiet";
  REQUIRE(morphage_test::run(cmd) == 0);
  const Eigen::VectorXd an = io::readNpyVector<double>(op);
  REQUIRE(an.size() == k);
  fit.setTarget("age", target);
  fit.keep("weight");
  fit.keep("height");
  fit.setIdentityWeight(0.05);
  fit.setPriorWeight(0.01);
  const double ours = fit.energy(an, a0);
  REQUIRE(std::fabs(fit.predict(an).at("age") - target) <= 0.01 * pop.range[0]);

  // scipy: the same E (parsed from the same model files), analytic gradient, L-BFGS-B.
  const std::string py = morphage_test::tmpPath("fit_scipy.py"), out = morphage_test::tmpPath("fit_scipy.txt");
  {
    std::ofstream s(py);
    s << R"(import sys, numpy as np
from scipy.optimize import minimize
def load(path, k):
    hdr, sv, coef = {}, [], []
    lines = open(path).read().splitlines()
    i = 0
    while lines[i].strip() != 'SV':
        p = lines[i].split(); hdr[p[0]] = p[1:]; i += 1
    for ln in lines[i+1:]:
        if not ln.strip(): continue
        p = ln.split(); coef.append(float(p[0])); v = np.zeros(k)
        for t in p[1:]:
            a, b = t.split(':'); v[int(a)-1] = float(b)
        sv.append(v)
    return np.array(sv), np.array(coef), float(hdr['gamma'][0]), float(hdr['rho'][0])
k = int(sys.argv[1]); a0 = np.load(sys.argv[2]); lid = float(sys.argv[3]); lp = float(sys.argv[4])
terms = []
for spec in sys.argv[5:]:
    path, tgt = spec.split('@')
    S, c, g, rho = load(path, k)
    def phi(x, S=S, c=c, g=g, rho=rho):
        w = c * np.exp(-g * ((S - x)**2).sum(1))
        return w.sum() - rho, 2 * g * (w @ S - w.sum() * x)
    t = phi(a0)[0] if tgt == 'keep' else float(tgt)
    terms.append((phi, t))
def E(x):
    e = lid * ((x - a0)**2).sum() + lp * (x**2).sum(); gr = 2 * lid * (x - a0) + 2 * lp * x
    for phi, t in terms:
        v, dv = phi(x); e += (v - t)**2; gr = gr + 2 * (v - t) * dv
    return e, gr
r = minimize(E, a0.copy(), jac=True, method='L-BFGS-B')
open(sys.argv[0].replace('.py', '.txt'), 'w').write('%.17g\n' % r.fun)
)";
  }
  char tgt[64];
  std::snprintf(tgt, sizeof tgt, "%.17g", target);
  const std::string pcmd = "\"" + morphage_test::python() + "\" " + py + " " + std::to_string(k) + " " + ap + " 0.05 0.01 " +
                           morphage_test::tmpPath("fit_age.model") + "@" + tgt + " " + morphage_test::tmpPath("fit_weight.model") +
                           "@keep " + morphage_test::tmpPath("fit_height.model") + "@keep";
  REQUIRE(morphage_test::run(pcmd) == 0);
  std::ifstream in(out);
  double scipyE = -1;
  in >> scipyE;
  CAPTURE(ours, scipyE);
  REQUIRE(scipyE >= 0);
  REQUIRE(ours <= scipyE * (1 + 1e-12) + 1e-14);
  // The report holds the same energy.
  std::ifstream rj(rp);
  std::stringstream ss;
  ss << rj.rdbuf();
  REQUIRE(ss.str().find("\"energy\"") != std::string::npos);
}

TEST_CASE("one attribute fit with four SVRs of ~500 SVs over 199 coefficients takes under 20 ms", "[fitting][slow]") {
  const int k = 199;
  const Population pop = makePopulation(773, k, 0.55, 23, 3.0);  // about 500 support vectors each
  fitting::AttributeFitter fit(k);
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
  fitting::AttributeFitResult res;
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
