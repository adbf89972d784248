/// \file bspline_scattered_approx.hpp
/// Multilevel cubic B-spline approximation of scattered data (Lee, Wolberg and Shin 1997), as
/// used for the distance and length maps (thesis 5.2.4), in any dimension and for scalar or
/// vector values.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"

namespace morphage {

/// Multilevel B-spline approximation f: [lo, hi] in R^Dim -> R^Channels.
///
/// Level 0 has `initialSpans[d]` uniform spans per dimension d (initialSpans + 3 control
/// points, as ITK's `SetNumberOfControlPoints(initialSpans + 3)` for order 3); each further
/// level doubles the spans. Every level fits the residual of the previous ones with the LWS
/// closed form (per control point: sum_i w_i B^2 phi_i / sum_i w_i B^2, phi_i = B z_i /
/// sum B^2, w_i the point weights), and the levels are summed exactly by B-spline subdivision
/// ("refine and add"), so evaluation touches one lattice: 4^Dim control points per point,
/// and a separable pass per dimension on grids.
///
/// Points exactly on the upper domain edge belong to the last span (local parameter 1), and
/// points outside the domain by at most 1e-9 of its extent are clamped onto it; points further
/// out are rejected. `Channels` may be Eigen::Dynamic (the count is taken from the values).
/// Lattices are stored in C order (dimension 0 slowest, channel fastest).
template <int Dim, int Channels = 1, class Scalar = double>
class BSplineScatteredApprox {
  static_assert(Dim >= 1, "BSplineScatteredApprox: Dim must be >= 1");
  static_assert(Channels >= 1 || Channels == Eigen::Dynamic, "BSplineScatteredApprox: Channels must be >= 1 or Dynamic");

public:
  using Point = Eigen::Matrix<Scalar, Dim, 1>;
  using Value = Eigen::Matrix<Scalar, Channels, 1>;
  using Index = std::array<int, Dim>;
  using Real = std::array<Scalar, Dim>;

  /// What a fit did: RMS residual at the points after each level.
  struct Report {
    std::vector<double> rmsPerLevel;
    int levels = 0;
    Index finalSpans{};
  };

  BSplineScatteredApprox() = default;

  /// Domain [lo, hi] (hi > lo per dimension), spans of level 0 (>= 1) and number of levels (>= 1).
  BSplineScatteredApprox(const Real& lo, const Real& hi, const Index& initialSpans, int levels)
      : lo_(lo), hi_(hi), spans0_(initialSpans), levels_(levels) {
    for (int d = 0; d < Dim; ++d) {
      if (!(hi[d] > lo[d]) || !std::isfinite(double(lo[d])) || !std::isfinite(double(hi[d])))
        throw InvalidArgument("BSplineScatteredApprox: domain dimension " + std::to_string(d) + " is [" +
                              std::to_string(double(lo[d])) + ", " + std::to_string(double(hi[d])) +
                              "], expected finite lo < hi");
      if (initialSpans[d] < 1)
        throw InvalidArgument("BSplineScatteredApprox: initial spans must be >= 1, got " + std::to_string(initialSpans[d]) +
                              " in dimension " + std::to_string(d));
    }
    if (levels < 1 || levels > 30)
      throw InvalidArgument("BSplineScatteredApprox: levels must be in [1, 30], got " + std::to_string(levels));
    for (int d = 0; d < Dim; ++d) {
      const double s = double(initialSpans[d]) * std::ldexp(1.0, levels - 1);
      if (s > 1e7) throw InvalidArgument("BSplineScatteredApprox: " + std::to_string(levels) + " levels make too many spans");
      spans_[d] = int(s);
    }
  }

