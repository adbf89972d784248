/// \file parzen_map3d.hpp
/// The wrinkle occurrence map (thesis 5.2.3, eq. 5.5-5.6): a Parzen (Gaussian kernel) density
/// over texture position and undirected tangent angle, mirrored left-right, periodic in the
/// angle, precomputed on a W x H x A grid.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>
#include <string>
#include <tuple>
#include <vector>

#include "morphage/core/colour_map.hpp"
#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/parallel_progress.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/image/image.hpp"
#include "morphage/core/large_buffer.hpp"

namespace morphage {

/// Density p(u, v, phi) on a W x H x A grid.
///
/// With N samples x_i = (u_i, v_i, phi_i) (u, v in texture pixels, phi in radians) and the
/// mirror m(u, v, phi) = (W - u, v, pi - phi):
///
///     p(u, v, phi) = 1/(2N) sum_i sum_{s in {x_i, m(x_i)}} sum_{k in Z}
///                    g_ss(u - u_s) g_ss(v - v_s) g_sp(phi - phi_s + k pi)
///
/// where g_s is the normalised 1D Gaussian of standard deviation s, ss = sigmaS pixels and
/// sp = sigmaPhi * pi / A radians (sigmaPhi is given in angle bins of width pi/A). p is a
/// density per pixel^2 per radian: its integral over [0,W] x [0,H] x [0,pi) is the fraction
/// of kernel mass inside the texture (1 when samples stay > 4 sigma from the border). Samples
/// may lie anywhere (also outside the texture): their kernels count where they reach the grid.
/// Cell (i, j, l) holds p at u = i + 0.5, v = j + 0.5, phi = (l + 0.5) pi / A; storage index
/// ((i * H) + j) * A + l, i.e. [i][j][l] with l fastest (as the `parzen` command writes it).
/// (The cells are point values: for sigmaS below ~1 pixel their sum times the cell volume is a
/// coarse Riemann sum that can differ from the integral, e.g. 1.8 for sigmaS = 0.3 and a sample
/// on a cell centre; it is still the formula at the cell centres.)
///
/// Both builders use the mirror symmetry: the mirror maps cell centre (i, j, l) onto cell centre
/// (W-1-i, j, A-1-l) and leaves the kernel unchanged, so with F the sum over the N samples
/// alone (times 1/(2N)), p(i, j, l) = F(i, j, l) + F(W-1-i, j, A-1-l), evaluated in double.
///
/// - `Method::Exact` evaluates F per cell: the angle sum over k covers every period the kernel
///   reaches (Poisson summation when sp > 1 radian) and each kernel is cut per dimension where
///   it falls below delta = 1e-13 / (2N) of its own largest value on the grid. As the cell
///   holding a kernel's largest value holds at least 1/(2N) of it, the cut costs at most 4e-13
///   of the map maximum, wherever the samples are; the cells are then rounded to Scalar.
///   O(N (18 sigmaS)^2 A).
/// - `Method::Fast` (default) computes the angle factor of each sample exactly as above (A values)
///   and approximates only the two spatial dimensions: the samples with (u, v) in [0,W] x [0,H]
///   are splatted with P-point Lagrange weights (P = 6, 8 or 12) onto a lattice of spacing h
///   pixels (h = 1..4), the sampled spatial Gaussian is applied as a separable convolution cut at
///   ceil(7 sigmaS / h) + P/2 nodes and, for h > 1, P-point Lagrange interpolation brings the
///   lattice back to the pixel centres; all in double. Samples outside [0,W] x [0,H] are added
///   exactly, as in the exact builder. Cost: N P^2 A splat updates plus O(lattice * A * 7 sigmaS
///   / h) for the convolutions.
///
/// Error bound of the fast path (`fastErrorBound`, relative to the map maximum):
/// - Per dimension the pipeline turns a Gaussian g_ss(z) into g_ss(z) + e(z) with
///   |e(z)| <= C1 g_{lambda ss}(z) for some lambda > 1. C1 is computed (and cached) from the
///   exact 1D pipeline: the sup over offsets, the pixel's lattice residue and 32 lattice
///   fractions of the kernel centre, the best of 15 lambdas, times a margin of 1.1.
/// - g_{lambda ss} is g_ss convolved with a Gaussian of unit mass, so at any cell the error is at
///   most (2 C1 + C1^2) times sup_(u,v) p_in(u, v, phi_l), p_in being the part of p from the
///   inside samples. That sup lies inside the texture (moving a point into the texture brings it
///   closer to every inside kernel and mirror), at a critical point within half a pixel per
///   axis of a cell centre, and |d^2 p_in / de^2| <= 1.51 / sigmaS^2 sup p_in (the same
///   domination argument), so sup p_in <= max(cells) / (1 - 0.3775 / sigmaS^2).
/// - Rounding is added (double sums for up to 4.5 million samples, the final Scalar rounding)
///   and the total rounded up to two significant digits: the value printed with %.1e is itself a
///   bound. The bound does not depend on sigmaPhi, A, the grid size or the samples.
/// `build` takes for each h = 1..4 the smallest P whose bound is <= kFastTarget = 5e-5, then the
/// (h, P) of least estimated cost (it also weighs the sample count). When no h qualifies (sigmaS
/// below about 2.25 pixels) it runs the exact builder instead: `method()` / `usedExact()` tell
/// which ran, `fastSpacing()` is then 0 and `fastErrorBound(sigmaS, 0)` the exact builder's bound.
/// Thesis settings (sigmaS = 10, sigmaPhi = 2, 512 x 512 x 36, 134,550 samples): h = 2, P = 6,
/// bound 3.0e-5 (error measured at 300 cells: 2.5e-6 of the maximum).
template <class Scalar = float>
class ParzenMap3D {
public:
  enum class Method { Fast, Exact };

  /// One sample: position in texture pixels, tangent angle in radians (any value; it is
  /// periodic with period pi).
  struct Sample {
    double u = 0, v = 0, phi = 0;
  };

  /// Largest bound (relative to the map maximum) the fast builder accepts.
  static constexpr double kFastTarget = 5e-5;

  ParzenMap3D() = default;

  /// An all-zero W x H x A map with the given kernel widths (sigmaS pixels, sigmaPhi bins).
  ParzenMap3D(int width, int height, int angles, double sigmaS, double sigmaPhi)
      : W_(width), H_(height), A_(angles), sigmaS_(sigmaS), sigmaPhi_(sigmaPhi) {
    validateArguments("ParzenMap3D", width, height, angles, sigmaS, sigmaPhi);
    data_.assign(std::size_t(W_) * std::size_t(H_) * std::size_t(A_), Scalar(0));
  }

