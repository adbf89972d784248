/// \file attribute_targets.hpp
/// The attribute fit shared by AgeProgression and faceFromSkull: every attribute term has a
/// target and a tolerance; residuals are counted in percent of the attribute's range; a term
/// that misses its tolerance gets its weight raised tenfold and the fit is repeated (at most 6
/// rounds); a fit that still misses throws NumericalError naming every term.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/fitting/attribute_fitter.hpp"
#include "morphage/learn/linear_regression.hpp"
#include "morphage/learn/svr_model.hpp"

namespace morphage {
namespace detail {

struct AgingFitTerm {
  std::string name;
  const SVRModel<double>* svr = nullptr;            ///< one of svr / linear
  const LinearRegression<double>* linear = nullptr;
  double target = 0, tolerance = 0, range = 1;       ///< tolerance in attribute units

  double value(const Eigen::VectorXd& a) const { return svr ? double(svr->predict(a)) : double(linear->predict(a)); }
};

/// Fits coefficients from `start` (identity term towards `org`); `extra` adds further terms
/// (e.g. the skull term). `rounds` receives the rounds used.
inline Eigen::VectorXd agingFitAttributes(const std::vector<AgingFitTerm>& terms, const Eigen::VectorXd& org,
                                          const Eigen::VectorXd& start, double identityWeight,
                                          const std::function<void(AttributeFitter&)>& extra, const std::string& what,
                                          int& rounds) {
  std::vector<double> w(terms.size(), 1.0);
  Eigen::VectorXd alpha = start;
  for (rounds = 1; rounds <= 6; ++rounds) {
    AttributeFitter f(org.size());
    f.setIdentityWeight(identityWeight);
    if (extra) extra(f);
    for (std::size_t i = 0; i < terms.size(); ++i) {
      const AgingFitTerm& t = terms[i];
      if (t.svr) f.addAttribute(t.name, *t.svr);
      else f.addAttribute(t.name, *t.linear);
      const double unit = 0.01 * t.range;  // residuals in percent of the range
      f.setTarget(t.name, t.target, w[i] / (unit * unit));
    }
    alpha = f.fit(org, &alpha).alpha;
    bool ok = true;
    for (std::size_t i = 0; i < terms.size(); ++i)
      if (!(std::abs(terms[i].value(alpha) - terms[i].target) <= terms[i].tolerance)) {
        ok = false;
        w[i] *= 10;
      }
    if (ok) return alpha;
  }
  rounds = 6;
  std::string msg = what + " did not converge:";
  char b[96];
  for (const auto& t : terms) {
    std::snprintf(b, sizeof b, " %s %g (wanted %g +- %g)", t.name.c_str(), t.value(alpha), t.target, t.tolerance);
    msg += b;
  }
  throw NumericalError(msg);
}

}  // namespace detail
}  // namespace morphage
