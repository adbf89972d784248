/// \file count_model.hpp
/// The age-dependent wrinkle count model (thesis 5.3, eq. 5.8-5.10): the count at age a is
/// normal with mean m(a) and variance s2(a), both polynomials fitted by least squares.
#pragma once

#include <Eigen/Core>
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/random.hpp"

namespace morphage {

/// f(a) ~ N(m(a), s2(a)) with m(a) = sum_k mean[k] a^k and s2(a) = sum_k variance[k] a^k
/// (coefficients in ascending powers). The thesis uses m(a) = l2 a^2 + l1 a and the same form
/// for s2, fitted to the squared residuals of the mean fit; that is the default
/// (degree 2, no constant term). Evaluations clamp the mean and the variance at zero.
class WrinkleCountModel {
public:
  WrinkleCountModel() = default;
  WrinkleCountModel(std::vector<double> meanCoefficients, std::vector<double> varianceCoefficients)
      : mean_(std::move(meanCoefficients)), var_(std::move(varianceCoefficients)) {
    for (double c : mean_)
      if (!std::isfinite(c)) throw InvalidArgument("WrinkleCountModel: non-finite mean coefficient");
    for (double c : var_)
      if (!std::isfinite(c)) throw InvalidArgument("WrinkleCountModel: non-finite variance coefficient");
  }

  /// Least-squares fit to (age, count) pairs, one per face. `degree` >= 1; `constantTerm`
  /// adds the a^0 coefficient (the thesis has none). Needs at least as many distinct ages as
  /// coefficients.
  static WrinkleCountModel fit(const std::vector<double>& ages, const std::vector<double>& counts, int degree = 2,
                               bool constantTerm = false) {
    if (ages.size() != counts.size())
      throw InvalidArgument("WrinkleCountModel::fit: " + std::to_string(ages.size()) + " ages for " +
                            std::to_string(counts.size()) + " counts");
    if (degree < 1 || degree > 6) throw InvalidArgument("WrinkleCountModel::fit: degree must be in [1, 6]");
    morphage::requireFinite(ages.data(), ages.size(), "WrinkleCountModel::fit ages");
    morphage::requireFinite(counts.data(), counts.size(), "WrinkleCountModel::fit counts");
    const int first = constantTerm ? 0 : 1, nc = degree - first + 1;
    std::vector<double> distinct(ages);
    std::sort(distinct.begin(), distinct.end());
    distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
    if (int(distinct.size()) < nc)
      throw InvalidArgument("WrinkleCountModel::fit: " + std::to_string(distinct.size()) +
                            " distinct ages, need at least " + std::to_string(nc));
    const std::vector<double> m = polyFit(ages, counts, first, degree);
    std::vector<double> sq(ages.size());
    for (std::size_t i = 0; i < ages.size(); ++i) {
      const double r = counts[i] - evalPoly(m, ages[i]);
      sq[i] = r * r;
    }
    const std::vector<double> v = polyFit(ages, sq, first, degree);
    return WrinkleCountModel(m, v);
  }

  const std::vector<double>& meanCoefficients() const noexcept { return mean_; }
  const std::vector<double>& varianceCoefficients() const noexcept { return var_; }

  /// m(a), clamped at 0.
  double mean(double age) const { return std::max(0.0, evalPoly(mean_, age)); }
  /// s2(a), clamped at 0.
  double variance(double age) const { return std::max(0.0, evalPoly(var_, age)); }

  /// A count: max(0, round(x)) with x ~ N(m(a), s2(a)). Its expectation equals m(a) up to the
  /// clamping at zero (negligible when m(a) > 2 sqrt(s2(a))).
  int draw(double age, Random& rng) const {
    const double x = rng.normal(mean(age), std::sqrt(variance(age)));
    return int(std::max(0.0, std::round(x)));
  }

  /// Polynomial in ascending powers.
  static double evalPoly(const std::vector<double>& c, double a) {
    double s = 0;
    for (std::size_t k = c.size(); k-- > 0;) s = s * a + c[k];
    return s;
  }

private:
  // Coefficients for powers first..degree (lower ones zero), scaled ages for conditioning.
  static std::vector<double> polyFit(const std::vector<double>& x, const std::vector<double>& y, int first, int degree) {
    double scale = 0;
    for (double a : x) scale = std::max(scale, std::abs(a));
    if (scale == 0) scale = 1;
    const int nc = degree - first + 1;
    Eigen::MatrixXd A(Eigen::Index(x.size()), nc);
    Eigen::VectorXd b(Eigen::Index(x.size()));
    for (std::size_t i = 0; i < x.size(); ++i) {
      for (int k = 0; k < nc; ++k) A(Eigen::Index(i), k) = std::pow(x[i] / scale, first + k);
      b[Eigen::Index(i)] = y[i];
    }
    const Eigen::VectorXd c = A.colPivHouseholderQr().solve(b);
    std::vector<double> out(std::size_t(degree + 1), 0.0);
    for (int k = 0; k < nc; ++k) out[std::size_t(first + k)] = c[k] / std::pow(scale, first + k);
    return out;
  }

  std::vector<double> mean_, var_;
};

}  // namespace morphage
