/// \file bezier_band.hpp
/// A wrinkle curve as a cubic Bezier spline and the band around it (thesis 5.2.1, eq. 5.1-5.5
/// and 5.7): evaluation, derivative, unit normal, tangent angle, arc length, equidistant
/// resampling, band coordinates p_tex(u, v), the band as a triangle mesh, and least-squares
/// fitting of a C1 spline to a traced polyline.
#pragma once

#include <Eigen/Core>
#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"
#include "morphage/geometry/triangle_mesh.hpp"

namespace morphage {

/// Cubic Bezier spline with k segments given by 3k+1 control points in texture pixels, and a
/// band of `width` pixels around it.
///
/// Parameters: the spline parameter t runs over [0, k]; segment s = floor(t) uses control
/// points 3s..3s+3 with local parameter t - s (eq. 5.1). Joins are C1 when each join point is
/// the midpoint of its two neighbouring control points (fitted splines are C1 by construction,
/// `isC1` checks). The unit normal is the tangent turned by +90 degrees,
/// n = (-s'_y, s'_x) / |s'| (eq. 5.3 up to the sign convention), and the tangent angle is
/// atan2(s'_y, s'_x) folded into [0, pi) (eq. 5.5: a wrinkle has no direction).
///
/// Band coordinates (eq. 5.4): p_tex(u, v) = s(t(u)) + (2v - 1) (width / 2) n(t(u)) with
/// u, v in [0, 1]. Unlike the thesis, u is the arc-length fraction (t(u) inverts the arc
/// length), so a band warped to a rectangle is not stretched where control points bunch up.
template <class Scalar = double>
class BezierBand {
public:
  using Point = Eigen::Matrix<Scalar, 2, 1>;
  using Points = std::vector<Point, Eigen::aligned_allocator<Point>>;

  BezierBand() = default;

  /// `controlPoints`: 3k+1 points (k >= 1) in texture pixels; `width`: band width in pixels.
  explicit BezierBand(Points controlPoints, Scalar width = Scalar(1))
      : cp_(std::move(controlPoints)), width_(width) {
    if (cp_.size() < 4 || (cp_.size() - 1) % 3 != 0)
      throw InvalidArgument("BezierBand: expected 3k+1 control points (k >= 1 cubic segments), got " +
                            std::to_string(cp_.size()));
    for (std::size_t i = 0; i < cp_.size(); ++i)
      if (!std::isfinite(double(cp_[i].x())) || !std::isfinite(double(cp_[i].y())))
        throw InvalidArgument("BezierBand: control point " + std::to_string(i) + " is not finite");
    if (!(width_ >= 0) || !std::isfinite(double(width_)))
      throw InvalidArgument("BezierBand: band width must be finite and >= 0, got " + std::to_string(double(width_)));
    buildArcTable();
  }

  /// The exact piece of the spline between parameters t0 < t1 (in [0, k]) as a new spline of
  /// the segments it crosses, each cut by de Casteljau subdivision: the same curve, still C1
  /// where the original is. Same band width.
  BezierBand piece(Scalar t0, Scalar t1) const {
    const int k = segments();
    t0 = std::clamp(t0, Scalar(0), Scalar(k));
    t1 = std::clamp(t1, Scalar(0), Scalar(k));
    if (!(t1 > t0)) throw InvalidArgument("BezierBand::piece: need t0 < t1 within [0, " + std::to_string(k) + "]");
    const int s0 = std::min(int(std::floor(t0)), k - 1);
    const int s1 = std::max(s0, std::min(int(std::ceil(t1)) - 1, k - 1));
    Points out;
    for (int s = s0; s <= s1; ++s) {
      const Scalar a = std::max(t0 - Scalar(s), Scalar(0)), b = std::min(t1 - Scalar(s), Scalar(1));
      std::array<Point, 4> q = {cp_[3 * s], cp_[3 * s + 1], cp_[3 * s + 2], cp_[3 * s + 3]};
      // Keep [b-part of [0, 1]]: split at b, take the left; then split that at a / b, take the right.
      if (b < Scalar(1)) q = splitLeft(q, b);
      if (a > Scalar(0)) q = splitRight(q, a / b);
      for (int i = (s == s0 ? 0 : 1); i < 4; ++i) out.push_back(q[std::size_t(i)]);
    }
    return BezierBand(std::move(out), width_);
  }

