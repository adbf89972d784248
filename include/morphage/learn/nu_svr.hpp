/// \file nu_svr.hpp
/// nu-Support Vector Regression with an RBF kernel (thesis 4.2.1, eq. 4.21), solving the same
/// dual LIBSVM solves for `svm-train -s 4 -t 2` (Chang and Lin, "LIBSVM", sec. 4.2 / 6):
///
///   min_{a, a*}  1/2 (a - a*)^T K (a - a*) + y^T (a - a*)
///   s.t.  e^T (a - a*) = 0,  e^T (a + a*) = C l nu,  0 <= a_i, a*_i <= C,
///
/// written with 2l variables (a*, a) and labels (+1, -1). The solver is LIBSVM's Solver_NU:
/// second-order working-set selection within each label class (WSS3 of Fan, Chen and Lin 2005),
/// shrinking with gradient reconstruction, float kernel values, stopping when the maximal
/// violation falls below eps, and rho (= -b) and the tube width epsilon from the KKT conditions
/// exactly as LIBSVM computes them, so the models agree with svm-train's. What differs is how
/// kernel values are produced (RBFKernelColumns: a single matrix product for the whole kernel
/// matrix when it fits the memory budget, vectorised columns in an LRU cache otherwise).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/learn/rbf_kernel_columns.hpp"
#include "morphage/learn/svr_model.hpp"

namespace morphage {

/// Parameters of nu-SVR training; defaults are LIBSVM's (`-n 0.5 -c 1 -e 0.001 -h 1 -m 100`),
/// except gamma, which LIBSVM defaults to 1/d and which must be given here (<= 0 means 1/d).
struct NuSVRParams {
  double nu = 0.5;            ///< in (0, 1]: bound on the fraction of errors / support vectors
  double C = 1.0;             ///< > 0: upper bound of the dual variables
  double gamma = 0.0;         ///< RBF width; <= 0 selects 1 / (number of features) as LIBSVM does
  double eps = 1e-3;          ///< stopping tolerance on the maximal KKT violation
  bool shrinking = true;      ///< LIBSVM's -h
  double cacheMB = 100.0;     ///< kernel memory budget in MB (full matrix precomputed when it fits)

  /// nu, C, gamma and eps rounded to float. Debian's svm-train (libsvm-tools 3.24) parses its
  /// -n -c -g -e options as float, so training with these values reproduces its models to the
  /// last digit (with the values as given, results differ within the stopping tolerance).
  NuSVRParams roundedToFloat() const {
    NuSVRParams p = *this;
    p.nu = double(float(nu));
    p.C = double(float(C));
    p.gamma = double(float(gamma));
    p.eps = double(float(eps));
    return p;
  }
};

/// What training did.
struct NuSVRReport {
  long iterations = 0;       ///< solver iterations (pair updates)
  bool converged = false;    ///< false when the iteration limit was hit
  double objective = 0.0;    ///< dual objective at the solution
  double rho = 0.0;          ///< offset (decision = sum coef K - rho)
  double epsilon = 0.0;      ///< width of the tube the solution found (LIBSVM prints it)
  long numSV = 0;            ///< support vectors (nonzero coefficients)
  long numBoundedSV = 0;     ///< support vectors at the bound |coef| = C
  double maxViolation = 0.0; ///< final maximal KKT violation
  bool kernelPrecomputed = false;
};

namespace detail {

/// LIBSVM's Solver with the Solver_NU specialisations, on the 2l-variable nu-SVR dual.
class SolverNU {
public:
  SolverNU(RBFKernelColumns& K, Eigen::Index l) : K_(K), l_(l) {}

