/// \file attribute_fitter.hpp
/// Attribute fitting (thesis 4.2, eq. 4.19, B.1-B.2; face from skull 4.2.3, eq. 4.27, B.5-B.7):
/// find model coefficients alpha (k, in the model's standardised units: shape = mean +
/// U diag(sigma) alpha) minimising
///
///   E(alpha) = sum_i w_i (Phi_i(alpha) - a_i)^2                 attributes (SVR or linear)
///            + lambda_id ||alpha - alpha_org||^2                  identity (4.2, [8])
///            + lambda_p  ||alpha||^2                              prior
///            + sum_m w_m (g_m(shape(alpha)) - t_m)^2             measurements on the shape
///            + lambda_s  ||beta - M alpha||^2                     skull term (4.27)
///
/// Attributes with a target are "set"; attributes the user holds fixed get the target
/// Phi_i(alpha_org) (their prediction for the original face) and the weight `fixedWeight`
/// (1 by default, i.e. exactly the E above with w_i = 1: a quadratic penalty, not a hard
/// constraint; raise fixedWeight for a tighter hold). Attributes with neither are free.
/// Minimised with the header-only L-BFGS (fitting/lbfgs.hpp) from alpha_org (or a warm start).
/// SVR attributes are evaluated together: all support vectors are stacked so one matrix-vector
/// product gives every squared distance and one more gives the whole gradient.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/optim/lbfgs.hpp"
#include "morphage/optim/levenberg_marquardt.hpp"
#include "morphage/learn/linear_regression.hpp"
#include "morphage/learn/svr_gradient.hpp"
#include "morphage/learn/svr_model.hpp"

namespace morphage {

/// Result of one attribute fit.
struct AttributeFitResult {
  Eigen::VectorXd alpha;                      ///< fitted coefficients (k)
  LBFGSReport report;                         ///< iterations, final energy, convergence
  std::map<std::string, double> attributes;   ///< Phi_i(alpha) for every attribute
  std::map<std::string, double> targets;      ///< the target used for each set or fixed attribute
};

/// Fits model coefficients to attribute targets (see the file comment for E).
class AttributeFitter {
public:
  using Vector = Eigen::VectorXd;
  using Matrix = Eigen::MatrixXd;
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  /// Measurement on the reconstructed shape s (n): returns g(s), writes dg/ds (n).
  using Measurement = std::function<double(const Vector& shape, Vector& gradient)>;

  /// k: number of model coefficients.
  explicit AttributeFitter(Eigen::Index k) : k_(k) {
    morphage::require(k >= 1, "AttributeFitter: need at least one coefficient");
  }

  Eigen::Index numCoefficients() const { return k_; }

  /// Adds an SVR attribute (RBF, LIBSVM model) over the k coefficients.
  template <class S>
  void addAttribute(const std::string& name, const SVRModel<S>& model) {
    morphage::require(model.dimension() <= k_, "AttributeFitter::addAttribute(" + name + "): the model uses " +
                                                 std::to_string(model.dimension()) + " features, there are " +
                                                 std::to_string(k_) + " coefficients");
    Attr a;
    a.name = name;
    a.svr = SVRGradient<double>(model, k_);
    a.isSvr = true;
    insert(std::move(a));
  }
  /// Adds a linear attribute a(alpha) = w^T alpha + b (thesis 4.1; the comparison of Figure 6.1).
  template <class S>
  void addAttribute(const std::string& name, const LinearRegression<S>& lin) {
    morphage::require(lin.weights.size() == k_, "AttributeFitter::addAttribute(" + name + "): " +
                                                  std::to_string(lin.weights.size()) + " weights for " +
                                                  std::to_string(k_) + " coefficients");
    Attr a;
    a.name = name;
    a.w = lin.weights.template cast<double>();
    a.b = double(lin.bias);
    a.isSvr = false;
    insert(std::move(a));
  }

  bool hasAttribute(const std::string& name) const { return find(name) != nullptr; }
  std::vector<std::string> attributeNames() const {
    std::vector<std::string> v;
    for (const auto& a : attrs_) v.push_back(a.name);
    return v;
  }