  /// Fits n points (rows of `points`, n x Dim) with values (n x C) and optional weights (n, > 0
  /// or >= 0; all zero or empty means unweighted). Replaces any previous fit.
  template <class DP, class DV>
  Report fit(const Eigen::MatrixBase<DP>& points, const Eigen::MatrixBase<DV>& values,
             const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& weights = {}, const ProgressCallback& progress = {}) {
    if (levels_ < 1) throw InvalidArgument("BSplineScatteredApprox::fit: not configured (use the domain constructor)");
    const Eigen::Index n = points.rows();
    if (points.cols() != Dim)
      throw InvalidArgument("BSplineScatteredApprox::fit: points have " + std::to_string(points.cols()) +
                            " columns, expected " + std::to_string(Dim));
    if (values.rows() != n)
      throw InvalidArgument("BSplineScatteredApprox::fit: " + std::to_string(values.rows()) + " values for " +
                            std::to_string(n) + " points");
    if (Channels != Eigen::Dynamic && values.cols() != Channels)
      throw InvalidArgument("BSplineScatteredApprox::fit: values have " + std::to_string(values.cols()) +
                            " columns, expected " + std::to_string(Channels));
    if (values.cols() < 1) throw InvalidArgument("BSplineScatteredApprox::fit: values need at least one column");
    if (weights.size() != 0 && weights.size() != n)
      throw InvalidArgument("BSplineScatteredApprox::fit: " + std::to_string(weights.size()) + " weights for " +
                            std::to_string(n) + " points");
    morphage::requireFinite(points, "BSplineScatteredApprox::fit points");
    morphage::requireFinite(values, "BSplineScatteredApprox::fit values");
    if (weights.size()) {
      morphage::requireFinite(weights, "BSplineScatteredApprox::fit weights");
      for (Eigen::Index i = 0; i < n; ++i)
        if (weights[i] < 0)
          throw InvalidArgument("BSplineScatteredApprox::fit: weight " + std::to_string(i) + " is negative");
    }
    C_ = int(values.cols());
    // Cell and local parameter of every point at the finest level; coarser levels derive theirs.
    std::vector<Scalar> local(std::size_t(n) * Dim);  // position in units of the finest spans
    for (Eigen::Index i = 0; i < n; ++i)
      for (int d = 0; d < Dim; ++d) {
        const double x = double(points(i, d));
        const double ext = double(hi_[d] - lo_[d]);
        double q = (x - double(lo_[d])) / ext;
        if (q < -1e-9 || q > 1 + 1e-9)
          throw InvalidArgument("BSplineScatteredApprox::fit: point " + std::to_string(i) + " coordinate " +
                                std::to_string(d) + " = " + std::to_string(x) + " is outside the domain [" +
                                std::to_string(double(lo_[d])) + ", " + std::to_string(double(hi_[d])) + "]");
        q = std::min(1.0, std::max(0.0, q));
        local[std::size_t(i) * Dim + std::size_t(d)] = Scalar(q);
      }
    const bool weighted = weights.size() != 0 && weights.sum() > 0;
    Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> residual = values.template cast<Scalar>();
    Report rep;
    Index spans = spans0_;
    lattice_.clear();
    for (int level = 0; level < levels_; ++level) {
      if (level > 0) {
        for (int d = 0; d < Dim; ++d) spans[d] *= 2;
        lattice_ = refine(lattice_, spans);
      }
      std::vector<Scalar> phi = singleLevel(local, residual, weighted ? &weights : nullptr, spans);
      if (level == 0) lattice_ = phi;
      else
        for (std::size_t k = 0; k < phi.size(); ++k) lattice_[k] += phi[k];
      // Residual update with this level's lattice only (the earlier ones are already subtracted).
      double sq = 0;
      std::vector<Scalar> buf(static_cast<std::size_t>(C_));
      Scalar* o = buf.data();
      for (Eigen::Index i = 0; i < n; ++i) {
        evalLattice(phi, spans, &local[std::size_t(i) * Dim], o);
        for (int c = 0; c < C_; ++c) {
          residual(i, c) -= o[c];
          sq += double(residual(i, c)) * double(residual(i, c));
        }
      }
      rep.rmsPerLevel.push_back(n ? std::sqrt(sq / double(n * C_)) : 0.0);
      reportProgress(progress, "B-spline level", std::size_t(level + 1), std::size_t(levels_));
    }
    rep.levels = levels_;
    rep.finalSpans = spans;
    return rep;
  }