  /// The middle `fraction` of the curve by arc length (0 < fraction <= 1): a wrinkle that has
  /// not yet grown to its full length (thesis 5.4.1, lengths per age).
  BezierBand centredPiece(Scalar fraction) const {
    if (!(fraction > Scalar(0)) || fraction > Scalar(1))
      throw InvalidArgument("BezierBand::centredPiece: fraction must be in (0, 1], got " + std::to_string(double(fraction)));
    if (fraction == Scalar(1)) return *this;
    const Scalar L = length(), cut = (Scalar(1) - fraction) * L / Scalar(2);
    return piece(parameterAtLength(cut), parameterAtLength(L - cut));
  }

  /// Number of cubic segments k.
  int segments() const noexcept { return cp_.empty() ? 0 : int((cp_.size() - 1) / 3); }
  /// The 3k+1 control points.
  const Points& controlPoints() const noexcept { return cp_; }
  /// Band width in pixels (full width, the band reaches width/2 to each side).
  Scalar width() const noexcept { return width_; }
  void setWidth(Scalar w) {
    if (!(w >= 0)) throw InvalidArgument("BezierBand::setWidth: width must be >= 0");
    width_ = w;
  }

  /// s(t), t in [0, k] (clamped), eq. 5.1.
  Point point(Scalar t) const {
    int s;
    Scalar x;
    locate(t, s, x);
    const Scalar y = Scalar(1) - x;
    return (y * y * y) * cp_[3 * s] + (Scalar(3) * y * y * x) * cp_[3 * s + 1] +
           (Scalar(3) * y * x * x) * cp_[3 * s + 2] + (x * x * x) * cp_[3 * s + 3];
  }

  /// ds/dt at t in [0, k] (eq. 5.2; per unit of the global parameter, equal to the local one).
  Point derivative(Scalar t) const {
    int s;
    Scalar x;
    locate(t, s, x);
    const Scalar y = Scalar(1) - x;
    return (Scalar(-3) * y * y) * cp_[3 * s] + (Scalar(3) * (y * y - Scalar(2) * x * y)) * cp_[3 * s + 1] +
           (Scalar(3) * (Scalar(2) * x * y - x * x)) * cp_[3 * s + 2] + (Scalar(3) * x * x) * cp_[3 * s + 3];
  }

  /// Unit normal n(t) = (-s'_y, s'_x)/|s'| (eq. 5.3). A degenerate tangent (coincident control
  /// points) falls back to the chord direction of the segment.
  Point normal(Scalar t) const {
    const Point d = tangentDirection(t);
    return Point(-d.y(), d.x());
  }

  /// Unit tangent s'(t)/|s'(t)|.
  Point tangentDirection(Scalar t) const {
    Point d = derivative(t);
    Scalar n = d.norm();
    if (!(n > Scalar(1e-12))) {
      int s;
      Scalar x;
      locate(t, s, x);
      d = cp_[3 * s + 3] - cp_[3 * s];
      n = d.norm();
      if (!(n > Scalar(1e-12))) return Point(Scalar(1), Scalar(0));
    }
    return d / n;
  }

  /// Tangent angle in [0, pi) (eq. 5.5, undirected).
  Scalar angle(Scalar t) const { return foldAngle(std::atan2(derivative(t).y(), derivative(t).x())); }

  /// Folds any angle into [0, pi).
  static Scalar foldAngle(Scalar a) {
    const Scalar pi = Scalar(kPi);
    a = std::fmod(a, pi);
    if (a < 0) a += pi;
    if (a >= pi) a -= pi;
    return a;
  }

  /// Arc length of the whole spline in pixels (Gauss-Legendre quadrature, accurate to ~1e-9
  /// relative for smooth segments).
  Scalar length() const noexcept { return arcS_.empty() ? Scalar(0) : arcS_.back(); }

  /// Arc length from t = 0 to t.
  Scalar arcLength(Scalar t) const {
    if (cp_.empty()) return Scalar(0);
    t = std::clamp(t, Scalar(0), Scalar(segments()));
    const std::size_t n = arcT_.size() - 1;
    const Scalar pos = t / Scalar(segments()) * Scalar(n);
    std::size_t i = std::min<std::size_t>(std::size_t(pos), n - 1);
    return arcS_[i] + gaussLength(arcT_[i], t);
  }