  /// Target value a_i for an attribute (weight w, default 1).
  void setTarget(const std::string& name, double value, double weight = 1.0) {
    Attr& a = get(name, "setTarget");
    morphage::require(std::isfinite(value), "AttributeFitter::setTarget(" + name + "): target is not finite");
    morphage::require(weight >= 0 && std::isfinite(weight), "AttributeFitter::setTarget(" + name + "): weight must be >= 0");
    if (a.isSvr) {
      // An RBF SVR's output is bounded: 0 < K <= 1, so Phi lies within -rho +- sum |coef_j|. A
      // target outside can never be reached, and the fit would "converge" with nothing changed.
      const double span = a.svr.coefficients().cwiseAbs().sum(), mid = -double(a.svr.rho());
      morphage::require(value >= mid - span && value <= mid + span,
                        "AttributeFitter::setTarget(" + name + "): target " + std::to_string(value) +
                            " is outside what the model can produce, [" + std::to_string(mid - span) + ", " +
                            std::to_string(mid + span) + "]");
    }
    a.mode = Mode::Set;
    a.target = value;
    a.weight = weight;
  }
  /// Holds an attribute at its prediction for alpha_org (weight fixedWeight()).
  void keep(const std::string& name) { get(name, "keep").mode = Mode::Keep; }
  /// Leaves an attribute free (no term).
  void release(const std::string& name) { get(name, "release").mode = Mode::Free; }

  void setIdentityWeight(double l) { requireWeight(l, "identity"); lambdaId_ = l; }
  void setPriorWeight(double l) { requireWeight(l, "prior"); lambdaP_ = l; }
  void setFixedWeight(double w) { requireWeight(w, "fixed"); fixedWeight_ = w; }
  double identityWeight() const { return lambdaId_; }
  double priorWeight() const { return lambdaP_; }
  double fixedWeight() const { return fixedWeight_; }

  /// Shape reconstruction for measurement terms: shape = mean + basis diag(stddev) alpha
  /// (mean n, basis n x k, stddev k), the PCAModel convention.
  template <class DM, class DB, class DS>
  void setShapeModel(const Eigen::MatrixBase<DM>& mean, const Eigen::MatrixBase<DB>& basis,
                     const Eigen::MatrixBase<DS>& stddev) {
    morphage::require(basis.cols() == k_ && stddev.size() == k_ && basis.rows() == mean.size(),
                    "AttributeFitter::setShapeModel: expected mean (n), basis (n x " + std::to_string(k_) +
                        "), stddev (" + std::to_string(k_) + "), got " + std::to_string(mean.size()) + ", " +
                        std::to_string(basis.rows()) + " x " + std::to_string(basis.cols()) + ", " +
                        std::to_string(stddev.size()));
    mean_ = mean.template cast<double>();
    B_ = basis.template cast<double>() * stddev.template cast<double>().asDiagonal();
  }
  /// Same from any model with mean(), basis(), stddev() (e.g. model::PCAModel).
  template <class Model>
  void setShapeModel(const Model& m) { setShapeModel(m.mean(), m.basis(), m.stddev()); }

  /// Adds w (g(shape) - target)^2; needs setShapeModel first.
  void addMeasurement(const std::string& name, Measurement g, double target, double weight = 1.0) {
    morphage::require(B_.cols() == k_, "AttributeFitter::addMeasurement(" + name + "): call setShapeModel first");
    morphage::require(bool(g), "AttributeFitter::addMeasurement(" + name + "): empty function");
    requireWeight(weight, "measurement " + name);
    measurements_.push_back({name, std::move(g), target, weight});
  }

