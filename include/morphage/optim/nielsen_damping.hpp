/// \file nielsen_damping.hpp
/// Nielsen's damping schedule for Levenberg-Marquardt-type solvers (Nielsen 1999; Madsen,
/// Nielsen and Tingleff, "Methods for non-linear least squares problems", eq. 3.16). Shared by
/// minimizeLevenbergMarquardt and AttributeFitter's Gauss-Newton steps.
#pragma once

#include <algorithm>
#include <cmath>

namespace morphage {

/// Nielsen's update of the Levenberg-Marquardt damping mu from the gain ratio rho (actual over
/// predicted decrease): shrink smoothly after a good step, grow geometrically after a bad one.
struct NielsenDamping {
  double mu;       ///< current damping
  double nu = 2.0;
  void accepted(double rho) {
    mu *= std::max(1.0 / 3.0, 1.0 - std::pow(2 * rho - 1, 3));
    nu = 2;
  }
  void rejected() {
    mu *= nu;
    nu *= 2;
  }
};

}  // namespace morphage
