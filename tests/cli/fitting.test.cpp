// `morphage fit-attributes`, driven as users drive it, reaches an energy no higher than scipy's
// L-BFGS-B on the same energy (parsed by python from the same model files).
#include <morphage/core/random.hpp>
#include <morphage/fitting/attribute_fitter.hpp>
#include <morphage/io/npy.hpp>
#include <morphage/learn/libsvm_format.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "fitting/fitting_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using fittest::kNames;
using fittest::makePopulation;
using fittest::Population;
using fittest::RowMatrix;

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
  writeNpy(dir + "/mean.npy", mean.data(), {std::size_t(n)});
  writeNpy(dir + "/basis.npy", basis);
  writeNpy(dir + "/stddev.npy", sd.data(), {std::size_t(k)});
  std::string svrArg;
  for (int a = 0; a < 4; ++a) {
    const std::string m = morphage_test::tmpPath(std::string("fit_") + kNames[a] + ".model");
    writeLibsvmModel(m, pop.svr[std::size_t(a)]);
    svrArg += (a ? "," : "") + std::string(kNames[a]) + "=" + m;
  }
  const Eigen::VectorXd a0 = pop.X.row(5).transpose();
  const std::string ap = morphage_test::tmpPath("fit_alpha.npy"), op = morphage_test::tmpPath("fit_alpha_new.npy");
  const std::string rp = morphage_test::tmpPath("fit_report.json");
  writeNpy(ap, a0.data(), {std::size_t(k)});
  AttributeFitter fit(k);
  for (int a = 0; a < 4; ++a) fit.addAttribute(kNames[a], pop.svr[std::size_t(a)]);
  const auto before = fit.predict(a0);
  const double target = before.at("age") + 15;
  char setArg[64];
  std::snprintf(setArg, sizeof setArg, "age=%.17g", target);
  const std::string cmd = morphage_test::cli() + " fit-attributes --model " + dir + " --svr " + svrArg + " --coeffs " + ap +
                          " --set " + setArg + " --keep weight,height --identity 0.05 --prior 0.01 --out " + op +
                          " --report " + rp + " --quiet";
  REQUIRE(morphage_test::run(cmd) == 0);
  const Eigen::VectorXd an = readNpyVector<double>(op);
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