  /// Skull term lambda ||beta - M alpha||^2 (4.27): M (ms x k) maps face coefficients to skull
  /// coefficients (a RidgeMap's matrix), beta (ms) the given skull's coefficients.
  template <class DM, class DB>
  void setSkullTerm(const Eigen::MatrixBase<DM>& M, const Eigen::MatrixBase<DB>& beta, double lambda = 1.0) {
    morphage::require(M.cols() == k_ && M.rows() == beta.size(),
                    "AttributeFitter::setSkullTerm: M must be ms x " + std::to_string(k_) + " and beta ms, got " +
                        std::to_string(M.rows()) + " x " + std::to_string(M.cols()) + " and " + std::to_string(beta.size()));
    requireWeight(lambda, "skull");
    M_ = M.template cast<double>();
    beta_ = beta.template cast<double>();
    morphage::requireFinite(M_, "AttributeFitter::setSkullTerm: M");
    morphage::requireFinite(beta_, "AttributeFitter::setSkullTerm: beta");
    lambdaS_ = lambda;
  }
  void clearSkullTerm() { M_.resize(0, 0); beta_.resize(0); lambdaS_ = 0; }

  /// L-BFGS settings (the final, polishing stage).
  LBFGSOptions& options() { return opt_; }
  /// Iterations of the Levenberg-Marquardt (Gauss-Newton) stage that precedes L-BFGS; 0 fits
  /// with L-BFGS alone. The residual structure (few attribute rows plus an isotropic quadratic)
  /// makes each step an R x R solve, so this stage reaches the minimum's neighbourhood in a few
  /// evaluations and L-BFGS then converges tightly from there.
  void setGaussNewtonIterations(int n) { gaussNewtonIterations_ = std::max(0, n); }

  /// Phi of every attribute at alpha.
  std::map<std::string, double> predict(const Vector& alpha) const {
    checkAlpha(alpha, "predict");
    std::map<std::string, double> out;
    for (const auto& a : attrs_) out[a.name] = a.isSvr ? a.svr.value(alpha) : a.w.dot(alpha) + a.b;
    return out;
  }

  /// Fits from alpha_org (start = alpha_org, or `start` when given: a warm start).
  AttributeFitResult fit(const Vector& alphaOrg, const Vector* start = nullptr, const ProgressCallback& progress = {}) const {
    checkAlpha(alphaOrg, "fit");
    Problem P = prepare(alphaOrg);
    Vector x = start ? *start : alphaOrg;
    checkAlpha(x, "fit (start)");
    AttributeFitResult res;
    int gnEvals = 0;
    double E = 0, g0 = 0;
    LBFGSOptions opt = opt_;
    if (gaussNewtonIterations_ > 0) {
      gnEvals = P.gaussNewton(x, gaussNewtonIterations_, E, g0);
      if (opt.gradientScale <= 0) opt.gradientScale = std::max(1.0, g0);  // tolerances relative to the start
    }
    auto f = [&](const Vector& a, Vector& g) { return P.energy(a, &g); };
    res.report = minimizeLBFGS<double>(f, x, opt, progress);
    res.report.evaluations += gnEvals;
    if (gaussNewtonIterations_ > 0) res.report.initialEnergy = P.energy(start ? *start : alphaOrg, nullptr);
    res.alpha = x;
    res.attributes = predict(x);
    for (std::size_t t = 0; t < P.names.size(); ++t) res.targets[P.names[t]] = P.targets[Eigen::Index(t)];
    return res;
  }

  /// E(alpha) and its gradient for the current settings and alpha_org (for tests/other solvers).
  double energy(const Vector& alpha, const Vector& alphaOrg, Vector* gradient = nullptr) const {
    checkAlpha(alpha, "energy");
    checkAlpha(alphaOrg, "energy");
    return prepare(alphaOrg).energy(alpha, gradient);
  }