  /// Builds the map from samples (mirrored as in the formula). Throws InvalidArgument on
  /// non-finite samples, sizes below 1 or sigmas that are not finite and > 0; an empty sample
  /// list gives an all-zero map. `Method::Fast` falls back to the exact builder when its error
  /// bound would exceed kFastTarget (see the class comment); `method()` tells which ran.
  static ParzenMap3D build(const std::vector<Sample>& samples, int width, int height, int angles, double sigmaS,
                           double sigmaPhi, Method method = Method::Fast, const ProgressCallback& progress = {}) {
    ParzenMap3D map(width, height, angles, sigmaS, sigmaPhi);
    validateSamples("ParzenMap3D::build", samples);
    std::size_t inside = 0;
    for (const Sample& s : samples) inside += map.isInside(s) ? 1 : 0;
    FastPlan plan;
    const bool fast = method == Method::Fast && map.planFast(inside, plan);
    map.method_ = fast ? Method::Fast : Method::Exact;
    map.h_ = fast ? plan.h : 0;
    map.order_ = fast ? plan.order : 0;
    if (samples.empty()) return map;
    if (fast) map.buildFast(samples, plan, progress);
    else map.buildExact(samples, progress);
    return map;
  }

  /// The formula evaluated directly at one point (O(N)), for validation. `width` is the
  /// texture width of the mirror (the height does not enter the formula).
  static double evaluateExact(const std::vector<Sample>& samples, int width, int angles, double sigmaS,
                              double sigmaPhi, double u, double v, double phi) {
    validateArguments("ParzenMap3D::evaluateExact", width, 1, angles, sigmaS, sigmaPhi);
    validateSamples("ParzenMap3D::evaluateExact", samples);
    if (!std::isfinite(u) || !std::isfinite(v) || !std::isfinite(phi))
      throw InvalidArgument("ParzenMap3D::evaluateExact: point (u, v, phi) must be finite, got (" + num(u) + ", " +
                            num(v) + ", " + num(phi) + ")");
    if (samples.empty()) return 0.0;
    const double sp = sigmaPhi * kPi / angles;
    double sum = 0;
    for (const Sample& s : samples) {
      sum += gauss(u - s.u, sigmaS) * gauss(v - s.v, sigmaS) * periodicGauss(phi - s.phi, sp);
      sum += gauss(u - (width - s.u), sigmaS) * gauss(v - s.v, sigmaS) * periodicGauss(phi - (kPi - s.phi), sp);
    }
    return sum / (2.0 * double(samples.size()));
  }

  int width() const noexcept { return W_; }
  int height() const noexcept { return H_; }
  int angles() const noexcept { return A_; }
  double sigmaS() const noexcept { return sigmaS_; }
  double sigmaPhi() const noexcept { return sigmaPhi_; }
  /// The builder that produced the cells (Exact also for maps not made by build()).
  Method method() const noexcept { return method_; }
  bool usedExact() const noexcept { return method_ == Method::Exact; }
  /// Lattice spacing h the fast path used; 0 when the exact builder ran (requested, fallen back
  /// to, or a map not made by build()). fastErrorBound(sigmaS(), fastSpacing()) bounds the
  /// error of the cells in either case.
  int fastSpacing() const noexcept { return h_; }
  /// Lagrange order P the fast path used (0 for the exact builder).
  int fastOrder() const noexcept { return order_; }

  /// Bound of |map - formula| relative to the map maximum for a build with lattice spacing h
  /// (as returned by fastSpacing(); 0 = the exact builder), for up to 4.5 million samples and
  /// maps whose maximum is a normal Scalar. Rounded up to two significant digits (see the class
  /// comment). sigmaPhi does not enter (the angle factor is exact); kept for compatibility.
  static double fastErrorBound(double sigmaS, int h, double sigmaPhi = 2.0) {
    (void)sigmaPhi;
    if (!(sigmaS > 0) || !std::isfinite(sigmaS))
      throw InvalidArgument("ParzenMap3D::fastErrorBound: sigmaS must be finite and > 0, got " + num(sigmaS));
    if (h < 0) throw InvalidArgument("ParzenMap3D::fastErrorBound: h must be >= 0, got " + std::to_string(h));
    if (h == 0) return exactErrorBound();
    return fastBound(sigmaS, h, fastOrderFor(sigmaS, h));
  }

  /// The Lagrange order the fast path uses at spacing h: the smallest of 6, 8, 12 whose bound
  /// is <= kFastTarget (12 when none is).
  static int fastOrderFor(double sigmaS, int h) {
    for (int P : {6, 8, 12})
      if (fastBound(sigmaS, h, P) <= kFastTarget) return P;
    return 12;
  }

  /// Unused since the fast path evaluates the angle factor exactly (kept for compatibility):
  /// the angle refinement of the former angle lattice, ceil(3.8 / sigmaPhi), at least 1.
  static int angleRefinement(double sigmaPhi) { return std::max(1, int(std::ceil(3.8 / sigmaPhi))); }

  /// Cell (i, j, l).
  Scalar operator()(int i, int j, int l) const noexcept { return data_[index(i, j, l)]; }
  Scalar& operator()(int i, int j, int l) noexcept { return data_[index(i, j, l)]; }
  /// All cells, [i][j][l] with l fastest.
  const LargeVector<Scalar>& data() const noexcept { return data_; }
  LargeVector<Scalar>& data() noexcept { return data_; }
  std::size_t index(int i, int j, int l) const noexcept {
    return (std::size_t(i) * std::size_t(H_) + std::size_t(j)) * std::size_t(A_) + std::size_t(l);
  }

  /// Largest cell value.
  Scalar maximum() const noexcept {
    Scalar m = Scalar(0);
    for (Scalar x : data_) m = std::max(m, x);
    return m;
  }

  /// Replaces the cells (e.g. read from a file); `values` in [i][j][l] order.
  void setData(const std::vector<Scalar>& values) {
    if (values.size() != data_.size())
      throw InvalidArgument("ParzenMap3D::setData: " + std::to_string(values.size()) + " values, expected " +
                            std::to_string(data_.size()));
    for (std::size_t i = 0; i < values.size(); ++i)
      if (!std::isfinite(double(values[i])))
        throw InvalidArgument("ParzenMap3D::setData: non-finite value at index " + std::to_string(i));
    data_.assign(values.begin(), values.end());
  }