  /// p: linear term (2l), y: +1/-1 (2l), alpha: initial/final (2l).
  void solve(const std::vector<double>& p0, const std::vector<signed char>& y0, std::vector<double>& alpha0,
             double C, double eps, bool shrinking, const ProgressCallback& progress, NuSVRReport& rep) {
    const int n = int(2 * l_);
    n_ = n;
    C_ = C;
    eps_ = eps;
    p_ = p0;
    y_ = y0;
    alpha_ = alpha0;
    sign_.resize(std::size_t(n));
    index_.resize(std::size_t(n));
    activeSet_.resize(std::size_t(n));
    for (int k = 0; k < n; ++k) {
      sign_[std::size_t(k)] = k < l_ ? 1 : -1;
      index_[std::size_t(k)] = k < l_ ? k : int(k - l_);
      activeSet_[std::size_t(k)] = k;
    }
    QD_.assign(std::size_t(n), 1.0);  // RBF: K(x, x) = 1 exactly
    buf_[0].resize(std::size_t(n));
    buf_[1].resize(std::size_t(n));
    status_.resize(std::size_t(n));
    for (int i = 0; i < n; ++i) updateStatus(i);
    activeSize_ = n;
    unshrink_ = false;

    // Gradient G = Q alpha + p and G_bar = sum over upper-bounded of C Q_i.
    G_.assign(p_.begin(), p_.end());
    Gbar_.assign(std::size_t(n), 0.0);
    for (int i = 0; i < n; ++i) {
      if (isLower(i)) continue;
      const float* Qi = getQ(i, n);
      const double ai = alpha_[std::size_t(i)];
      for (int j = 0; j < n; ++j) G_[std::size_t(j)] += ai * Qi[j];
      if (isUpper(i))
        for (int j = 0; j < n; ++j) Gbar_[std::size_t(j)] += C_ * Qi[j];
    }

    long iter = 0;
    const long maxIter = std::max<long>(10000000, long(n) > std::numeric_limits<int>::max() / 100
                                                      ? std::numeric_limits<int>::max()
                                                      : 100L * n);
    int counter = std::min(n, 1000) + 1;
    bool converged = false;
    while (iter < maxIter) {
      if (--counter == 0) {
        counter = std::min(n, 1000);
        if (shrinking) doShrinking();
        reportProgress(progress, "nu-SVR iterations", std::size_t(iter), 0);
      }
      int i = -1, j = -1;
      if (selectWorkingSet(i, j) != 0) {
        reconstructGradient();
        activeSize_ = n;
        if (selectWorkingSet(i, j) != 0) {
          converged = true;
          break;
        }
        counter = 1;  // shrink at the next iteration
      }
      ++iter;
      update(i, j);
    }
    if (!converged && activeSize_ < n) {
      reconstructGradient();
      activeSize_ = n;
    }
    double r = 0;
    rep.rho = calculateRho(r);
    rep.epsilon = -r;
    double v = 0;
    for (int i = 0; i < n; ++i) v += alpha_[std::size_t(i)] * (G_[std::size_t(i)] + p_[std::size_t(i)]);
    rep.objective = v / 2;
    rep.iterations = iter;
    rep.converged = converged;
    rep.maxViolation = lastViolation_;
    for (int i = 0; i < n; ++i) alpha0[std::size_t(activeSet_[std::size_t(i)])] = alpha_[std::size_t(i)];
  }

private:
  enum Status : unsigned char { Lower, Upper, Free };
  bool isUpper(int i) const { return status_[std::size_t(i)] == Upper; }
  bool isLower(int i) const { return status_[std::size_t(i)] == Lower; }
  bool isFree(int i) const { return status_[std::size_t(i)] == Free; }
  void updateStatus(int i) {
    const double a = alpha_[std::size_t(i)];
    status_[std::size_t(i)] = a >= C_ ? Upper : (a <= 0 ? Lower : Free);
  }

  /// Row i of Q (Q_ij = y_i y_j K(x_i, x_j) in the 2l variables) for j < len, in float.
  const float* getQ(int i, int len) {
    const float* col = K_.column(index_[std::size_t(i)]);
    float* b = buf_[next_].data();
    next_ = 1 - next_;
    const float si = float(sign_[std::size_t(i)]);
    for (int j = 0; j < len; ++j) b[j] = si * float(sign_[std::size_t(j)]) * col[index_[std::size_t(j)]];
    return b;
  }