  /// Domain bounds, spans of the final lattice, and channel count.
  const Real& domainMin() const noexcept { return lo_; }
  const Real& domainMax() const noexcept { return hi_; }
  const Index& spans() const noexcept { return spans_; }
  const Index& initialSpans() const noexcept { return spans0_; }  ///< spans of level 0
  int channels() const noexcept { return C_; }
  int levels() const noexcept { return levels_; }
  /// Control points of the summed lattice, (spans + 3) per dimension, C order, channel fastest.
  const std::vector<Scalar>& lattice() const noexcept { return lattice_; }

  /// A fitted approximation restored from its configuration and `lattice()` (as saved): the
  /// domain, initial spans and levels it was configured with, its channel count, and the
  /// control lattice of the final level (size (spans + 3)^Dim x channels). Evaluates exactly as
  /// the fitted original.
  static BSplineScatteredApprox fromLattice(const Real& lo, const Real& hi, const Index& initialSpans, int levels, int channels,
                                            std::vector<Scalar> lattice) {
    BSplineScatteredApprox b(lo, hi, initialSpans, levels);
    if (channels < 1 || (Channels != Eigen::Dynamic && channels != Channels))
      throw InvalidArgument("BSplineScatteredApprox::fromLattice: " + std::to_string(channels) + " channels for a " +
                            (Channels == Eigen::Dynamic ? std::string("dynamic") : std::to_string(Channels)) + "-channel approximation");
    const std::size_t want = nodes(b.spans_) * std::size_t(channels);
    if (lattice.size() != want)
      throw InvalidArgument("BSplineScatteredApprox::fromLattice: lattice of " + std::to_string(lattice.size()) +
                            " values, expected " + std::to_string(want));
    for (const Scalar v : lattice)
      if (!std::isfinite(double(v))) throw InvalidArgument("BSplineScatteredApprox::fromLattice: non-finite lattice value");
    b.C_ = channels;
    b.lattice_ = std::move(lattice);
    return b;
  }

  /// f(x). Outside the domain the edge spans' polynomials continue smoothly.
  Value evaluate(const Point& x) const {
    requireFitted();
    Value out(C_);
    std::array<Scalar, Dim> q;
    for (int d = 0; d < Dim; ++d) q[d] = (x[d] - lo_[d]) / (hi_[d] - lo_[d]);
    evalLattice(lattice_, spans_, q.data(), out.data());
    return out;
  }

  /// A partial derivative of f at x: `orders[d]` in {0, 1, 2} derivatives along dimension d
  /// (in the units of the domain coordinates).
  Value derivative(const Point& x, const Index& orders) const {
    requireFitted();
    for (int d = 0; d < Dim; ++d)
      if (orders[d] < 0 || orders[d] > 2)
        throw InvalidArgument("BSplineScatteredApprox::derivative: orders must be 0, 1 or 2");
    std::array<std::array<Scalar, 4>, Dim> B;
    std::array<int, Dim> k;
    for (int d = 0; d < Dim; ++d) {
      const Scalar h = (hi_[d] - lo_[d]) / Scalar(spans_[d]);
      Scalar t;
      cell((x[d] - lo_[d]) / (hi_[d] - lo_[d]), spans_[d], k[d], t);
      basis(t, orders[d], B[d].data());
      const Scalar f = std::pow(h, Scalar(-orders[d]));
      for (auto& b : B[d]) b *= f;
    }
    Value out = Value::Zero(C_);
    accumulate(lattice_, spans_, k, B, out.data());
    return out;
  }

  /// Gradient at x, Dim x C (row d = d f / d x_d).
  Eigen::Matrix<Scalar, Dim, Channels> gradient(const Point& x) const {
    Eigen::Matrix<Scalar, Dim, Channels> g(Dim, C_);
    for (int d = 0; d < Dim; ++d) {
      Index o{};
      o[d] = 1;
      g.row(d) = derivative(x, o).transpose();
    }
    return g;
  }