  /// Age progression (thesis 6.1): fits attribute `name` to each target in turn, other settings
  /// unchanged, each fit warm-started from the previous result (ordered as given).
  std::vector<AttributeFitResult> progression(const Vector& alphaOrg, const std::string& name,
                                              const std::vector<double>& targets,
                                              const ProgressCallback& progress = {}) const {
    AttributeFitter f = *this;
    std::vector<AttributeFitResult> out;
    Vector warm = alphaOrg;
    for (std::size_t i = 0; i < targets.size(); ++i) {
      reportProgress(progress, "progression", i, targets.size());
      const Attr* a = find(name);
      f.setTarget(name, targets[i], a ? (a->mode == Mode::Set ? a->weight : 1.0) : 1.0);
      out.push_back(f.fit(alphaOrg, &warm));
      warm = out.back().alpha;
    }
    reportProgress(progress, "progression", targets.size(), targets.size());
    return out;
  }

private:
  enum class Mode { Free, Set, Keep };
  struct Attr {
    std::string name;
    bool isSvr = true;
    SVRGradient<double> svr;
    Vector w;
    double b = 0;
    Mode mode = Mode::Free;
    double target = 0, weight = 1;
  };
  struct Meas {
    std::string name;
    Measurement g;
    double target, weight;
  };

  /// The energy with everything precomputed: stacked SVRs, targets and weights.
  struct Problem {
    std::vector<std::string> names;
    Vector targets, weights, rhos, gammas;  // per active SVR term (then linear terms)
    RowMatrix S;                            // stacked support vectors
    Vector sq, coef;                        // norms and coefficients per stacked row
    std::vector<Eigen::Index> begin;        // row range of each SVR term
    Eigen::Index nSvr = 0;
    std::vector<Vector> linW;
    std::vector<double> linB;
    Vector alphaOrg;
    double lId = 0, lP = 0, lS = 0;
    const Matrix* M = nullptr;
    const Vector* beta = nullptr;
    const std::vector<Meas>* meas = nullptr;
    const Vector* mean = nullptr;
    const Matrix* B = nullptr;

    /// Values (T) and gradients (k x T) of all SVR terms in one pass over the stacked support
    /// vectors: each row's dot product, kernel weight and gradient contribution while the row
    /// is in cache (one read of the support vectors per evaluation). Serial on purpose: one
    /// evaluation is ~1e6 flops, where thread start-up and barriers cost more than they save.
    void evalSvr(const Vector& a, Vector& phi, Matrix& grads) const {
      const Eigen::Index k = a.size();
      phi.setZero(nSvr);
      grads.setZero(k, nSvr);
      if (nSvr == 0) return;
      const double aa = a.squaredNorm();
      Vector sw = Vector::Zero(nSvr);
      for (Eigen::Index t = 0; t < nSvr; ++t) {
        auto Vt = grads.col(t);
        double acc = 0;
        const double gt = gammas[t];
        for (Eigen::Index j = begin[std::size_t(t)]; j < begin[std::size_t(t) + 1]; ++j) {
          const auto row = S.row(j);
          const double d2 = std::max(0.0, sq[j] + aa - 2.0 * row.dot(a.transpose()));
          const double w = coef[j] * std::exp(-gt * d2);
          acc += w;
          Vt.noalias() += w * row.transpose();
        }
        sw[t] = acc;
      }
      for (Eigen::Index t = 0; t < nSvr; ++t) {
        phi[t] = sw[t] - rhos[t];
        grads.col(t) = 2.0 * gammas[t] * (grads.col(t) - sw[t] * a);
      }
    }