  void swapIndex(int i, int j) {
    std::swap(sign_[std::size_t(i)], sign_[std::size_t(j)]);
    std::swap(index_[std::size_t(i)], index_[std::size_t(j)]);
    std::swap(QD_[std::size_t(i)], QD_[std::size_t(j)]);
    std::swap(y_[std::size_t(i)], y_[std::size_t(j)]);
    std::swap(G_[std::size_t(i)], G_[std::size_t(j)]);
    std::swap(status_[std::size_t(i)], status_[std::size_t(j)]);
    std::swap(alpha_[std::size_t(i)], alpha_[std::size_t(j)]);
    std::swap(p_[std::size_t(i)], p_[std::size_t(j)]);
    std::swap(activeSet_[std::size_t(i)], activeSet_[std::size_t(j)]);
    std::swap(Gbar_[std::size_t(i)], Gbar_[std::size_t(j)]);
  }

  /// Kernel column of variable i (real sample index) and the sign of variable i. Q_ij of the
  /// 2l-variable problem is sign_i sign_j K(index_i, index_j); sign flips are exact in float, so
  /// using the column directly gives the same numbers as LIBSVM's gathered float rows.
  const float* kcol(int i) { return K_.column(index_[std::size_t(i)]); }
  float q(const float* col, int i, int j) const {
    return float(sign_[std::size_t(i)]) * float(sign_[std::size_t(j)]) * col[index_[std::size_t(j)]];
  }

  void update(int i, int j) {
    const int as = activeSize_;
    const float* Ki = kcol(i);
    const float* Kj = kcol(j);
    const double Qij = q(Ki, i, j);
    const double Ci = C_, Cj = C_;
    const double oldAi = alpha_[std::size_t(i)], oldAj = alpha_[std::size_t(j)];
    double& ai = alpha_[std::size_t(i)];
    double& aj = alpha_[std::size_t(j)];
    constexpr double TAU = 1e-12;
    if (y_[std::size_t(i)] != y_[std::size_t(j)]) {
      double quad = QD_[std::size_t(i)] + QD_[std::size_t(j)] + 2 * Qij;
      if (quad <= 0) quad = TAU;
      const double delta = (-G_[std::size_t(i)] - G_[std::size_t(j)]) / quad;
      const double diff = ai - aj;
      ai += delta;
      aj += delta;
      if (diff > 0) {
        if (aj < 0) { aj = 0; ai = diff; }
      } else {
        if (ai < 0) { ai = 0; aj = -diff; }
      }
      if (diff > Ci - Cj) {
        if (ai > Ci) { ai = Ci; aj = Ci - diff; }
      } else {
        if (aj > Cj) { aj = Cj; ai = Cj + diff; }
      }
    } else {
      double quad = QD_[std::size_t(i)] + QD_[std::size_t(j)] - 2 * Qij;
      if (quad <= 0) quad = TAU;
      const double delta = (G_[std::size_t(i)] - G_[std::size_t(j)]) / quad;
      const double sum = ai + aj;
      ai -= delta;
      aj += delta;
      if (sum > Ci) {
        if (ai > Ci) { ai = Ci; aj = sum - Ci; }
      } else {
        if (aj < 0) { aj = 0; ai = sum; }
      }
      if (sum > Cj) {
        if (aj > Cj) { aj = Cj; ai = sum - Cj; }
      } else {
        if (ai < 0) { ai = 0; aj = sum; }
      }
    }
    const double dai = ai - oldAi, daj = aj - oldAj;
    double* G = G_.data();
    const int* idx = index_.data();
    const signed char* sg = sign_.data();
    // Q_ik = s_i s_k K: fold s_i into the step, apply s_k per element (exact sign flips).
    const double si = sg[i], sj = sg[j];
    const double di = si * dai, dj = sj * daj;
    for (int k = 0; k < as; ++k) {
      const double t = double(Ki[idx[k]]) * di + double(Kj[idx[k]]) * dj;
      G[k] += sg[k] > 0 ? t : -t;
    }
    const bool ui = isUpper(i), uj = isUpper(j);
    updateStatus(i);
    updateStatus(j);
    if (ui != isUpper(i)) {
      const float* Q = getQ(i, n_);
      const double s = ui ? -Ci : Ci;
      for (int k = 0; k < n_; ++k) Gbar_[std::size_t(k)] += s * Q[k];
    }
    if (uj != isUpper(j)) {
      const float* Q = getQ(j, n_);
      const double s = uj ? -Cj : Cj;
      for (int k = 0; k < n_; ++k) Gbar_[std::size_t(k)] += s * Q[k];
    }
  }