  /// The parameter t at arc length s (clamped to [0, length]); Newton steps on the table.
  Scalar parameterAtLength(Scalar s) const {
    if (cp_.empty()) return Scalar(0);
    s = std::clamp(s, Scalar(0), length());
    auto it = std::upper_bound(arcS_.begin(), arcS_.end(), s);
    std::size_t i = std::size_t(std::max<std::ptrdiff_t>(0, (it - arcS_.begin()) - 1));
    i = std::min(i, arcS_.size() - 2);
    Scalar lo = arcT_[i], hi = arcT_[i + 1];
    const Scalar segLen = arcS_[i + 1] - arcS_[i];
    Scalar t = segLen > 0 ? lo + (hi - lo) * (s - arcS_[i]) / segLen : lo;
    for (int it2 = 0; it2 < 30; ++it2) {
      const Scalar f = arcS_[i] + gaussLength(arcT_[i], t) - s;
      const Scalar d = derivative(t).norm();
      if (f > 0) hi = t; else lo = t;
      Scalar tn = d > Scalar(1e-12) ? t - f / d : Scalar(0.5) * (lo + hi);
      if (!(tn > lo && tn < hi)) tn = Scalar(0.5) * (lo + hi);
      if (std::abs(tn - t) < Scalar(1e-12) * (Scalar(1) + std::abs(t))) { t = tn; break; }
      t = tn;
    }
    return t;
  }

  /// n >= 2 points at equal arc-length spacing from start to end (the points p_i of 5.2.3).
  Points resample(int n) const {
    if (n < 2) throw InvalidArgument("BezierBand::resample: need at least 2 points, got " + std::to_string(n));
    Points out(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) out[std::size_t(i)] = point(parameterAtLength(length() * Scalar(i) / Scalar(n - 1)));
    return out;
  }

  /// Parameters t of n points at equal arc-length spacing (for angles at the resampled points).
  std::vector<Scalar> resampleParameters(int n) const {
    if (n < 2) throw InvalidArgument("BezierBand::resampleParameters: need at least 2 points, got " + std::to_string(n));
    std::vector<Scalar> out(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) out[std::size_t(i)] = parameterAtLength(length() * Scalar(i) / Scalar(n - 1));
    return out;
  }

  /// Band coordinates to texture pixels (eq. 5.4), u = arc-length fraction, v across the band.
  Point bandPoint(Scalar u, Scalar v) const {
    const Scalar t = parameterAtLength(std::clamp(u, Scalar(0), Scalar(1)) * length());
    return point(t) + (Scalar(2) * v - Scalar(1)) * (width_ / Scalar(2)) * normal(t);
  }

  /// The band as a triangle mesh: (nu+1) x (nv+1) vertices at band coordinates (u, v, 0) with
  /// u, v in [0, 1], 2 nu nv triangles, and per-vertex `uvs` = p_tex(u, v) in texture pixels.
  /// Rasterising it with the uvs as positions warps the band into the texture; with the
  /// vertices as positions it unwarps a texture band into a rectangle.
  TriangleMesh<Scalar> bandMesh(int nu, int nv) const {
    if (nu < 1 || nv < 1) throw InvalidArgument("BezierBand::bandMesh: nu and nv must be >= 1");
    TriangleMesh<Scalar> m;
    const int cols = nu + 1, rows = nv + 1;
    m.vertices.resize(cols * rows, 3);
    m.uvs.resize(cols * rows, 2);
    for (int a = 0; a < cols; ++a) {
      const Scalar u = Scalar(a) / Scalar(nu);
      const Scalar t = parameterAtLength(u * length());
      const Point c = point(t), n = normal(t);
      for (int b = 0; b < rows; ++b) {
        const Scalar v = Scalar(b) / Scalar(nv);
        const int id = a * rows + b;
        m.vertices.row(id) << u, v, Scalar(0);
        const Point p = c + (Scalar(2) * v - Scalar(1)) * (width_ / Scalar(2)) * n;
        m.uvs.row(id) << p.x(), p.y();
      }
    }
    m.faces.resize(2 * nu * nv, 3);
    int f = 0;
    for (int a = 0; a < nu; ++a)
      for (int b = 0; b < nv; ++b) {
        const int i00 = a * rows + b, i10 = (a + 1) * rows + b, i01 = i00 + 1, i11 = i10 + 1;
        m.faces.row(f++) << i00, i10, i11;
        m.faces.row(f++) << i00, i11, i01;
      }
    return m;
  }