  /// f at n points (n x Dim), n x C result.
  template <class DP>
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> evaluate(const Eigen::MatrixBase<DP>& pts) const {
    requireFitted();
    if (pts.cols() != Dim)
      throw InvalidArgument("BSplineScatteredApprox::evaluate: points have " + std::to_string(pts.cols()) +
                            " columns, expected " + std::to_string(Dim));
    Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> out(pts.rows(), C_);
    parallel_for(Eigen::Index(0), pts.rows(), [&](Eigen::Index i) {
      std::array<Scalar, Dim> q;
      for (int d = 0; d < Dim; ++d) q[d] = (Scalar(pts(i, d)) - lo_[d]) / (hi_[d] - lo_[d]);
      evalLattice(lattice_, spans_, q.data(), &out(i, 0));
    }, Eigen::Index(256));
    return out;
  }

  /// f on the grid x_d = origin[d] + spacing[d] * i_d, i_d in [0, size[d]), by one separable
  /// pass per dimension. Result in C order (i_0 slowest, channel fastest):
  /// ((i_0 size_1 + i_1) ...) C + c.
  std::vector<Scalar> evaluateGrid(const Index& size, const Real& origin, const Real& spacing) const {
    requireFitted();
    for (int d = 0; d < Dim; ++d)
      if (size[d] < 1) throw InvalidArgument("BSplineScatteredApprox::evaluateGrid: sizes must be >= 1");
    // shape of the working tensor, starting from the lattice
    std::array<std::size_t, Dim> shape;
    for (int d = 0; d < Dim; ++d) shape[d] = std::size_t(spans_[d] + 3);
    std::vector<Scalar> cur = lattice_;
    for (int d = 0; d < Dim; ++d) {
      const std::size_t nOut = std::size_t(size[d]);
      std::vector<int> k(nOut);
      std::vector<std::array<Scalar, 4>> B(nOut);
      for (std::size_t x = 0; x < nOut; ++x) {
        const Scalar q = (origin[d] + spacing[d] * Scalar(x) - lo_[d]) / (hi_[d] - lo_[d]);
        Scalar t;
        cell(q, spans_[d], k[x], t);
        basis(t, 0, B[x].data());
      }
      std::size_t outer = 1, inner = std::size_t(C_);
      for (int e = 0; e < d; ++e) outer *= shape[e];
      for (int e = d + 1; e < Dim; ++e) inner *= shape[e];
      const std::size_t nIn = shape[d];
      std::vector<Scalar> next(outer * nOut * inner);
      parallel_for(std::size_t(0), outer * nOut, [&](std::size_t ox) {
        const std::size_t o = ox / nOut, x = ox % nOut;
        Scalar* dst = &next[(o * nOut + x) * inner];
        const Scalar* src = &cur[(o * nIn + std::size_t(k[x])) * inner];
        const Scalar b0 = B[x][0], b1 = B[x][1], b2 = B[x][2], b3 = B[x][3];
        for (std::size_t q = 0; q < inner; ++q)
          dst[q] = b0 * src[q] + b1 * src[inner + q] + b2 * src[2 * inner + q] + b3 * src[3 * inner + q];
      }, std::size_t(64));
      cur.swap(next);
      shape[d] = nOut;
    }
    return cur;
  }