  /// Second-order working set selection within the +1 and the -1 class (LIBSVM's Solver_NU).
  int selectWorkingSet(int& outI, int& outJ) {
    const double INF = std::numeric_limits<double>::infinity();
    constexpr double TAU = 1e-12;
    double Gmaxp = -INF, Gmaxp2 = -INF, Gmaxn = -INF, Gmaxn2 = -INF;
    int ip = -1, in = -1, jmin = -1;
    double objDiffMin = INF;
    const int as = activeSize_;
    const double* G = G_.data();
    for (int t = 0; t < as; ++t) {
      if (y_[std::size_t(t)] == +1) {
        if (!isUpper(t) && -G[t] >= Gmaxp) { Gmaxp = -G[t]; ip = t; }
      } else {
        if (!isLower(t) && G[t] >= Gmaxn) { Gmaxn = G[t]; in = t; }
      }
    }
    const float* Kp = ip != -1 ? kcol(ip) : nullptr;
    const float* Kn = in != -1 ? kcol(in) : nullptr;
    for (int j = 0; j < as; ++j) {
      if (y_[std::size_t(j)] == +1) {
        if (!isLower(j)) {
          const double gd = Gmaxp + G[j];
          if (G[j] >= Gmaxp2) Gmaxp2 = G[j];
          if (gd > 0) {
            const double quad = QD_[std::size_t(ip)] + QD_[std::size_t(j)] - 2.0 * double(q(Kp, ip, j));
            const double od = quad > 0 ? -(gd * gd) / quad : -(gd * gd) / TAU;
            if (od <= objDiffMin) { jmin = j; objDiffMin = od; }
          }
        }
      } else {
        if (!isUpper(j)) {
          const double gd = Gmaxn - G[j];
          if (-G[j] >= Gmaxn2) Gmaxn2 = -G[j];
          if (gd > 0) {
            const double quad = QD_[std::size_t(in)] + QD_[std::size_t(j)] - 2.0 * double(q(Kn, in, j));
            const double od = quad > 0 ? -(gd * gd) / quad : -(gd * gd) / TAU;
            if (od <= objDiffMin) { jmin = j; objDiffMin = od; }
          }
        }
      }
    }
    lastViolation_ = std::max(Gmaxp + Gmaxp2, Gmaxn + Gmaxn2);
    if (lastViolation_ < eps_ || jmin == -1) return 1;
    outI = y_[std::size_t(jmin)] == +1 ? ip : in;
    outJ = jmin;
    return 0;
  }

  bool beShrunk(int i, double g1, double g2, double g3, double g4) const {
    const double Gi = G_[std::size_t(i)];
    if (isUpper(i)) return y_[std::size_t(i)] == +1 ? -Gi > g1 : -Gi > g4;
    if (isLower(i)) return y_[std::size_t(i)] == +1 ? Gi > g2 : Gi > g3;
    return false;
  }