    /// Least-squares rows rho (R) and their Jacobian V (R x k) of every non-quadratic-prior
    /// term: E = ||rho||^2 + lId ||a - a0||^2 + lP ||a||^2.
    void residuals(const Vector& a, Vector& rho, Matrix& V) const {
      const Eigen::Index k = a.size();
      const Eigen::Index nLin = Eigen::Index(linW.size());
      const Eigen::Index ms = (lS > 0 && M && M->size()) ? M->rows() : 0;
      const Eigen::Index nm = meas ? Eigen::Index(meas->size()) : 0;
      const Eigen::Index R = nSvr + nLin + ms + nm;
      rho.resize(R);
      V.resize(R, k);
      Vector phi;
      Matrix G;
      evalSvr(a, phi, G);
      for (Eigen::Index t = 0; t < nSvr; ++t) {
        const double sw = std::sqrt(weights[t]);
        rho[t] = sw * (phi[t] - targets[t]);
        V.row(t) = sw * G.col(t).transpose();
      }
      for (Eigen::Index t = 0; t < nLin; ++t) {
        const Eigen::Index ti = nSvr + t;
        const double sw = std::sqrt(weights[ti]);
        rho[ti] = sw * (linW[std::size_t(t)].dot(a) + linB[std::size_t(t)] - targets[ti]);
        V.row(ti) = sw * linW[std::size_t(t)].transpose();
      }
      Eigen::Index o = nSvr + nLin;
      if (ms > 0) {
        const double sl = std::sqrt(lS);
        rho.segment(o, ms) = sl * ((*M) * a - *beta);
        V.middleRows(o, ms) = sl * (*M);
        o += ms;
      }
      if (nm > 0) {
        const Vector s = *mean + (*B) * a;
        Vector gs(s.size());
        for (Eigen::Index m = 0; m < nm; ++m) {
          const Meas& me = (*meas)[std::size_t(m)];
          gs.setZero();
          const double v = me.g(s, gs);
          const double sw = std::sqrt(me.weight);
          rho[o + m] = sw * (v - me.target);
          V.row(o + m) = sw * (B->transpose() * gs).transpose();
        }
      }
    }

    double priorEnergy(const Vector& a) const {
      return (lId > 0 ? lId * (a - alphaOrg).squaredNorm() : 0.0) + (lP > 0 ? lP * a.squaredNorm() : 0.0);
    }
    Vector priorGradient(const Vector& a) const { return 2.0 * lId * (a - alphaOrg) + 2.0 * lP * a; }

    double energy(const Vector& a, Vector* grad) const {
      Vector rho;
      Matrix V;
      residuals(a, rho, V);
      if (grad) *grad = 2.0 * (V.transpose() * rho) + priorGradient(a);
      return rho.squaredNorm() + priorEnergy(a);
    }

    /// Levenberg-Marquardt on the residual form: steps solve
    /// (V^T V + (lId + lP + mu) I) d = -(V^T rho + lId (a - a0) + lP a) with the Woodbury identity
    /// (an R x R system, R = number of residual rows, instead of k x k). Returns evaluations.
    int gaussNewton(Vector& a, int maxIter, double& E, double& g0) const {
      Vector rho, rhoN;
      Matrix V, VN;
      residuals(a, rho, V);
      g0 = (2.0 * (V.transpose() * rho) + priorGradient(a)).cwiseAbs().maxCoeff();
      int evals = 1;
      E = rho.squaredNorm() + priorEnergy(a);
      const double lam = lId + lP;
      NielsenDamping damping{1e-6 * std::max(1e-12, V.rowwise().squaredNorm().maxCoeff()) + 1e-12};
      double& mu = damping.mu;
      for (int it = 0; it < maxIter; ++it) {
        const Vector b = -(V.transpose() * rho + 0.5 * priorGradient(a));
        const double c = lam + mu;
        Matrix Sm = V * V.transpose();
        Sm.diagonal().array() += c;
        const Vector Vb = V * b;
        const Vector d = (b - V.transpose() * Sm.ldlt().solve(Vb)) / c;
        if (!d.allFinite()) break;
        const Vector aN = a + d;
        residuals(aN, rhoN, VN);
        ++evals;
        const double EN = rhoN.squaredNorm() + priorEnergy(aN);
        // Predicted decrease of the (damped) Gauss-Newton model.
        const double pred = -(2.0 * d.dot(-b) + (V * d).squaredNorm() + lam * d.squaredNorm());
        const double ratio = pred > 0 ? (E - EN) / pred : -1.0;
        if (ratio > 0 && std::isfinite(EN)) {
          const double dec = E - EN;
          a = aN;
          rho.swap(rhoN);
          V.swap(VN);
          E = EN;
          damping.accepted(ratio);
          if (dec <= 1e-12 * E) break;  // at the rounding level; L-BFGS checks and polishes
        } else {
          damping.rejected();
          if (mu > 1e12 * (1 + lam)) break;
        }
      }
      return evals;
    }
  };