  /// Uniform cubic B-spline basis (or its `deriv`-th derivative, 0..2) at t in [0, 1].
  static void basis(Scalar t, int deriv, Scalar* B) {
    const Scalar u = Scalar(1) - t;
    if (deriv == 0) {
      B[0] = u * u * u / Scalar(6);
      B[1] = (Scalar(3) * t * t * t - Scalar(6) * t * t + Scalar(4)) / Scalar(6);
      B[2] = (Scalar(-3) * t * t * t + Scalar(3) * t * t + Scalar(3) * t + Scalar(1)) / Scalar(6);
      B[3] = t * t * t / Scalar(6);
    } else if (deriv == 1) {
      B[0] = -u * u / Scalar(2);
      B[1] = (Scalar(3) * t * t - Scalar(4) * t) / Scalar(2);
      B[2] = (Scalar(-3) * t * t + Scalar(2) * t + Scalar(1)) / Scalar(2);
      B[3] = t * t / Scalar(2);
    } else {
      B[0] = u;
      B[1] = Scalar(3) * t - Scalar(2);
      B[2] = Scalar(-3) * t + Scalar(1);
      B[3] = t;
    }
  }

private:
  void requireFitted() const {
    if (lattice_.empty()) throw InvalidArgument("BSplineScatteredApprox: evaluate called before fit");
  }

  // q = normalised coordinate in [0, 1] (may lie outside for extrapolation).
  static void cell(Scalar q, int spans, int& k, Scalar& t) {
    const Scalar s = q * Scalar(spans);
    Scalar f = std::floor(s);
    if (!(f >= 0)) f = 0;                      // also catches NaN
    if (f > Scalar(spans - 1)) f = Scalar(spans - 1);  // the upper edge belongs to the last span
    k = int(f);
    t = s - f;
  }

  static std::size_t nodes(const Index& spans) {
    std::size_t n = 1;
    for (int d = 0; d < Dim; ++d) n *= std::size_t(spans[d] + 3);
    return n;
  }

  // Adds sum_{a in 4^Dim} prod_d B[d][a_d] * lattice[k + a] into out (C values).
  void accumulate(const std::vector<Scalar>& lat, const Index& spans, const std::array<int, Dim>& k,
                  const std::array<std::array<Scalar, 4>, Dim>& B, Scalar* out) const {
    std::array<int, Dim> a{};
    std::array<std::size_t, Dim> stride;
    std::size_t s = std::size_t(C_);
    for (int d = Dim - 1; d >= 0; --d) {
      stride[d] = s;
      s *= std::size_t(spans[d] + 3);
    }
    for (;;) {
      Scalar w = 1;
      std::size_t off = 0;
      for (int d = 0; d < Dim; ++d) {
        w *= B[d][a[d]];
        off += std::size_t(k[d] + a[d]) * stride[d];
      }
      for (int c = 0; c < C_; ++c) out[c] += w * lat[off + std::size_t(c)];
      int d = Dim - 1;
      while (d >= 0 && ++a[d] == 4) a[d--] = 0;
      if (d < 0) break;
    }
  }

  void evalLattice(const std::vector<Scalar>& lat, const Index& spans, const Scalar* q, Scalar* out) const {
    std::array<std::array<Scalar, 4>, Dim> B;
    std::array<int, Dim> k;
    for (int d = 0; d < Dim; ++d) {
      Scalar t;
      cell(q[d], spans[d], k[d], t);
      basis(t, 0, B[d].data());
    }
    for (int c = 0; c < C_; ++c) out[c] = 0;
    accumulate(lat, spans, k, B, out);
  }

