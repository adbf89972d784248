// A synthetic population shared by the attribute-fitter tests and the `morphage fit-attributes`
// CLI test: coefficients ~ N(0, I), four smooth nonlinear attributes plus noise ("age",
// "weight", "height", "sex"), each learnt by a nu-SVR.
#pragma once

#include <morphage/core/random.hpp>
#include <morphage/learn/nu_svr.hpp>
#include <morphage/learn/svr_model.hpp>

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <vector>

#include "learn/learn_support.hpp"

namespace fittest {

using learntest::RowMatrix;

/// Synthetic attributes of coefficient vectors: four smooth nonlinear functions plus noise.
inline Eigen::VectorXd attribute(const RowMatrix& X, int which, morphage::Random& r) {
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
  std::vector<morphage::SVRModel<double>> svr;
  std::vector<double> range;
};

inline Population makePopulation(int n, int k, double nu, std::uint64_t seed, double C = 30) {
  Population p;
  morphage::Random r(seed);
  p.X.resize(n, k);
  for (Eigen::Index i = 0; i < p.X.size(); ++i) p.X.data()[i] = r.normal();
  for (int a = 0; a < 4; ++a) {
    const Eigen::VectorXd y = attribute(p.X, a, r);
    morphage::NuSVRParams prm;
    prm.nu = nu;
    prm.C = a == 3 ? C / 30 : C;
    prm.gamma = 0.5 / k;
    p.svr.push_back(morphage::trainNuSVR(p.X, y, prm));
    p.range.push_back(y.maxCoeff() - y.minCoeff());
  }
  return p;
}

inline const char* const kNames[4] = {"age", "weight", "height", "sex"};

}  // namespace fittest