  Problem prepare(const Vector& alphaOrg) const {
    Problem P;
    P.alphaOrg = alphaOrg;
    P.lId = lambdaId_;
    P.lP = lambdaP_;
    P.lS = lambdaS_;
    P.M = &M_;
    P.beta = &beta_;
    P.meas = &measurements_;
    P.mean = &mean_;
    P.B = &B_;
    std::vector<const Attr*> svrs, lins;
    for (const auto& a : attrs_)
      if (a.mode != Mode::Free) (a.isSvr ? svrs : lins).push_back(&a);
    const Eigen::Index nt = Eigen::Index(svrs.size() + lins.size());
    P.targets.resize(nt);
    P.weights.resize(nt);
    P.rhos.resize(Eigen::Index(svrs.size()));
    P.gammas.resize(Eigen::Index(svrs.size()));
    Eigen::Index rows = 0;
    for (const Attr* a : svrs) rows += a->svr.numSupportVectors();
    P.S.resize(rows, k_);
    P.sq.resize(rows);
    P.coef.resize(rows);
    P.begin.push_back(0);
    Eigen::Index t = 0, r0 = 0;
    auto targetOf = [&](const Attr* a) {
      P.names.push_back(a->name);
      if (a->mode == Mode::Set) {
        P.targets[t] = a->target;
        P.weights[t] = a->weight;
      } else {
        P.targets[t] = a->isSvr ? a->svr.value(alphaOrg) : a->w.dot(alphaOrg) + a->b;
        P.weights[t] = fixedWeight_;
      }
    };
    for (const Attr* a : svrs) {
      targetOf(a);
      const Eigen::Index n = a->svr.numSupportVectors();
      P.S.middleRows(r0, n) = a->svr.supportVectors();
      P.sq.segment(r0, n) = a->svr.supportVectorSquaredNorms();
      P.coef.segment(r0, n) = a->svr.coefficients();
      P.rhos[t] = a->svr.rho();
      P.gammas[t] = a->svr.gamma();
      r0 += n;
      P.begin.push_back(r0);
      ++t;
    }
    P.nSvr = Eigen::Index(svrs.size());
    for (const Attr* a : lins) {
      targetOf(a);
      P.linW.push_back(a->w);
      P.linB.push_back(a->b);
      ++t;
    }
    return P;
  }

  void insert(Attr a) {
    morphage::require(!a.name.empty(), "AttributeFitter: attribute names must not be empty");
    morphage::require(!hasAttribute(a.name), "AttributeFitter: attribute '" + a.name + "' added twice");
    attrs_.push_back(std::move(a));
  }
  const Attr* find(const std::string& name) const {
    for (const auto& a : attrs_)
      if (a.name == name) return &a;
    return nullptr;
  }
  Attr& get(const std::string& name, const char* what) {
    for (auto& a : attrs_)
      if (a.name == name) return a;
    std::string known;
    for (const auto& a : attrs_) known += (known.empty() ? "" : ", ") + a.name;
    throw InvalidArgument(std::string("AttributeFitter::") + what + ": unknown attribute '" + name + "' (known: " +
                          (known.empty() ? "none" : known) + ")");
  }
  void checkAlpha(const Vector& a, const char* what) const {
    morphage::require(a.size() == k_, std::string("AttributeFitter::") + what + ": coefficient vector has " +
                                        std::to_string(a.size()) + " entries, expected " + std::to_string(k_));
    morphage::requireFinite(a, std::string("AttributeFitter::") + what + ": coefficients");
  }
  static void requireWeight(double w, const std::string& what) {
    morphage::require(w >= 0 && std::isfinite(w), "AttributeFitter: " + what + " weight must be finite and >= 0, got " +
                                                    std::to_string(w));
  }

  Eigen::Index k_;
  std::vector<Attr> attrs_;
  std::vector<Meas> measurements_;
  double lambdaId_ = 0.01, lambdaP_ = 0.0, lambdaS_ = 0.0, fixedWeight_ = 1.0;
  Vector mean_, beta_;
  Matrix B_, M_;
  LBFGSOptions opt_;
  int gaussNewtonIterations_ = 30;
};

}  // namespace morphage