  /// Trilinear interpolation at any (u, v) in pixels and phi in radians: periodic in phi,
  /// clamped to the outermost cell centres in u and v.
  double interpolate(double u, double v, double phi) const noexcept {
    if (data_.empty()) return 0.0;
    const double pi = kPi;
    double x = std::clamp(u - 0.5, 0.0, double(W_ - 1));
    double y = std::clamp(v - 0.5, 0.0, double(H_ - 1));
    double z = phi * A_ / pi - 0.5;
    z = std::fmod(z, double(A_));
    if (z < 0) z += A_;
    int i0 = std::min(int(x), W_ - 1), j0 = std::min(int(y), H_ - 1), l0 = std::min(int(z), A_ - 1);
    const double fx = x - i0, fy = y - j0, fz = z - l0;
    const int i1 = std::min(i0 + 1, W_ - 1), j1 = std::min(j0 + 1, H_ - 1), l1 = (l0 + 1) % A_;
    auto at = [&](int i, int j, int l) { return double(data_[index(i, j, l)]); };
    const double c00 = at(i0, j0, l0) * (1 - fz) + at(i0, j0, l1) * fz;
    const double c01 = at(i0, j1, l0) * (1 - fz) + at(i0, j1, l1) * fz;
    const double c10 = at(i1, j0, l0) * (1 - fz) + at(i1, j0, l1) * fz;
    const double c11 = at(i1, j1, l0) * (1 - fz) + at(i1, j1, l1) * fz;
    return (c00 * (1 - fy) + c01 * fy) * (1 - fx) + (c10 * (1 - fy) + c11 * fy) * fx;
  }

  /// Largest value over the angle axis at the cell containing (u, v) (0 outside).
  double maxOverAngle(double u, double v) const noexcept {
    const int i = int(std::floor(u)), j = int(std::floor(v));
    if (i < 0 || j < 0 || i >= W_ || j >= H_) return 0.0;
    double m = 0;
    for (int l = 0; l < A_; ++l) m = std::max(m, double(data_[index(i, j, l)]));
    return m;
  }

  /// Subtracts amplitude * exp(-du^2/(2 sigmaS^2)) exp(-dv^2/(2 sigmaS^2)) exp(-dphi^2/(2 sp^2))
  /// (an unnormalised kernel with peak `amplitude`, periodic in phi, sp = sigmaPhi pi / A) from
  /// every cell within 4 sigmaS, clamping at zero: the deletion step of Algorithm 3.
  void subtractKernel(double u, double v, double phi, double sigmaS, double sigmaPhi, double amplitude) {
    if (!(sigmaS > 0) || !(sigmaPhi > 0) || !std::isfinite(amplitude) || !std::isfinite(u) || !std::isfinite(v) ||
        !std::isfinite(phi))
      throw InvalidArgument("ParzenMap3D::subtractKernel: sigmas must be > 0 and inputs finite");
    const double pi = kPi;
    const double sp = sigmaPhi * pi / A_;
    std::vector<double> wl(static_cast<std::size_t>(A_));
    for (int l = 0; l < A_; ++l) wl[std::size_t(l)] = periodicGauss((l + 0.5) * pi / A_ - phi, sp) * sp * std::sqrt(2 * pi);
    const double r = 4 * sigmaS;
    const int i0 = std::max(0, int(std::floor(u - r))), i1 = std::min(W_ - 1, int(std::ceil(u + r)));
    const int j0 = std::max(0, int(std::floor(v - r))), j1 = std::min(H_ - 1, int(std::ceil(v + r)));
    for (int i = i0; i <= i1; ++i) {
      const double du = i + 0.5 - u, gu = std::exp(-du * du / (2 * sigmaS * sigmaS));
      for (int j = j0; j <= j1; ++j) {
        const double dv = j + 0.5 - v, g = amplitude * gu * std::exp(-dv * dv / (2 * sigmaS * sigmaS));
        Scalar* cell = &data_[index(i, j, 0)];
        for (int l = 0; l < A_; ++l) cell[l] = Scalar(std::max(0.0, double(cell[l]) - g * wl[std::size_t(l)]));
      }
    }
  }

  /// HSV picture as thesis Figure 5.5: W x H RGB, hue = dominant angle (0..180 degrees mapped
  /// to the hue circle), value = density summed over the angle / its maximum (with `gamma`),
  /// saturation 1. Pixel (x, y) shows cells (i = x, j = y).
  Image<std::uint8_t> hsvPicture(double gamma = 0.5) const {
    Image<std::uint8_t> img(std::size_t(std::max(W_, 1)), std::size_t(std::max(H_, 1)), 3);
    if (data_.empty()) return img;
    const double pi = kPi;
    std::vector<double> sum(std::size_t(W_) * std::size_t(H_)), hue(sum.size());
    double mx = 0;
    for (int i = 0; i < W_; ++i)
      for (int j = 0; j < H_; ++j) {
        double s = 0, c2 = 0, s2 = 0;
        for (int l = 0; l < A_; ++l) {
          const double p = double(data_[index(i, j, l)]), a = 2 * (l + 0.5) * pi / A_;
          s += p;
          c2 += p * std::cos(a);
          s2 += p * std::sin(a);
        }
        double h = std::atan2(s2, c2) / (2 * pi);  // doubled angle: circular mean of an axis
        if (h < 0) h += 1;
        sum[std::size_t(j) * std::size_t(W_) + std::size_t(i)] = s;
        hue[std::size_t(j) * std::size_t(W_) + std::size_t(i)] = h;
        mx = std::max(mx, s);
      }
    for (int j = 0; j < H_; ++j)
      for (int i = 0; i < W_; ++i) {
        const std::size_t k = std::size_t(j) * std::size_t(W_) + std::size_t(i);
        const double val = mx > 0 ? std::pow(sum[k] / mx, gamma) : 0.0;
        const Eigen::Vector3d rgb = hsvToRgb(hue[k], 1.0, val);
        for (int c = 0; c < 3; ++c) img(std::size_t(i), std::size_t(j), std::size_t(c)) = std::uint8_t(std::lround(255 * rgb(c)));
      }
    return img;
  }

  /// HSV (all in [0, 1]) to RGB in [0, 1].

  /// Normalised 1D Gaussian.
  static double gauss(double x, double s) {
    return std::exp(-x * x / (2 * s * s)) / (s * 2.5066282746310002);
  }
  /// sum_{k in Z} g_s(x + k pi): every term within pi + 9 s of 0 (terms beyond are below 1e-17
  /// of the largest), or for s > 1 radian the Poisson sum (1/pi) sum_n exp(-2 n^2 s^2) cos(2 n x).
  static double periodicGauss(double x, double s) {
    if (s > 1.0) {
      x = std::fmod(x, kPi);
      double sum = 1;
      for (int n = 1; n < 8; ++n) sum += 2 * std::exp(-2.0 * n * n * s * s) * std::cos(2.0 * n * x);
      return sum / kPi;
    }
    x = std::fmod(x, kPi);
    if (x < 0) x += kPi;
    const int K = int(std::ceil(9.0 * s / kPi)) + 2;
    double sum = 0;
    for (int k = -K; k <= K; ++k) sum += gauss(x + k * kPi, s);
    return sum;
  }

private:

  static std::string num(double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.17g", x);
    return b;
  }

  static void validateArguments(const char* who, int w, int h, int a, double ss, double sp) {
    const std::string f = who;
    if (w < 1) throw InvalidArgument(f + ": width must be >= 1, got " + std::to_string(w));
    if (h < 1) throw InvalidArgument(f + ": height must be >= 1, got " + std::to_string(h));
    if (a < 1) throw InvalidArgument(f + ": angles must be >= 1, got " + std::to_string(a));
    if (double(w) * h * a > 2.0e9)
      throw InvalidArgument(f + ": grid of " + std::to_string(w) + "x" + std::to_string(h) + "x" + std::to_string(a) +
                            " cells is too large (expected at most 2e9 cells)");
    if (!(ss > 0) || !std::isfinite(ss))
      throw InvalidArgument(f + ": sigmaS must be finite and > 0 (pixels), got " + num(ss));
    if (!(sp > 0) || !std::isfinite(sp))
      throw InvalidArgument(f + ": sigmaPhi must be finite and > 0 (angle bins), got " + num(sp));
  }

  static void validateSamples(const char* who, const std::vector<Sample>& samples) {
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const Sample& s = samples[i];
      if (!std::isfinite(s.u) || !std::isfinite(s.v) || !std::isfinite(s.phi))
        throw InvalidArgument(std::string(who) + ": sample " + std::to_string(i) +
                              " must be finite (u, v, phi), got (" + num(s.u) + ", " + num(s.v) + ", " + num(s.phi) +
                              ")");
    }
  }

  bool isInside(const Sample& s) const noexcept { return s.u >= 0 && s.u <= W_ && s.v >= 0 && s.v <= H_; }

  // ---- error bound of the fast path ----------------------------------------------------------