  /// True when every join is C1 within `tol` pixels (p_{3s} - p_{3s-1} == p_{3s+1} - p_{3s}).
  bool isC1(Scalar tol = Scalar(1e-9)) const {
    for (int s = 1; s < segments(); ++s) {
      const Point a = cp_[3 * s] - cp_[3 * s - 1], b = cp_[3 * s + 1] - cp_[3 * s];
      if ((a - b).norm() > tol * (Scalar(1) + a.norm())) return false;
    }
    return true;
  }

  /// Least-squares C1 spline with `segments` cubic segments through a polyline (>= 2 points),
  /// chord-length parameterised; the end points are interpolated. Unknowns are the join points
  /// and their tangents (Hermite form), so C1 holds by construction; a tiny ridge on the
  /// tangents keeps short or straight polylines well posed.
  static BezierBand fitPolyline(const Points& polyline, int segments, Scalar width = Scalar(1)) {
    const int m = int(polyline.size());
    if (m < 2) throw InvalidArgument("BezierBand::fitPolyline: need at least 2 points, got " + std::to_string(m));
    if (segments < 1) throw InvalidArgument("BezierBand::fitPolyline: segments must be >= 1");
    for (int i = 0; i < m; ++i)
      if (!polyline[std::size_t(i)].allFinite())
        throw InvalidArgument("BezierBand::fitPolyline: point " + std::to_string(i) + " is not finite");
    std::vector<double> tau(std::size_t(m), 0.0);
    for (int i = 1; i < m; ++i)
      tau[std::size_t(i)] = tau[std::size_t(i - 1)] +
                            double((polyline[std::size_t(i)] - polyline[std::size_t(i - 1)]).norm());
    const double total = tau.back();
    const int k = segments;
    if (!(total > 0)) {
      Points cp(std::size_t(3 * k + 1), polyline.front());
      return BezierBand(cp, width);
    }
    for (auto& t : tau) t = t / total * k;
    // Unknowns per coordinate: P_0..P_k (P_0, P_k fixed) and T_0..T_k (derivatives d s/dt).
    const int nP = k + 1, nU = 2 * nP;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, nU);
    for (int i = 0; i < m; ++i) {
      int s = std::min(int(std::floor(tau[std::size_t(i)])), k - 1);
      const double x = tau[std::size_t(i)] - s, y = 1 - x;
      const double b0 = y * y * y, b1 = 3 * y * y * x, b2 = 3 * y * x * x, b3 = x * x * x;
      // s(x) = b0 P_s + b1 (P_s + T_s/3) + b2 (P_{s+1} - T_{s+1}/3) + b3 P_{s+1}
      A(i, s) += b0 + b1;
      A(i, s + 1) += b2 + b3;
      A(i, nP + s) += b1 / 3;
      A(i, nP + s + 1) -= b2 / 3;
    }
    Eigen::MatrixXd rhs(m, 2);
    for (int i = 0; i < m; ++i) rhs.row(i) << double(polyline[std::size_t(i)].x()), double(polyline[std::size_t(i)].y());
    // Fix P_0 and P_k by moving them to the right-hand side.
    const Eigen::RowVector2d p0(double(polyline.front().x()), double(polyline.front().y()));
    const Eigen::RowVector2d pk(double(polyline.back().x()), double(polyline.back().y()));
    rhs -= A.col(0) * p0 + A.col(k) * pk;
    std::vector<int> freeCols;
    for (int c = 1; c < k; ++c) freeCols.push_back(c);
    for (int c = nP; c < nU; ++c) freeCols.push_back(c);
    Eigen::MatrixXd Af(m, int(freeCols.size()));
    for (std::size_t c = 0; c < freeCols.size(); ++c) Af.col(Eigen::Index(c)) = A.col(freeCols[c]);
    Eigen::MatrixXd N = Af.transpose() * Af;
    const double ridge = 1e-9 * (1.0 + N.diagonal().maxCoeff());
    for (std::size_t c = 0; c < freeCols.size(); ++c)
      if (freeCols[c] >= nP) N(Eigen::Index(c), Eigen::Index(c)) += ridge;
    // Polyline segments shorter than the spline's reach leave tangents weakly determined: pull
    // them towards the chord slope so the solve stays well conditioned.
    Eigen::MatrixXd R = Af.transpose() * rhs;
    const Eigen::RowVector2d chord = (pk - p0) / double(k);
    for (std::size_t c = 0; c < freeCols.size(); ++c)
      if (freeCols[c] >= nP) R.row(Eigen::Index(c)) += ridge * chord;
    const Eigen::MatrixXd X = N.ldlt().solve(R);
    std::vector<Eigen::RowVector2d> P(static_cast<std::size_t>(nP)), T(static_cast<std::size_t>(nP));
    P[0] = p0;
    P[std::size_t(k)] = pk;
    for (std::size_t c = 0; c < freeCols.size(); ++c) {
      const int col = freeCols[c];
      if (col < nP) P[std::size_t(col)] = X.row(Eigen::Index(c));
      else T[std::size_t(col - nP)] = X.row(Eigen::Index(c));
    }
    Points cp(static_cast<std::size_t>(3 * k + 1));
    for (int s = 0; s < k; ++s) {
      const Eigen::RowVector2d q1 = P[std::size_t(s)] + T[std::size_t(s)] / 3.0;
      const Eigen::RowVector2d q2 = P[std::size_t(s + 1)] - T[std::size_t(s + 1)] / 3.0;
      cp[std::size_t(3 * s)] = P[std::size_t(s)].transpose().cast<Scalar>();
      cp[std::size_t(3 * s + 1)] = q1.transpose().cast<Scalar>();
      cp[std::size_t(3 * s + 2)] = q2.transpose().cast<Scalar>();
    }
    cp[std::size_t(3 * k)] = pk.transpose().cast<Scalar>();
    return BezierBand(cp, width);
  }

private:
  // de Casteljau: the control points of [0, x] and [x, 1] of one cubic segment.
  static std::array<Point, 4> splitLeft(const std::array<Point, 4>& p, Scalar x) {
    const Point a = p[0] + x * (p[1] - p[0]), b = p[1] + x * (p[2] - p[1]), c = p[2] + x * (p[3] - p[2]);
    const Point d = a + x * (b - a), e = b + x * (c - b);
    return {p[0], a, d, d + x * (e - d)};
  }
  static std::array<Point, 4> splitRight(const std::array<Point, 4>& p, Scalar x) {
    const Point a = p[0] + x * (p[1] - p[0]), b = p[1] + x * (p[2] - p[1]), c = p[2] + x * (p[3] - p[2]);
    const Point d = a + x * (b - a), e = b + x * (c - b);
    return {d + x * (e - d), e, c, p[3]};
  }