  template <class Mat>
  std::vector<Scalar> singleLevel(const std::vector<Scalar>& local, const Mat& residual,
                                  const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>* weights, const Index& spans) const {
    const std::size_t nn = nodes(spans);
    std::vector<double> num(nn * std::size_t(C_), 0.0), den(nn, 0.0);
    std::array<std::size_t, Dim> stride;
    std::size_t s = 1;
    for (int d = Dim - 1; d >= 0; --d) {
      stride[d] = s;
      s *= std::size_t(spans[d] + 3);
    }
    const Eigen::Index n = residual.rows();
    constexpr int K = 1 << (2 * Dim);  // 4^Dim
    std::vector<double> w(static_cast<std::size_t>(K));
    std::vector<std::size_t> idx(static_cast<std::size_t>(K));
    for (Eigen::Index i = 0; i < n; ++i) {
      std::array<std::array<Scalar, 4>, Dim> B;
      std::array<int, Dim> k;
      for (int d = 0; d < Dim; ++d) {
        Scalar t;
        cell(local[std::size_t(i) * Dim + std::size_t(d)], spans[d], k[d], t);
        basis(t, 0, B[d].data());
      }
      std::array<int, Dim> a{};
      double sw2 = 0;
      for (int m = 0; m < K; ++m) {
        double wm = 1;
        std::size_t off = 0;
        for (int d = 0; d < Dim; ++d) {
          wm *= double(B[d][a[d]]);
          off += std::size_t(k[d] + a[d]) * stride[d];
        }
        w[std::size_t(m)] = wm;
        idx[std::size_t(m)] = off;
        sw2 += wm * wm;
        int d = Dim - 1;
        while (d >= 0 && ++a[d] == 4) a[d--] = 0;
      }
      if (!(sw2 > 0)) continue;
      const double pw = weights ? double((*weights)[i]) : 1.0;
      for (int m = 0; m < K; ++m) {
        const double wm = w[std::size_t(m)], w2 = wm * wm * pw;
        den[idx[std::size_t(m)]] += w2;
        const double f = w2 * wm / sw2;
        for (int c = 0; c < C_; ++c) num[idx[std::size_t(m)] * std::size_t(C_) + std::size_t(c)] += f * double(residual(i, c));
      }
    }
    std::vector<Scalar> phi(nn * std::size_t(C_), Scalar(0));
    for (std::size_t m = 0; m < nn; ++m)
      if (den[m] > 0)
        for (int c = 0; c < C_; ++c) phi[m * std::size_t(C_) + std::size_t(c)] = Scalar(num[m * std::size_t(C_) + std::size_t(c)] / den[m]);
    return phi;
  }

  // Exact cubic B-spline subdivision from spans/2 to `spans` in every dimension.
  std::vector<Scalar> refine(const std::vector<Scalar>& lat, const Index& spans) const {
    std::array<std::size_t, Dim> shape;
    for (int d = 0; d < Dim; ++d) shape[d] = std::size_t(spans[d] / 2 + 3);
    std::vector<Scalar> cur = lat;
    for (int d = 0; d < Dim; ++d) {
      const std::size_t nIn = shape[d], nOut = std::size_t(spans[d] + 3), nC = nIn - 3;
      std::size_t outer = 1, inner = std::size_t(C_);
      for (int e = 0; e < d; ++e) outer *= shape[e];
      for (int e = d + 1; e < Dim; ++e) inner *= shape[e];
      std::vector<Scalar> next(outer * nOut * inner);
      for (std::size_t o = 0; o < outer; ++o) {
        const Scalar* src = &cur[o * nIn * inner];
        Scalar* dst = &next[o * nOut * inner];
        for (std::size_t b = 0; b < nOut; ++b) {
          // fine index j = b - 1; even j = 2i -> (c_{i-1} + 6 c_i + c_{i+1}) / 8, odd j = 2i+1 -> (c_i + c_{i+1}) / 2,
          // coarse array index a = i + 1.
          const long j = long(b) - 1;
          Scalar* out = dst + b * inner;
          if (j % 2 == 0) {
            const std::size_t a = std::size_t(j / 2 + 1);
            for (std::size_t q = 0; q < inner; ++q)
              out[q] = (src[(a - 1) * inner + q] + Scalar(6) * src[a * inner + q] + src[(a + 1) * inner + q]) / Scalar(8);
          } else {
            const long i = (j - 1) / 2;  // j = 2i + 1 (j = -1 gives i = -1)
            const std::size_t a = std::size_t(i + 1);
            for (std::size_t q = 0; q < inner; ++q) out[q] = (src[a * inner + q] + src[(a + 1) * inner + q]) / Scalar(2);
          }
        }
      }
      (void)nC;
      cur.swap(next);
      shape[d] = nOut;
    }
    return cur;
  }

  Real lo_{}, hi_{};
  Index spans0_{}, spans_{};
  int levels_ = 0;
  int C_ = Channels == Eigen::Dynamic ? 1 : Channels;
  std::vector<Scalar> lattice_;
};

}  // namespace morphage