  // The smallest two-significant-digit decimal >= b, as the double that "%.1e" prints and reads
  // back (so the printed bound is itself a bound).
  static double roundUp2(double b) {
    if (!(b > 0) || !std::isfinite(b)) return b;
    const double p = std::pow(10.0, std::floor(std::log10(b)) - 1);
    for (int k = std::max(1, int(std::floor(b / p)) - 1);; ++k) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.1e", k * p);
      const double r = std::strtod(buf, nullptr);
      if (r >= b) return r;
    }
  }

  static double exactErrorBound() {
    // cut 4e-13, double sums of <= 2N positive terms (2N * 1.1e-16 <= 1e-9), Scalar rounding
    return roundUp2(5e-13 + 1e-9 + 1.01 * std::numeric_limits<Scalar>::epsilon() / 2);
  }

  static double lebesgue(int P) { return P <= 6 ? 1.391 : P <= 8 ? 1.489 : 1.624; }

  // Convolution radius (lattice nodes) for sigma sn in lattice nodes.
  static int modelRadius(double sn, int P) { return int(std::ceil(7.0 * sn)) + P / 2; }

  static double fastBound(double sigmaS, int h, int P) {
    const double den = 1.0 - 0.3775 / (sigmaS * sigmaS);
    if (!(den > 0) || !std::isfinite(sigmaS) || h < 1 || h > 16) return std::numeric_limits<double>::infinity();
    const double sn = sigmaS / h;
    // Above sn = 64 the interpolation part keeps falling (as (1/sn)^P) and the truncation part
    // tends to its continuum value (< 1e-9): the constant at 64, at least 2e-9, bounds it.
    const double c1 = sn > 64 ? std::max(pipelineConstant(64.0, h, P), 2e-9) : pipelineConstant(sn, h, P);
    const double L2 = lebesgue(P) * lebesgue(P);
    // double sums of <= 2N terms weighted by Lagrange weights (sum |w| <= Lebesgue constant) in
    // up to four separable stages, the exact part for outside samples, the final Scalar rounding
    const double rounding = 1.5e-8 * L2 * L2 + 5e-13 + 1.01 * std::numeric_limits<Scalar>::epsilon() / 2;
    return roundUp2((2 * c1 + c1 * c1) / den + rounding);
  }

  // P-point Lagrange basis on nodes -(P/2-1) .. P/2 at t in [0, 1) (P <= 12): prefix and
  // suffix products of (t - x_m) times the constant 1 / prod_{m != k} (x_k - x_m).
  static void lagrangeWeights(int P, double t, double* w) {
    const int o = P / 2 - 1;
    double pre[12], suf[13];
    pre[0] = 1;
    for (int k = 1; k < P; ++k) pre[k] = pre[k - 1] * (t - (k - 1 - o));
    suf[P] = 1;
    for (int k = P - 1; k > 0; --k) suf[k] = suf[k + 1] * (t - (k - o));
    static const auto inv = [] {
      std::array<std::array<double, 12>, 13> a{};
      for (int n = 2; n <= 12; n += 2)
        for (int k = 0; k < n; ++k) {
          double den = 1;
          for (int m = 0; m < n; ++m)
            if (m != k) den *= double(k - m);
          a[std::size_t(n)][std::size_t(k)] = 1.0 / den;
        }
      return a;
    }();
    for (int k = 0; k < P; ++k) w[k] = pre[k] * suf[k + 1] * inv[std::size_t(P)][std::size_t(k)];
  }

  // sup_z |e(z)| / g_{lambda sn}(z) of the 1D pipeline (splat, convolution cut at R nodes,
  // interpolation for h > 1) in lattice units, minimised over lambda, times a margin 1.1.
  static double pipelineConstant(double sn, int h, int P) {
    static std::mutex mutex;
    static std::map<std::tuple<double, int, int>, double> cache;
    const auto key = std::make_tuple(sn, h, P);
    {
      std::lock_guard<std::mutex> lock(mutex);
      const auto it = cache.find(key);
      if (it != cache.end()) return it->second;
    }
    const int o = P / 2 - 1, R = modelRadius(sn, P), Dm = R + 2 * P + 10, nt = 32;
    static const double lams[] = {1.05, 1.1, 1.15, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.85, 2.0, 2.25, 2.5, 3.0, 4.0};
    constexpr int nl = int(sizeof lams / sizeof lams[0]);
    double best[nl];
    double logNorm[nl], inv2[nl];
    for (int q = 0; q < nl; ++q) {
      best[q] = -std::numeric_limits<double>::infinity();
      logNorm[q] = std::log(lams[q] * sn * 2.5066282746310002);
      inv2[q] = 1.0 / (2 * lams[q] * lams[q] * sn * sn);
    }
    const int off = Dm + 2 * P;
    std::vector<double> gt(static_cast<std::size_t>(2 * off + 1));
    for (int d = -off; d <= off; ++d) gt[std::size_t(d + off)] = std::abs(d) <= R ? gauss(d, sn) : 0.0;
    std::vector<double> V(static_cast<std::size_t>(2 * (Dm + P) + 1)), wt(static_cast<std::size_t>(P));
    std::vector<std::vector<double>> ws(static_cast<std::size_t>(h), std::vector<double>(static_cast<std::size_t>(P)));
    for (int r = 0; r < h; ++r) lagrangeWeights(P, double(r) / h, ws[std::size_t(r)].data());
    for (int it = 0; it < nt; ++it) {
      const double t = double(it) / nt;
      lagrangeWeights(P, t, wt.data());
      for (int c = -(Dm + P); c <= Dm + P; ++c) {
        double v = 0;
        for (int k = 0; k < P; ++k) v += wt[std::size_t(k)] * gt[std::size_t(c - (k - o) + off)];
        V[std::size_t(c + Dm + P)] = v;
      }
      for (int r = 0; r < h; ++r) {
        const double s = double(r) / h;
        for (int D = -Dm; D <= Dm; ++D) {
          double out = 0;
          if (h == 1) out = V[std::size_t(D + Dm + P)];
          else
            for (int j = 0; j < P; ++j) out += ws[std::size_t(r)][std::size_t(j)] * V[std::size_t(D + j - o + Dm + P)];
          const double z = D + s - t, e = std::fabs(out - gauss(z, sn));
          if (!(e > 0)) continue;
          const double le = std::log(e);
          for (int q = 0; q < nl; ++q) best[q] = std::max(best[q], le + z * z * inv2[q] + logNorm[q]);
        }
      }
    }
    double c = std::numeric_limits<double>::infinity();
    for (int q = 0; q < nl; ++q) c = std::min(c, std::exp(best[q]));
    c *= 1.1;
    std::lock_guard<std::mutex> lock(mutex);
    if (cache.size() > 4096) cache.clear();
    cache[key] = c;
    return c;
  }

  // ---- plan of the fast path ----------------------------------------------------------------

  struct Axis {
    int n = 0;       // output cells
    int latLo = 0;   // first lattice node (node c sits at pixel coordinate 0.5 + h c)
    int latN = 0;    // lattice nodes
    int outLo = 0;   // first node the convolution outputs
    int outN = 0;    // nodes it outputs
    int radius = 0;  // convolution radius in nodes
  };
  struct FastPlan {
    int h = 1, order = 6;
    double bound = 0;
    Axis u, v;
  };

  static Axis makeAxis(int n, int h, int P, int R) {
    const int o = P / 2 - 1;
    // centres in [0, n] have m = floor((x - 0.5) / h) in [floor(-0.5 / h), floor((n - 0.5) / h)]
    const int splatLo = int(std::floor(-0.5 / h)) - o, splatHi = int(std::floor((n - 0.5) / h)) + P - 1 - o;
    Axis a;
    a.n = n;
    a.outLo = h == 1 ? 0 : -o;
    const int outHi = h == 1 ? n - 1 : (n - 1) / h + P - 1 - o;
    a.outN = outHi - a.outLo + 1;
    const int dmax = std::max({0, splatHi - a.outLo, outHi - splatLo});
    a.radius = std::min(R, dmax);  // no node pair is farther apart than dmax
    a.latLo = std::min(splatLo, a.outLo - a.radius);
    a.latN = std::max(splatHi, outHi + a.radius) - a.latLo + 1;
    return a;
  }

  bool planFast(std::size_t inside, FastPlan& plan) const {
    double bestCost = std::numeric_limits<double>::infinity();
    bool found = false;
    for (int h = 1; h <= 4; ++h) {
      const int P = fastOrderFor(sigmaS_, h);
      const double b = fastBound(sigmaS_, h, P);
      if (!(b <= kFastTarget)) break;  // a coarser lattice is no more accurate
      FastPlan c;
      c.h = h;
      c.order = P;
      c.bound = b;
      const int R = modelRadius(sigmaS_ / h, P);
      c.u = makeAxis(W_, h, P, R);
      c.v = makeAxis(H_, h, P, R);
      const double A = A_, n2 = double(inside);
      double cost = n2 * (P * P * A + 4 * P * A) + double(c.u.latN) * c.v.latN * A +
                    double(c.u.latN) * c.v.outN * A * (c.v.radius + 1) + double(c.u.outN) * c.v.outN * A * (c.u.radius + 1);
      if (h > 1) cost += (double(c.u.outN) * H_ + double(W_) * H_) * A * P;
      if (cost < bestCost) {
        bestCost = cost;
        plan = c;
        found = true;
      }
    }
    return found;
  }

  // d = w x, d += w x, d += w (x + y): unrolled by four so that -O2 vectorises them.
  static void scaleTo(double* __restrict d, const double* __restrict x, double w, std::size_t n) noexcept {
    std::size_t q = 0;
    for (; q + 4 <= n; q += 4) {
      d[q] = w * x[q];
      d[q + 1] = w * x[q + 1];
      d[q + 2] = w * x[q + 2];
      d[q + 3] = w * x[q + 3];
    }
    for (; q < n; ++q) d[q] = w * x[q];
  }
  static void addScaled(double* __restrict d, const double* __restrict x, double w, std::size_t n) noexcept {
    std::size_t q = 0;
    for (; q + 4 <= n; q += 4) {
      d[q] += w * x[q];
      d[q + 1] += w * x[q + 1];
      d[q + 2] += w * x[q + 2];
      d[q + 3] += w * x[q + 3];
    }
    for (; q < n; ++q) d[q] += w * x[q];
  }
  static void addScaledPair(double* __restrict d, const double* __restrict x, const double* __restrict y, double w,
                            std::size_t n) noexcept {
    std::size_t q = 0;
    for (; q + 4 <= n; q += 4) {
      d[q] += w * (x[q] + y[q]);
      d[q + 1] += w * (x[q + 1] + y[q + 1]);
      d[q + 2] += w * (x[q + 2] + y[q + 2]);
      d[q + 3] += w * (x[q + 3] + y[q + 3]);
    }
    for (; q < n; ++q) d[q] += w * (x[q] + y[q]);
  }

  // ---- exact pieces shared by both builders ---------------------------------------------------

  // w[l] = scale * sum_{k in Z} g_sp((l + 0.5) pi / A - phi + k pi), l < A: every copy k reaching
  // a bin centre within rho (rho^2 = dmin^2 + 2 sp^2 log(1/delta), dmin the distance to the
  // nearest bin centre) is added for all bins, so the dropped copies sum to < 2 delta max_l w[l].
  static void angleWeights(double phi, int A, double sp, double logInvDelta, double scale, double* w) {
    const double step = kPi / A;
    double c = std::fmod(phi, kPi);
    if (c < 0) c += kPi;
    for (int l = 0; l < A; ++l) w[l] = 0;
    if (sp > 1.0) {  // Poisson summation: (1/pi) sum_n exp(-2 n^2 sp^2) cos(2 n x), terms < delta dropped
      const int nmax = int(std::ceil(std::sqrt(logInvDelta / (2 * sp * sp)))) + 1;
      for (int l = 0; l < A; ++l) {
        const double x = (l + 0.5) * step - c;
        double s = 1;
        for (int n = 1; n <= nmax; ++n) s += 2 * std::exp(-2.0 * n * n * sp * sp) * std::cos(2.0 * n * x);
        w[l] = scale * s / kPi;
      }
      return;
    }
    const double f = c / step - 0.5, dmin = std::fabs(f - std::round(f)) * step;
    const double rho = std::sqrt(dmin * dmin + 2 * sp * sp * logInvDelta);
    const double b0 = 0.5 * step, bA = (A - 0.5) * step;
    const int kLo = int(std::ceil((c - bA - rho) / kPi)), kHi = int(std::floor((c - b0 + rho) / kPi));
    const double norm = scale / (sp * 2.5066282746310002), inv2 = 1.0 / (2 * sp * sp), q = std::exp(-step * step / (sp * sp));
    for (int k = kLo; k <= kHi; ++k) {
      const double mu = c - k * kPi;  // this copy's centre on the bin axis
      const int ls = int(std::clamp(std::round(mu / step - 0.5), 0.0, double(A - 1)));
      const double d = (ls + 0.5) * step - mu, e = std::exp(-d * d * inv2);
      w[ls] += norm * e;
      // neighbours by the ratio recurrence (values fall away from the peak: no overflow)
      double r = std::exp(-(2 * d * step + step * step) * inv2), x = e;
      for (int l = ls + 1; l < A && x > 0; ++l) {
        x *= r;
        r *= q;
        w[l] += norm * x;
      }
      r = std::exp((2 * d * step - step * step) * inv2);
      x = e;
      for (int l = ls - 1; l >= 0 && x > 0; --l) {
        x *= r;
        r *= q;
        w[l] += norm * x;
      }
    }
  }

  // out[j - j0] = g_s(j + 0.5 - centre) for j in [j0, j1], by the ratio recurrence from the peak.
  static void gaussRun(double centre, double s, int j0, int j1, double* out) {
    const double inv2 = 1.0 / (2 * s * s), norm = 1.0 / (s * 2.5066282746310002), q = std::exp(-1.0 / (s * s));
    const int js = int(std::clamp(std::floor(centre), double(j0), double(j1)));
    const double d = js + 0.5 - centre, e = norm * std::exp(-d * d * inv2);
    out[js - j0] = e;
    double r = std::exp(-(2 * d + 1) * inv2), x = e;
    for (int j = js + 1; j <= j1; ++j) {
      x *= r;
      r *= q;
      out[j - j0] = x;
    }
    r = std::exp((2 * d - 1) * inv2);
    x = e;
    for (int j = js - 1; j >= j0; --j) {
      x *= r;
      r *= q;
      out[j - j0] = x;
    }
  }

  struct ExactCentre {
    double u = 0, v = 0;
    int i0 = 1, i1 = 0, j0 = 1, j1 = 0;  // cell ranges within the cut (empty: skipped)
  };
  // Kernel centres evaluated directly, sorted by i0, with A angle weights each.
  struct ExactSet {
    std::vector<ExactCentre> centres;
    std::vector<int> starts;       // centres[k].i0, ascending
    std::vector<double> weights;   // A per centre
    int widest = 0;                // largest i1 - i0 + 1
    bool empty() const noexcept { return centres.empty(); }
  };

  static double logInvDelta(std::size_t n) { return std::log(2.0 * double(std::max<std::size_t>(n, 1))) + 13 * std::log(10.0); }

  // The kernel centres samples[which[.]] (not their mirrors: see storePair).
  ExactSet prepareExact(const std::vector<Sample>& samples, const std::vector<std::size_t>& which) const {
    const std::size_t n2 = which.size();
    const double scale = 1.0 / (2.0 * double(samples.size())), L = logInvDelta(samples.size());
    const double sp = sigmaPhi_ * kPi / A_, ss = sigmaS_;
    const std::size_t A = std::size_t(A_);
    std::vector<ExactCentre> all(n2);
    std::vector<double> allW(n2 * A);
    auto range = [&](double x, int n, int& a, int& b) {
      const double nearest = std::clamp(std::floor(x), 0.0, double(n - 1)) + 0.5, dmin = std::fabs(x - nearest);
      if (!(dmin <= 38 * ss)) return false;  // below 1e-313 of a peak: underflows to 0 anyway
      const double rho = std::sqrt(dmin * dmin + 2 * ss * ss * L);
      a = int(std::max(0.0, std::ceil(x - 0.5 - rho)));
      b = int(std::min(double(n - 1), std::floor(x - 0.5 + rho)));
      return a <= b;
    };
    parallel_for(std::size_t(0), n2, [&](std::size_t k) {
      const Sample& s = samples[which[k]];
      ExactCentre e;
      e.u = s.u;
      e.v = s.v;
      if (range(e.u, W_, e.i0, e.i1) && range(e.v, H_, e.j0, e.j1))
        angleWeights(s.phi, A_, sp, L, scale, &allW[k * A]);
      else
        e.i0 = 1, e.i1 = 0;
      all[k] = e;
    }, std::size_t(256));
    std::vector<std::size_t> order;
    for (std::size_t k = 0; k < n2; ++k)
      if (all[k].i0 <= all[k].i1) order.push_back(k);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return all[a].i0 < all[b].i0; });
    ExactSet set;
    set.centres.reserve(order.size());
    set.weights.resize(order.size() * A);
    for (std::size_t k = 0; k < order.size(); ++k) {
      set.centres.push_back(all[order[k]]);
      set.starts.push_back(all[order[k]].i0);
      set.widest = std::max(set.widest, all[order[k]].i1 - all[order[k]].i0 + 1);
      std::copy(&allW[order[k] * A], &allW[order[k] * A] + A, &set.weights[k * A]);
    }
    return set;
  }

  // Adds the set's kernels to column i (H x A doubles, [j][l]).
  void addExactColumn(const ExactSet& set, int i, double* col, std::vector<double>& gv) const {
    if (set.empty()) return;
    const std::size_t A = std::size_t(A_);
    const double x = i + 0.5;
    const auto lo = std::lower_bound(set.starts.begin(), set.starts.end(), i - set.widest + 1) - set.starts.begin();
    const auto hi = std::upper_bound(set.starts.begin(), set.starts.end(), i) - set.starts.begin();
    for (auto k = lo; k < hi; ++k) {
      const ExactCentre& e = set.centres[std::size_t(k)];
      if (e.i1 < i) continue;
      const double gu = gauss(x - e.u, sigmaS_);
      if (!(gu > 0)) continue;
      gv.resize(std::size_t(e.j1 - e.j0 + 1));
      gaussRun(e.v, sigmaS_, e.j0, e.j1, gv.data());
      const double* w = &set.weights[std::size_t(k) * A];
      for (int j = e.j0; j <= e.j1; ++j) {
        const double g = gu * gv[std::size_t(j - e.j0)];
        addScaled(col + std::size_t(j) * A, w, g, A);
      }
    }
  }

  // F = the density of the original centres only (times 1/(2N)). The mirror maps cell centre
  // (i, j, l) onto cell centre (W-1-i, j, A-1-l) and the kernel is mirror-invariant, so
  // p(i, j, l) = F(i, j, l) + F(W-1-i, j, A-1-l). fi, fm: F at columns i and W-1-i.
  void storePair(int i, const double* fi, const double* fm) {
    const std::size_t A = std::size_t(A_);
    auto put = [&](int col, const double* a, const double* b) {
      Scalar* dst = &data_[index(col, 0, 0)];
      for (int j = 0; j < H_; ++j) {
        const double* x = a + std::size_t(j) * A;
        const double* y = b + std::size_t(j) * A;
        Scalar* d = dst + std::size_t(j) * A;
        for (std::size_t l = 0; l < A; ++l) d[l] = Scalar(std::max(0.0, x[l] + y[A - 1 - l]));
      }
    };
    put(i, fi, fm);
    if (W_ - 1 - i != i) put(W_ - 1 - i, fm, fi);
  }

  void buildExact(const std::vector<Sample>& samples, const ProgressCallback& progress) {
    std::vector<std::size_t> all(samples.size());
    std::iota(all.begin(), all.end(), std::size_t(0));
    const ExactSet set = prepareExact(samples, all);
    const int pairs = (W_ + 1) / 2;
    ParallelProgress prog(progress, "Parzen map (exact)", std::size_t(pairs));
    parallel_for(0, pairs, [&](int i) {
      const std::size_t n = std::size_t(H_) * std::size_t(A_);
      std::vector<double> fi(n, 0.0), fm(n, 0.0), gv;
      addExactColumn(set, i, fi.data(), gv);
      if (W_ - 1 - i != i) addExactColumn(set, W_ - 1 - i, fm.data(), gv);
      storePair(i, fi.data(), W_ - 1 - i != i ? fm.data() : fi.data());
      prog.tick();
    });
    prog.finish();
  }

  // ---- the fast builder -----------------------------------------------------------------------

  void buildFast(const std::vector<Sample>& samples, const FastPlan& plan, const ProgressCallback& progress) {
    const int h = plan.h, P = plan.order, o = P / 2 - 1;
    const std::size_t A = std::size_t(A_);
    const Axis &au = plan.u, &av = plan.v;
    std::vector<std::size_t> in, out;
    for (std::size_t i = 0; i < samples.size(); ++i) (isInside(samples[i]) ? in : out).push_back(i);
    const ExactSet outside = prepareExact(samples, out);
    reportProgress(progress, "Parzen map: splat", 0, 4);

    // Kernel centres (the inside samples; the mirrors come from storePair) in lattice coordinates.
    struct Centre {
      double tu, tv, phi;
      int bu, bv;  // lattice index of the first of the P nodes
    };
    const std::size_t n2 = in.size();
    std::vector<Centre> cs(n2);
    parallel_for(std::size_t(0), n2, [&](std::size_t k) {
      const Sample& s = samples[in[k]];
      const double qu = (s.u - 0.5) / h, qv = (s.v - 0.5) / h;
      const double mu = std::floor(qu), mv = std::floor(qv);
      cs[k] = Centre{qu - mu, qv - mv, s.phi, int(mu) - o - au.latLo, int(mv) - o - av.latLo};
    }, std::size_t(1024));

    // Centres sorted by lattice cell (stable counting sort): neighbouring centres share nodes.
    const std::size_t nv = std::size_t(av.latN), cells = std::size_t(au.latN) * nv;
    std::vector<std::size_t> first(cells + 1, 0), order(n2);
    for (std::size_t k = 0; k < n2; ++k) ++first[std::size_t(cs[k].bu) * nv + std::size_t(cs[k].bv) + 1];
    for (std::size_t q = 0; q < cells; ++q) first[q + 1] += first[q];
    {
      std::vector<std::size_t> fill(first.begin(), first.end() - 1);
      for (std::size_t k = 0; k < n2; ++k) order[fill[std::size_t(cs[k].bu) * nv + std::size_t(cs[k].bv)]++] = k;
    }

    // Splat, parallel over stripes of lattice columns; each stripe adds the centres reaching it
    // in the sorted order, so the sums do not depend on the thread count.
    const double scale = 1.0 / (2.0 * double(samples.size())), L = logInvDelta(samples.size());
    const double sp = sigmaPhi_ * kPi / A_;
    LargeVector<double> lat(cells * A, 0.0);
    std::vector<char> used(static_cast<std::size_t>(au.latN), 0);
    const int stripes = std::max(1, std::min(au.latN, 4 * parallelThreads()));
    parallel_for(0, stripes, [&](int st) {
      const int c0 = int(std::int64_t(au.latN) * st / stripes), c1 = int(std::int64_t(au.latN) * (st + 1) / stripes);
      std::vector<double> ga(A), wvga(static_cast<std::size_t>(P) * A), wu(static_cast<std::size_t>(P)), wv(static_cast<std::size_t>(P));
      const std::size_t len = std::size_t(P) * A;
      std::vector<double> acc(std::size_t(P) * len);  // one group's P x P x A block (stays in cache)
      const std::size_t kb = first[std::size_t(std::max(0, c0 - P + 1)) * nv], ke = first[std::size_t(c1) * nv];
      for (std::size_t g0 = kb, g1; g0 < ke; g0 = g1) {
        // a group: the centres with the same first node (consecutive in the sorted order)
        const int bu = cs[order[g0]].bu, bv = cs[order[g0]].bv;
        for (g1 = g0 + 1; g1 < ke && cs[order[g1]].bu == bu && cs[order[g1]].bv == bv; ++g1) {
        }
        const int a0 = std::max(0, c0 - bu), a1 = std::min(P, c1 - bu);  // node columns in this stripe
        for (std::size_t kk = g0; kk < g1; ++kk) {
          const Centre& c = cs[order[kk]];
          angleWeights(c.phi, A_, sp, L, scale, ga.data());
          lagrangeWeights(P, c.tu, wu.data());
          lagrangeWeights(P, c.tv, wv.data());
          for (int b = 0; b < P; ++b) scaleTo(&wvga[std::size_t(b) * A], ga.data(), wv[std::size_t(b)], A);
          for (int a = a0; a < a1; ++a) {
            double* dst = g1 - g0 == 1 ? &lat[(std::size_t(bu + a) * nv + std::size_t(bv)) * A] : &acc[std::size_t(a) * len];
            if (g1 - g0 > 1 && kk == g0) scaleTo(dst, wvga.data(), wu[std::size_t(a)], len);
            else addScaled(dst, wvga.data(), wu[std::size_t(a)], len);
          }
        }
        for (int a = a0; a < a1; ++a) {
          used[std::size_t(bu + a)] = 1;
          if (g1 - g0 > 1) addScaled(&lat[(std::size_t(bu + a) * nv + std::size_t(bv)) * A], &acc[std::size_t(a) * len], 1.0, len);
        }
      }
    });
    reportProgress(progress, "Parzen map: convolve v", 1, 4);

    // Sampled Gaussians at node offsets.
    auto kernel = [&](int R) {
      std::vector<double> g(static_cast<std::size_t>(R) + 1);
      for (int k = 0; k <= R; ++k) g[std::size_t(k)] = gauss(double(k) * h, sigmaS_);
      return g;
    };
    const std::vector<double> gkV = kernel(av.radius), gkU = kernel(au.radius);

    // Convolve along v: t1[cu][o][l], o < av.outN.
    const std::size_t rowV = std::size_t(av.outN) * A;
    LargeVector<double> t1(std::size_t(au.latN) * rowV, 0.0);
    parallel_for(0, au.latN, [&](int cu) {
      if (!used[std::size_t(cu)]) return;
      const double* c = &lat[std::size_t(cu) * nv * A] + std::size_t(av.outLo - av.latLo) * A;
      double* dst = &t1[std::size_t(cu) * rowV];
      scaleTo(dst, c, gkV[0], rowV);
      for (int k = 1; k <= av.radius; ++k)
        addScaledPair(dst, c - std::size_t(k) * A, c + std::size_t(k) * A, gkV[std::size_t(k)], rowV);
    });
    LargeVector<double>().swap(lat);
    reportProgress(progress, "Parzen map: convolve u", 2, 4);

    // Convolve along u: output node au.outLo + o from t1 columns around it.
    auto convolveU = [&](int o2, double* dst) {
      const int cc = au.outLo + o2 - au.latLo;
      const double* c = &t1[std::size_t(cc) * rowV];
      scaleTo(dst, c, gkU[0], rowV);
      for (int k = 1; k <= au.radius; ++k) {
        if (!used[std::size_t(cc - k)] && !used[std::size_t(cc + k)]) continue;  // both columns zero
        addScaledPair(dst, &t1[std::size_t(cc - k) * rowV], &t1[std::size_t(cc + k) * rowV], gkU[std::size_t(k)], rowV);
      }
    };

    if (h == 1) {  // lattice nodes are the pixel centres
      reportProgress(progress, "Parzen map: interpolate", 3, 4);
      parallel_for(0, (W_ + 1) / 2, [&](int i) {
        std::vector<double> fi(rowV), fm(rowV), gv;
        const int m = W_ - 1 - i;
        convolveU(i, fi.data());
        addExactColumn(outside, i, fi.data(), gv);
        if (m != i) {
          convolveU(m, fm.data());
          addExactColumn(outside, m, fm.data(), gv);
        }
        storePair(i, fi.data(), m != i ? fm.data() : fi.data());
      });
    } else {
      LargeVector<double> t2(std::size_t(au.outN) * rowV, 0.0);
      parallel_for(0, au.outN, [&](int o2) { convolveU(o2, &t2[std::size_t(o2) * rowV]); });
      LargeVector<double>().swap(t1);
      reportProgress(progress, "Parzen map: interpolate", 3, 4);
      std::vector<std::vector<double>> wr(static_cast<std::size_t>(h), std::vector<double>(static_cast<std::size_t>(P)));
      for (int r = 0; r < h; ++r) lagrangeWeights(P, double(r) / h, wr[std::size_t(r)].data());
      // Along v: t3[o2][j][l]; pixel j sits at node j / h + (j % h) / h, nodes c - o .. c + P-1-o
      // are t2 indices c .. c + P - 1.
      const std::size_t rowH = std::size_t(H_) * A;
      LargeVector<double> t3(std::size_t(au.outN) * rowH, 0.0);
      parallel_for(0, au.outN, [&](int o2) {
        for (int j = 0; j < H_; ++j) {
          const int c = j / h, r = j % h;
          double* dst = &t3[std::size_t(o2) * rowH + std::size_t(j) * A];
          for (int b = 0; b < P; ++b)
            addScaled(dst, &t2[std::size_t(o2) * rowV + std::size_t(c + b) * A], wr[std::size_t(r)][std::size_t(b)], A);
        }
      });
      LargeVector<double>().swap(t2);
      auto column = [&](int i, double* row, std::vector<double>& gv) {
        const int c = i / h, r = i % h;
        scaleTo(row, &t3[std::size_t(c) * rowH], wr[std::size_t(r)][0], rowH);
        for (int a = 1; a < P; ++a) addScaled(row, &t3[std::size_t(c + a) * rowH], wr[std::size_t(r)][std::size_t(a)], rowH);
        addExactColumn(outside, i, row, gv);
      };
      parallel_for(0, (W_ + 1) / 2, [&](int i) {
        std::vector<double> fi(rowH), fm(rowH), gv;
        const int m = W_ - 1 - i;
        column(i, fi.data(), gv);
        if (m != i) column(m, fm.data(), gv);
        storePair(i, fi.data(), m != i ? fm.data() : fi.data());
      });
    }
    reportProgress(progress, "Parzen map", 4, 4);
  }

  int W_ = 0, H_ = 0, A_ = 0;
  double sigmaS_ = 10, sigmaPhi_ = 2;
  Method method_ = Method::Exact;
  int h_ = 0, order_ = 0;
  LargeVector<Scalar> data_;
};

}  // namespace morphage
