/// \file lbfgs.hpp
/// Limited-memory BFGS (Nocedal and Wright, Numerical Optimization, Alg. 7.4/7.5) with a
/// strong-Wolfe line search (their Alg. 3.5/3.6, safeguarded cubic interpolation in the zoom).
/// Header-only, on Eigen vectors; the objective is a callable `Scalar f(const Vector& x, Vector& g)`
/// returning the value and writing the gradient.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/progress.hpp"

namespace morphage {

/// Stopping rules and line-search constants.
struct LBFGSOptions {
  int memory = 10;                  ///< correction pairs kept (m)
  int maxIterations = 1000;
  int maxEvaluations = 5000;
  /// Converged when ||g||_inf <= gradientTolerance * scale, scale = gradientScale when > 0, else
  /// max(1, ||g0||_inf). A failed line search (no decrease representable in floating point) counts
  /// as converged when ||g||_inf <= 1e3 * gradientTolerance * scale.
  double gradientTolerance = 1e-10;
  /// Gradient scale for the tolerances (<= 0: from the start point); set it when warm-starting
  /// near a minimum, where the start gradient is already tiny.
  double gradientScale = 0.0;
  /// Converged when an iteration lowers f by less than this times max(1, |f|).
  double functionTolerance = 1e-16;
  double c1 = 1e-4;                 ///< sufficient decrease (Armijo) constant
  double c2 = 0.9;                  ///< curvature constant (strong Wolfe)
  int maxLineSearchSteps = 40;
};

/// What the minimisation did.
struct LBFGSReport {
  int iterations = 0;
  int evaluations = 0;
  double energy = 0.0;        ///< final f
  double initialEnergy = 0.0;
  double gradientNorm = 0.0;  ///< final ||g||_inf
  bool converged = false;
  std::string stopReason;     ///< "gradient", "function", "line search", "iterations", "evaluations"
};

namespace detail {
/// Minimiser of the cubic through (a, fa, ga), (b, fb, gb), clamped into [lo, hi].
inline double cubicMin(double a, double fa, double ga, double b, double fb, double gb, double lo, double hi) {
  const double d1 = ga + gb - 3 * (fa - fb) / (a - b);
  const double disc = d1 * d1 - ga * gb;
  double t;
  if (disc >= 0 && a != b) {
    const double d2 = std::copysign(std::sqrt(disc), b - a);
    t = b - (b - a) * (gb + d2 - d1) / (gb - ga + 2 * d2);
  } else {
    t = 0.5 * (a + b);
  }
  if (!std::isfinite(t)) t = 0.5 * (a + b);
  return std::min(std::max(t, lo), hi);
}
}  // namespace detail

/// Minimises f from x (updated in place). Never throws on slow convergence: see the report.
template <class Scalar, class F>
LBFGSReport minimizeLBFGS(F&& f, Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& x, const LBFGSOptions& opt = {},
                          const ProgressCallback& progress = {}) {
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  morphage::require(opt.memory >= 1, "minimizeLBFGS: memory must be >= 1");
  morphage::require(opt.c1 > 0 && opt.c1 < opt.c2 && opt.c2 < 1, "minimizeLBFGS: need 0 < c1 < c2 < 1");
  morphage::requireFinite(x, "minimizeLBFGS: start point");
  LBFGSReport rep;
  const Eigen::Index n = x.size();
  Vector g(n), gNew(n), xNew(n), d(n);
  double fx = double(f(x, g));
  rep.evaluations = 1;
  rep.initialEnergy = fx;
  if (!std::isfinite(fx) || !g.allFinite()) throw NumericalError("minimizeLBFGS: objective is not finite at the start");
  const double gScale = opt.gradientScale > 0 ? opt.gradientScale : std::max(1.0, double(g.cwiseAbs().maxCoeff()));
  std::deque<Vector> S, Y;
  std::deque<double> rhos;
  std::vector<double> alphas(std::size_t(opt.memory));
  auto finish = [&](const char* why, bool ok) {
    rep.energy = fx;
    rep.gradientNorm = n ? double(g.cwiseAbs().maxCoeff()) : 0.0;
    rep.converged = ok;
    rep.stopReason = why;
    return rep;
  };
  if (n == 0 || g.cwiseAbs().maxCoeff() <= opt.gradientTolerance * gScale) return finish("gradient", true);

  for (rep.iterations = 0; rep.iterations < opt.maxIterations;) {
    // Two-loop recursion: d = -H g.
    d = -g;
    const int m = int(S.size());
    for (int i = m - 1; i >= 0; --i) {
      alphas[std::size_t(i)] = rhos[std::size_t(i)] * double(S[std::size_t(i)].dot(d));
      d -= Scalar(alphas[std::size_t(i)]) * Y[std::size_t(i)];
    }
    if (m > 0) d *= Scalar(double(S.back().dot(Y.back())) / double(Y.back().squaredNorm()));
    for (int i = 0; i < m; ++i) {
      const double beta = rhos[std::size_t(i)] * double(Y[std::size_t(i)].dot(d));
      d += Scalar(alphas[std::size_t(i)] - beta) * S[std::size_t(i)];
    }
    double dg = double(d.dot(g));
    if (!(dg < 0)) {  // not a descent direction (numerical trouble): restart with steepest descent
      S.clear();
      Y.clear();
      rhos.clear();
      d = -g;
      dg = double(d.dot(g));
    }
    // Strong-Wolfe line search along d.
    double t = m == 0 ? std::min(1.0, 1.0 / double(g.norm())) : 1.0;
    double tPrev = 0, fPrev = fx, gPrev = dg;
    double fNew = fx, dgNew = dg;
    bool found = false;
    double lo = 0, hi = 0, flo = fx, fhi = fx, glo = dg, ghi = dg;
    bool zoom = false;
    for (int ls = 0; ls < opt.maxLineSearchSteps; ++ls) {
      if (rep.evaluations >= opt.maxEvaluations) break;
      if (zoom) {
        const double a = std::min(lo, hi), b = std::max(lo, hi), w = b - a;
        t = detail::cubicMin(lo, flo, glo, hi, fhi, ghi, a + 0.1 * w, b - 0.1 * w);
      }
      xNew = x + Scalar(t) * d;
      fNew = double(f(xNew, gNew));
      ++rep.evaluations;
      dgNew = double(gNew.dot(d));
      const bool finite = std::isfinite(fNew) && gNew.allFinite();
      if (!zoom) {
        if (!finite || fNew > fx + opt.c1 * t * dg || (ls > 0 && fNew >= fPrev)) {
          zoom = true;
          lo = tPrev; flo = fPrev; glo = gPrev;
          hi = t; fhi = finite ? fNew : std::numeric_limits<double>::max(); ghi = finite ? dgNew : 0.0;
          continue;
        }
        if (std::fabs(dgNew) <= -opt.c2 * dg) { found = true; break; }
        if (dgNew >= 0) {
          zoom = true;
          lo = t; flo = fNew; glo = dgNew;
          hi = tPrev; fhi = fPrev; ghi = gPrev;
          continue;
        }
        tPrev = t; fPrev = fNew; gPrev = dgNew;
        t = std::min(2.0 * t, 1e10);
      } else {
        if (!finite || fNew > fx + opt.c1 * t * dg || fNew >= flo) {
          hi = t; fhi = finite ? fNew : std::numeric_limits<double>::max(); ghi = finite ? dgNew : 0.0;
        } else {
          if (std::fabs(dgNew) <= -opt.c2 * dg) { found = true; break; }
          if (dgNew * (hi - lo) >= 0) { hi = lo; fhi = flo; ghi = glo; }
          lo = t; flo = fNew; glo = dgNew;
        }
        // Stop once the bracket is too short to change f beyond rounding.
        if (std::fabs(hi - lo) <= 1e-16 * std::max(1.0, std::fabs(lo)) ||
            std::fabs(hi - lo) * std::fabs(dg) <= 4 * std::numeric_limits<double>::epsilon() * std::fabs(fx))
          break;
      }
    }
    if (!found) {
      // Accept the best decrease seen if any (the zoom's low end), else stop.
      if (zoom && flo < fx && lo > 0) {
        xNew = x + Scalar(lo) * d;
        fNew = double(f(xNew, gNew));
        ++rep.evaluations;
        t = lo;
      } else {
        const bool ok = g.cwiseAbs().maxCoeff() <= 1e3 * opt.gradientTolerance * gScale;
        return finish(rep.evaluations >= opt.maxEvaluations ? "evaluations" : "line search", ok);
      }
    }
    ++rep.iterations;
    Vector s = xNew - x, yv = gNew - g;
    const double sy = double(s.dot(yv));
    const double fOld = fx;
    x.swap(xNew);
    g.swap(gNew);
    fx = fNew;
    if (sy > 1e-14 * double(yv.squaredNorm())) {
      if (int(S.size()) == opt.memory) {
        S.pop_front();
        Y.pop_front();
        rhos.pop_front();
      }
      S.push_back(std::move(s));
      Y.push_back(std::move(yv));
      rhos.push_back(1.0 / sy);
    }
    reportProgress(progress, "L-BFGS", std::size_t(rep.iterations), std::size_t(opt.maxIterations));
    if (g.cwiseAbs().maxCoeff() <= opt.gradientTolerance * gScale) return finish("gradient", true);
    if (fOld - fx <= opt.functionTolerance * std::max(1.0, std::fabs(fx))) return finish("function", true);
    if (rep.evaluations >= opt.maxEvaluations) return finish("evaluations", false);
  }
  return finish("iterations", false);
}

}  // namespace morphage