  void locate(Scalar t, int& s, Scalar& x) const {
    if (cp_.empty()) throw InvalidArgument("BezierBand: empty spline");
    const int k = segments();
    t = std::clamp(t, Scalar(0), Scalar(k));
    s = std::min(int(std::floor(t)), k - 1);
    x = t - Scalar(s);
  }

  // 5-point Gauss-Legendre of |s'| over [a, b] (a, b within one table interval).
  Scalar gaussLength(Scalar a, Scalar b) const {
    static const double xg[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640};
    static const double wg[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665, 0.2369268850561891};
    if (b <= a) return Scalar(0);
    const double h = 0.5 * double(b - a), c = 0.5 * double(a + b);
    double sum = 0;
    for (int i = 0; i < 5; ++i) sum += wg[i] * double(derivative(Scalar(c + h * xg[i])).norm());
    return Scalar(sum * h);
  }

  void buildArcTable() {
    const int k = segments(), per = 16;
    const int n = k * per;
    arcT_.resize(std::size_t(n + 1));
    arcS_.resize(std::size_t(n + 1));
    arcT_[0] = 0;
    arcS_[0] = 0;
    for (int i = 1; i <= n; ++i) {
      arcT_[std::size_t(i)] = Scalar(k) * Scalar(i) / Scalar(n);
      arcS_[std::size_t(i)] = arcS_[std::size_t(i - 1)] + gaussLength(arcT_[std::size_t(i - 1)], arcT_[std::size_t(i)]);
    }
  }

  Points cp_;
  Scalar width_ = Scalar(1);
  std::vector<Scalar> arcT_, arcS_;  // arc length table at 16 uniform parameter steps per segment
};

}  // namespace morphage
