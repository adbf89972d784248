// Synthetic attribute data shared by the learn tests and the `morphage svr` CLI test: rows
// ~ N(0, I_d) with a smooth nonlinear attribute plus noise (synthetic, documented as such).
#pragma once

#include <morphage/core/random.hpp>

#include <Eigen/Core>

#include <cmath>
#include <cstdint>

namespace learntest {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Synthetic attribute data: rows ~ N(0, I_d); y = 40 + 8 tanh(x0) + 3 x1 x2 + 2 sin(x3) + noise.
inline void makeData(int n, int d, std::uint64_t seed, RowMatrix& X, Eigen::VectorXd& y, double noise = 0.5) {
  morphage::Random r(seed);
  X.resize(n, d);
  y.resize(n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < d; ++j) X(i, j) = r.normal();
    y[i] = 40 + 8 * std::tanh(X(i, 0)) + 3 * X(i, 1) * X(i, 2 % d) + 2 * std::sin(X(i, 3 % d)) + noise * r.normal();
  }
}

}  // namespace learntest