  void doShrinking() {
    const double INF = std::numeric_limits<double>::infinity();
    double g1 = -INF, g2 = -INF, g3 = -INF, g4 = -INF;
    for (int i = 0; i < activeSize_; ++i) {
      const double Gi = G_[std::size_t(i)];
      if (!isUpper(i)) {
        if (y_[std::size_t(i)] == +1) { if (-Gi > g1) g1 = -Gi; }
        else if (-Gi > g4) g4 = -Gi;
      }
      if (!isLower(i)) {
        if (y_[std::size_t(i)] == +1) { if (Gi > g2) g2 = Gi; }
        else if (Gi > g3) g3 = Gi;
      }
    }
    if (!unshrink_ && std::max(g1 + g2, g3 + g4) <= eps_ * 10) {
      unshrink_ = true;
      reconstructGradient();
      activeSize_ = n_;
    }
    for (int i = 0; i < activeSize_; ++i) {
      if (beShrunk(i, g1, g2, g3, g4)) {
        --activeSize_;
        while (activeSize_ > i) {
          if (!beShrunk(activeSize_, g1, g2, g3, g4)) {
            swapIndex(i, activeSize_);
            break;
          }
          --activeSize_;
        }
      }
    }
  }

  void reconstructGradient() {
    if (activeSize_ == n_) return;
    for (int j = activeSize_; j < n_; ++j) G_[std::size_t(j)] = Gbar_[std::size_t(j)] + p_[std::size_t(j)];
    int nrFree = 0;
    for (int j = 0; j < activeSize_; ++j)
      if (isFree(j)) ++nrFree;
    if (double(nrFree) * n_ > 2.0 * activeSize_ * (n_ - activeSize_)) {
      for (int i = activeSize_; i < n_; ++i) {
        const float* Qi = getQ(i, activeSize_);
        for (int j = 0; j < activeSize_; ++j)
          if (isFree(j)) G_[std::size_t(i)] += alpha_[std::size_t(j)] * Qi[j];
      }
    } else {
      for (int i = 0; i < activeSize_; ++i) {
        if (!isFree(i)) continue;
        const float* Qi = getQ(i, n_);
        const double ai = alpha_[std::size_t(i)];
        for (int j = activeSize_; j < n_; ++j) G_[std::size_t(j)] += ai * Qi[j];
      }
    }
  }

  double calculateRho(double& r) const {
    const double INF = std::numeric_limits<double>::infinity();
    int nf1 = 0, nf2 = 0;
    double ub1 = INF, ub2 = INF, lb1 = -INF, lb2 = -INF, sf1 = 0, sf2 = 0;
    for (int i = 0; i < activeSize_; ++i) {
      const double Gi = G_[std::size_t(i)];
      if (y_[std::size_t(i)] == +1) {
        if (isUpper(i)) lb1 = std::max(lb1, Gi);
        else if (isLower(i)) ub1 = std::min(ub1, Gi);
        else { ++nf1; sf1 += Gi; }
      } else {
        if (isUpper(i)) lb2 = std::max(lb2, Gi);
        else if (isLower(i)) ub2 = std::min(ub2, Gi);
        else { ++nf2; sf2 += Gi; }
      }
    }
    const double r1 = nf1 > 0 ? sf1 / nf1 : (ub1 + lb1) / 2;
    const double r2 = nf2 > 0 ? sf2 / nf2 : (ub2 + lb2) / 2;
    r = (r1 + r2) / 2;
    return (r1 - r2) / 2;
  }

  RBFKernelColumns& K_;
  Eigen::Index l_;
  int n_ = 0, activeSize_ = 0, next_ = 0;
  double C_ = 1, eps_ = 1e-3, lastViolation_ = 0;
  bool unshrink_ = false;
  std::vector<double> p_, alpha_, G_, Gbar_, QD_;
  std::vector<signed char> y_, sign_;
  std::vector<int> index_, activeSet_;
  std::vector<Status> status_;
  std::vector<float> buf_[2];
};

}  // namespace detail

/// Trains a nu-SVR with RBF kernel on samples X (rows, l x d) and targets y (l).
/// Returns the model (support vectors are the samples with nonzero coefficient, in input order,
/// as svm-train stores them); `report` (optional) receives iterations, rho, epsilon, counts.
template <class DX, class DY>
SVRModel<double> trainNuSVR(const Eigen::MatrixBase<DX>& X, const Eigen::MatrixBase<DY>& y, NuSVRParams params,
                            NuSVRReport* report = nullptr, const ProgressCallback& progress = {}) {
  const Eigen::Index l = X.rows(), d = X.cols();
  morphage::require(l >= 2, "trainNuSVR: need at least 2 samples, got " + std::to_string(l));
  morphage::require(y.size() == l, "trainNuSVR: X has " + std::to_string(l) + " rows but y has " +
                                     std::to_string(y.size()) + " values");
  morphage::require(d >= 1, "trainNuSVR: X has no columns");
  morphage::require(l < Eigen::Index(std::numeric_limits<int>::max() / 4), "trainNuSVR: too many samples");
  morphage::require(params.nu > 0 && params.nu <= 1, "trainNuSVR: nu must be in (0, 1], got " + std::to_string(params.nu));
  morphage::require(params.C > 0 && std::isfinite(params.C), "trainNuSVR: C must be positive, got " + std::to_string(params.C));
  morphage::require(params.eps > 0 && std::isfinite(params.eps), "trainNuSVR: eps must be positive, got " + std::to_string(params.eps));
  morphage::require(std::isfinite(params.gamma), "trainNuSVR: gamma must be finite");
  morphage::require(params.cacheMB > 0, "trainNuSVR: cacheMB must be positive");
  RBFKernelColumns::RowMatrix Xd = X.template cast<double>();
  const Eigen::VectorXd yd = y.template cast<double>();
  morphage::requireFinite(Xd, "trainNuSVR: X");
  morphage::requireFinite(yd, "trainNuSVR: y");
  const double gamma = params.gamma > 0 ? params.gamma : 1.0 / double(d);

  reportProgress(progress, "kernel matrix", 0, 1);
  RBFKernelColumns K(Xd, gamma, std::size_t(params.cacheMB * 1024.0 * 1024.0));
  reportProgress(progress, "kernel matrix", 1, 1);

  // LIBSVM's initial point: the first nu*l/2 (in order) of both halves at C, then the rest.
  const std::size_t n = std::size_t(2 * l);
  std::vector<double> alpha2(n), p(n);
  std::vector<signed char> y2(n);
  double sum = params.C * params.nu * double(l) / 2;
  for (Eigen::Index i = 0; i < l; ++i) {
    const std::size_t a = std::size_t(i), b = std::size_t(i + l);
    alpha2[a] = alpha2[b] = std::min(sum, params.C);
    sum -= alpha2[a];
    p[a] = -yd[i];
    y2[a] = 1;
    p[b] = yd[i];
    y2[b] = -1;
  }
  NuSVRReport rep;
  rep.kernelPrecomputed = K.precomputed();
  detail::SolverNU solver(K, l);
  solver.solve(p, y2, alpha2, params.C, params.eps, params.shrinking, progress, rep);

  SVRModel<double> m;
  m.svmType = "nu_svr";
  m.gamma = gamma;
  m.rho = rep.rho;
  std::vector<Eigen::Index> svIdx;
  std::vector<double> coefs;
  for (Eigen::Index i = 0; i < l; ++i) {
    const double c = alpha2[std::size_t(i)] - alpha2[std::size_t(i + l)];
    if (std::fabs(c) > 0) {
      svIdx.push_back(i);
      coefs.push_back(c);
      if (std::fabs(c) >= params.C) ++rep.numBoundedSV;
    }
  }
  rep.numSV = long(svIdx.size());
  m.sv.resize(Eigen::Index(svIdx.size()), d);
  m.coef.resize(Eigen::Index(svIdx.size()));
  for (std::size_t j = 0; j < svIdx.size(); ++j) {
    m.sv.row(Eigen::Index(j)) = Xd.row(svIdx[j]);
    m.coef[Eigen::Index(j)] = coefs[j];
  }
  reportProgress(progress, "nu-SVR iterations", std::size_t(rep.iterations), std::size_t(rep.iterations));
  if (report) *report = rep;
  return m;
}

}  // namespace morphage
