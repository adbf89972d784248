/// \file parzen_map3d.hpp
/// The wrinkle occurrence map (thesis 5.2.3, eq. 5.5-5.6): a Parzen (Gaussian kernel) density
/// over texture position and undirected tangent angle, mirrored left-right, periodic in the
/// angle, precomputed on a W x H x A grid.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/image/image.hpp"
#include "morphage/core/large_buffer.hpp"

#if defined(_OPENMP)
#define MORPHAGE_PARZEN_SIMD _Pragma("omp simd")
#else
#define MORPHAGE_PARZEN_SIMD
#endif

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
/// of kernel mass inside the texture (1 when samples stay > 4 sigma from the border).
/// Cell (i, j, l) holds p at u = i + 0.5, v = j + 0.5, phi = (l + 0.5) pi / A; storage index
/// ((i * H) + j) * A + l, i.e. [i][j][l] with l fastest (as the `parzen` command writes it).
///
/// Two builders:
/// - `Method::Exact` evaluates the formula per cell (kernels cut at 8.5 sigma, i.e. below
///   1e-15 of their peak), O(N * (17 sigmaS)^2 * A): the reference.
/// - `Method::Fast` (default): every kernel centre is splatted with 6-point Lagrange weights
///   onto a lattice of spacing h pixels in u and v (h = 1..4, the largest allowed by the bound
///   below) and 1/r bins in the angle (r = ceil(3.8 / sigmaPhi)); then the wrapped angle
///   Gaussian is applied as a periodic convolution sampled at the A bin centres, the spatial
///   Gaussian as a separable convolution (both cut at 5.26 sigma, tail < 1e-6 of the peak), and
///   for h > 1 6-point Lagrange interpolation brings the lattice back to the pixel centres.
///   Splatting with interpolation weights equals interpolating the kernel at its centre, so
///   each stage and dimension errs by at most the Lagrange remainder
///   (225/64)/720 h^6 max|g^(6)| = 0.0733 (h/sigma)^6 g(0). Two spatial dimensions with two
///   stages (one when h = 1) and the angle give `fastErrorBound()` = 4 * 0.0733 (h/sigmaS)^6 +
///   0.0733 / (r sigmaPhi)^6 + 3e-6, relative to the peak of one kernel; as every error term
///   sits under a kernel of the same sample, this bounds the error relative to the map maximum
///   too. With the thesis's sigmaS = 10, sigmaPhi = 2: h = 2, r = 2, bound 5e-5; measured
///   errors are several times lower (tests check 1e-3 of the maximum at every cell). Below
///   sigmaS ~ 2.6 pixels even h = 1 has a bound above 1e-4 (2.3e-3 at sigmaS = 2, where the
///   measured error is still below 1e-3 of the maximum).
///   Cost: 216 lattice updates per kernel centre, then O(lattice) passes.

template <class Scalar = float>
class ParzenMap3D {
public:
  enum class Method { Fast, Exact };

  /// One sample: position in texture pixels, tangent angle in radians (any value; it is
  /// periodic with period pi).
  struct Sample {
    double u = 0, v = 0, phi = 0;
  };

  ParzenMap3D() = default;

  /// An all-zero W x H x A map with the given kernel widths (sigmaS pixels, sigmaPhi bins).
  ParzenMap3D(int width, int height, int angles, double sigmaS, double sigmaPhi)
      : W_(width), H_(height), A_(angles), sigmaS_(sigmaS), sigmaPhi_(sigmaPhi) {
    validateSize(width, height, angles, sigmaS, sigmaPhi);
    data_.assign(std::size_t(W_) * std::size_t(H_) * std::size_t(A_), Scalar(0));
  }

  /// Builds the map from samples (mirrored as in the formula). Throws InvalidArgument on
  /// non-finite samples or bad sizes; an empty sample list gives an all-zero map.
  static ParzenMap3D build(const std::vector<Sample>& samples, int width, int height, int angles, double sigmaS,
                           double sigmaPhi, Method method = Method::Fast, const ProgressCallback& progress = {}) {
    ParzenMap3D map(width, height, angles, sigmaS, sigmaPhi);
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (!std::isfinite(samples[i].u) || !std::isfinite(samples[i].v) || !std::isfinite(samples[i].phi))
        throw InvalidArgument("ParzenMap3D::build: sample " + std::to_string(i) + " is not finite");
    if (samples.empty()) return map;
    if (method == Method::Exact) map.buildExact(samples, progress);
    else map.buildFast(samples, progress);
    return map;
  }

  /// The formula evaluated directly at one point (O(N)), for validation.
  static double evaluateExact(const std::vector<Sample>& samples, int width, int angles, double sigmaS,
                              double sigmaPhi, double u, double v, double phi) {
    if (samples.empty()) return 0.0;
    const double pi = 3.14159265358979323846;
    const double sp = sigmaPhi * pi / angles;
    double sum = 0;
    for (const Sample& s : samples) {
      sum += gauss(u - s.u, sigmaS) * gauss(v - s.v, sigmaS) * periodicGauss(phi - s.phi, sp);
      sum += gauss(u - (width - s.u), sigmaS) * gauss(v - s.v, sigmaS) * periodicGauss(phi - (pi - s.phi), sp);
    }
    return sum / (2.0 * double(samples.size()));
  }

  int width() const noexcept { return W_; }
  int height() const noexcept { return H_; }
  int angles() const noexcept { return A_; }
  double sigmaS() const noexcept { return sigmaS_; }
  double sigmaPhi() const noexcept { return sigmaPhi_; }
  /// Lattice spacing h the fast path used (1 for exact builds or an empty map).
  int fastSpacing() const noexcept { return h_; }

  /// Documented bound of the fast path's error relative to the map maximum, for spacing h.
  static double fastErrorBound(double sigmaS, int h, double sigmaPhi = 2.0) {
    // two spatial dimensions, one stage (splat) for h = 1 and two (splat, interpolation) above
    return (h > 1 ? 4.0 : 2.0) * 0.0733 * std::pow(double(h) / sigmaS, 6.0) +
           0.0733 * std::pow(1.0 / (angleRefinement(sigmaPhi) * sigmaPhi), 6.0) + 3e-6;
  }

  /// Angle lattice nodes per bin the fast path uses: ceil(3.8 / sigmaPhi), at least 1.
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
    const double pi = 3.14159265358979323846;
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
    const double pi = 3.14159265358979323846;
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
    const double pi = 3.14159265358979323846;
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
        double rgb[3];
        hsvToRgb(hue[k], 1.0, val, rgb);
        for (int c = 0; c < 3; ++c) img(std::size_t(i), std::size_t(j), std::size_t(c)) = std::uint8_t(std::lround(255 * rgb[c]));
      }
    return img;
  }

  /// HSV (all in [0, 1]) to RGB in [0, 1].
  static void hsvToRgb(double h, double s, double v, double* rgb) {
    h = 6 * (h - std::floor(h));
    const int k = std::min(int(h), 5);
    const double f = h - k, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
    const double table[6][3] = {{v, t, p}, {q, v, p}, {p, v, t}, {p, q, v}, {t, p, v}, {v, p, q}};
    for (int c = 0; c < 3; ++c) rgb[c] = table[k][c];
  }

  /// Normalised 1D Gaussian.
  static double gauss(double x, double s) {
    return std::exp(-x * x / (2 * s * s)) / (s * 2.5066282746310002);
  }
  /// sum_k g_s(x + k pi), cut where terms fall below 1e-16 of the peak.
  static double periodicGauss(double x, double s) {
    const double pi = 3.14159265358979323846;
    x = std::fmod(x, pi);
    if (x < 0) x += pi;
    const int K = int(std::ceil(8.6 * s / pi)) + 1;
    double sum = 0;
    for (int k = -K; k <= K; ++k) sum += gauss(x + k * pi, s);
    return sum;
  }

private:
  static void validateSize(int w, int h, int a, double ss, double sp) {
    if (w < 1 || h < 1 || a < 1)
      throw InvalidArgument("ParzenMap3D: size must be positive, got " + std::to_string(w) + "x" + std::to_string(h) +
                            "x" + std::to_string(a));
    if (double(w) * h * a > 2.0e9)
      throw InvalidArgument("ParzenMap3D: grid of " + std::to_string(w) + "x" + std::to_string(h) + "x" +
                            std::to_string(a) + " cells is too large");
    if (!(ss > 0) || !std::isfinite(ss) || !(sp > 0) || !std::isfinite(sp))
      throw InvalidArgument("ParzenMap3D: sigma_s and sigma_phi must be finite and > 0, got " + std::to_string(ss) +
                            ", " + std::to_string(sp));
  }

  // Mirrored sample list (the 2N kernel centres).
  std::vector<Sample> mirrored(const std::vector<Sample>& samples) const {
    const double pi = 3.14159265358979323846;
    std::vector<Sample> all;
    all.reserve(2 * samples.size());
    for (const Sample& s : samples) {
      all.push_back(s);
      all.push_back(Sample{W_ - s.u, s.v, pi - s.phi});
    }
    return all;
  }

  void buildExact(const std::vector<Sample>& samples, const ProgressCallback& progress) {
    h_ = 1;
    const std::vector<Sample> all = mirrored(samples);
    const double scale = 1.0 / (2.0 * double(samples.size()));
    const double cut = 8.5 * sigmaS_;
    // The reference evaluates the wrapped angle sum term by term (independent of angleWeights).
    const double pi = 3.14159265358979323846, sp = sigmaPhi_ * pi / A_;
    std::vector<double> phiW(all.size() * std::size_t(A_));
    for (std::size_t s = 0; s < all.size(); ++s)
      for (int l = 0; l < A_; ++l)
        phiW[s * std::size_t(A_) + std::size_t(l)] = scale * periodicGauss((l + 0.5) * pi / A_ - all[s].phi, sp);
    // Samples sorted by u so each column i visits only those within the cut.
    std::vector<std::size_t> order(all.size());
    for (std::size_t s = 0; s < order.size(); ++s) order[s] = s;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return all[a].u < all[b].u; });
    std::vector<double> us(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) us[k] = all[order[k]].u;
    std::size_t done = 0;
    parallel_for(0, W_, [&](int i) {
      const double x = i + 0.5;
      auto lo = std::size_t(std::lower_bound(us.begin(), us.end(), x - cut) - us.begin());
      auto hi = std::size_t(std::upper_bound(us.begin(), us.end(), x + cut) - us.begin());
      std::vector<double> col(std::size_t(H_) * std::size_t(A_), 0.0);
      for (std::size_t k = lo; k < hi; ++k) {
        const Sample& s = all[order[k]];
        const double gu = gauss(x - s.u, sigmaS_);
        const int j0 = std::max(0, int(std::floor(s.v - cut))), j1 = std::min(H_ - 1, int(std::ceil(s.v + cut)));
        const double* w = &phiW[order[k] * std::size_t(A_)];
        for (int j = j0; j <= j1; ++j) {
          const double g = gu * gauss(j + 0.5 - s.v, sigmaS_);
          double* c = &col[std::size_t(j) * std::size_t(A_)];
          for (int l = 0; l < A_; ++l) c[l] += g * w[l];
        }
      }
      for (std::size_t q = 0; q < col.size(); ++q) data_[std::size_t(i) * col.size() + q] = Scalar(col[q]);
#if defined(_OPENMP)
#pragma omp critical(morphage_parzen_progress)
#endif
      {
        ++done;
        if (progress && omp_thread0()) reportProgress(progress, "Parzen map (exact)", done, std::size_t(W_));
      }
    });
  }

  static bool omp_thread0() {
#if defined(_OPENMP)
    return omp_get_thread_num() == 0;
#else
    return true;
#endif
  }

  // 6-point Lagrange basis on nodes -2..3 evaluated at t in [0, 1).
  static void lagrange6(double t, double* w) {
    for (int k = 0; k < 6; ++k) {
      const double xk = k - 2;
      double num = 1, den = 1;
      for (int m = 0; m < 6; ++m) {
        if (m == k) continue;
        num *= t - (m - 2);
        den *= xk - (m - 2);
      }
      w[k] = num / den;
    }
  }

  void buildFast(const std::vector<Sample>& samples, const ProgressCallback& progress) {
    // Lattice spacing: the largest h in 1..4 whose bound is <= 1e-4 (and at most the grid size).
    int h = 1;
    for (int c = 4; c >= 1; --c)
      if (4.0 * 0.0733 * std::pow(c / sigmaS_, 6.0) <= 1e-4 && c <= std::max(1, std::min(W_, H_) / 8)) {
        h = c;
        break;
      }
    h_ = h;
    const double scale = 1.0 / (2.0 * double(samples.size()));
    const int A = A_;
    const double sc = sigmaS_ / h;                         // sigma in lattice nodes
    const int R = int(std::ceil(5.26 * sc));               // convolution radius in nodes
    // Output lattice nodes c in [-2, cMax] (node c sits at pixel 0.5 + h c); the splat lattice
    // adds R nodes on each side so every kernel reaching the output is represented.
    const int cuMax = (W_ - 1) / h + 3, cvMax = (H_ - 1) / h + 3;
    const int ou = -2 - R, ov = -2 - R;                    // first splat node
    const int nu = cuMax + R - ou + 1, nv = cvMax + R - ov + 1;
    const std::size_t A_sz = std::size_t(A);
    // Angle lattice: r nodes per bin (node n at bin-centre position n / r), r chosen so the
    // 6-point splat error 0.0733 / (r sigmaPhi)^6 stays below 2.5e-5.
    const int r = angleRefinement(sigmaPhi_);
    const int nA = r * A;
    const std::size_t nA_sz = std::size_t(nA);
    LargeVector<float> alat(std::size_t(nu) * std::size_t(nv) * nA_sz, 0.0f);
    reportProgress(progress, "Parzen map: splat", 0, 4);

    // Splat the 2N kernel centres (sample s/2, mirrored when s is odd) with 6-point Lagrange
    // weights in u, v and angle, parallel over stripes of lattice columns: each stripe handles
    // the centres whose footprint meets it, in centre order, so the sums do not depend on the
    // thread count.
    const std::size_t n2 = 2 * samples.size();
    const double pi = 3.14159265358979323846;
    auto centre = [&](std::size_t s) {
      const Sample& x = samples[s / 2];
      return (s & 1) ? Sample{W_ - x.u, x.v, pi - x.phi} : x;
    };
    LargeVector<int> baseU(n2);
    for (std::size_t s = 0; s < n2; ++s) {
      const double qu = (centre(s).u - 0.5) / h;
      baseU[s] = int(std::clamp(std::floor(qu), -1e6, 1e6)) - 2 - ou;  // far centres fall off the lattice
    }
    const int stripes = std::max(1, std::min(nu, 4 * parallelThreads()));
    parallel_for(0, stripes, [&](int st) {
      const int c0 = int(std::int64_t(nu) * st / stripes), c1 = int(std::int64_t(nu) * (st + 1) / stripes);
      for (std::size_t s = 0; s < n2; ++s) {
        const int bu = baseU[s];
        if (bu + 5 < c0 || bu >= c1) continue;
        const Sample x = centre(s);
        const double qu = (x.u - 0.5) / h, qv = (x.v - 0.5) / h;
        double qa = std::fmod((x.phi * A / pi - 0.5) * r, double(nA));
        if (qa < 0) qa += nA;
        const double fv = std::floor(qv), fa = std::floor(qa);
        double wu[6], wv[6], wa[6];
        lagrange6(qu - std::floor(qu), wu);
        lagrange6(qv - fv, wv);
        lagrange6(qa - fa, wa);
        const int bv = int(std::clamp(fv, -1e6, 1e6)) - 2 - ov;
        int an[6];
        for (int k = 0; k < 6; ++k) an[k] = ((int(fa) - 2 + k) % nA + nA) % nA;
        for (int a = 0; a < 6; ++a) {
          const int cu = bu + a;
          if (cu < c0 || cu >= c1) continue;
          for (int b = 0; b < 6; ++b) {
            const int cv = bv + b;
            if (cv < 0 || cv >= nv) continue;
            const double g = wu[a] * wv[b];
            float* cell = &alat[(std::size_t(cu) * std::size_t(nv) + std::size_t(cv)) * nA_sz];
            for (int k = 0; k < 6; ++k) cell[an[k]] += float(g * wa[k]);
          }
        }
      }
    });
    // Angle convolution back to the A bin centres: the wrapped, normalised angle Gaussian at
    // offsets m / r bins (m within 5.26 r sigmaPhi), times 1/(2N).
    const double spR = sigmaPhi_ * pi / A;
    const int M = std::min(int(std::ceil(5.26 * sigmaPhi_ * r)), (nA - 1) / 2);
    std::vector<float> K(std::size_t(2 * M + 1));
    for (int m = -M; m <= M; ++m) K[std::size_t(m + M)] = float(scale * periodicGauss(double(m) / r * pi / A, spR));
    const bool wrapAll = 2 * M + 1 >= nA;  // kernel wider than the period: use every node once
    std::vector<float> Kfull;
    if (wrapAll) {
      Kfull.resize(nA_sz);
      for (int m = 0; m < nA; ++m) Kfull[std::size_t(m)] = float(scale * periodicGauss(double(m) / r * pi / A, spR));
    }
    LargeVector<float> lat(std::size_t(nu) * std::size_t(nv) * A_sz, 0.0f);
    parallel_for(0, nu, [&](int cu) {
      for (int cv = 0; cv < nv; ++cv) {
        const float* in = &alat[(std::size_t(cu) * std::size_t(nv) + std::size_t(cv)) * nA_sz];
        bool any = false;
        for (int n = 0; n < nA && !any; ++n) any = in[n] != 0.0f;
        if (!any) continue;
        float* out = &lat[(std::size_t(cu) * std::size_t(nv) + std::size_t(cv)) * A_sz];
        for (int l = 0; l < A; ++l) {
          const int c = r * l;
          float acc = 0;
          if (wrapAll) {
            for (int n = 0; n < nA; ++n) acc += in[n] * Kfull[std::size_t(((c - n) % nA + nA) % nA)];
          } else {
            for (int m = -M; m <= M; ++m) {
              int n = c - m;
              if (n < 0) n += nA;
              else if (n >= nA) n -= nA;
              acc += in[n] * K[std::size_t(m + M)];
            }
          }
          out[l] = acc;
        }
      }
    });
    alat.clear();
    alat.shrink_to_fit();
    reportProgress(progress, "Parzen map: convolve v", 1, 4);

    // Sampled (normalised) Gaussian at node offsets.
    std::vector<float> g(std::size_t(R) + 1);
    for (int k = 0; k <= R; ++k) g[std::size_t(k)] = float(gauss(double(k) * h, sigmaS_));
    // Convolve along v: output nodes cv in [-2, cvMax] i.e. indices [R, R + ncv).
    const int ncv = cvMax + 3, ncu = cuMax + 3;
    LargeVector<float> tv(std::size_t(nu) * std::size_t(ncv) * A_sz, 0.0f);
    parallel_for(0, nu, [&](int cu) {
      const float* in = &lat[std::size_t(cu) * std::size_t(nv) * A_sz];
      float* out = &tv[std::size_t(cu) * std::size_t(ncv) * A_sz];
      for (int o = 0; o < ncv; ++o) {
        const int c = o + R;  // centre index in the splat lattice
        float* dst = out + std::size_t(o) * A_sz;
        const float* ctr = in + std::size_t(c) * A_sz;
        for (int l = 0; l < A; ++l) dst[l] = g[0] * ctr[l];
        for (int k = 1; k <= R; ++k) {
          const float* p = in + std::size_t(c - k) * A_sz;
          const float* q = in + std::size_t(c + k) * A_sz;
          const float gk = g[std::size_t(k)];
          MORPHAGE_PARZEN_SIMD
          for (int l = 0; l < A; ++l) dst[l] += gk * (p[l] + q[l]);
        }
      }
    });
    lat.clear();
    lat.shrink_to_fit();
    reportProgress(progress, "Parzen map: convolve u", 2, 4);
    // Convolve along u: output nodes cu in [-2, cuMax].
    const std::size_t rowLen = std::size_t(ncv) * A_sz;
    LargeVector<float> tc(std::size_t(ncu) * rowLen, 0.0f);
    parallel_for(0, ncu, [&](int o) {
      const int c = o + R;
      float* dst = &tc[std::size_t(o) * rowLen];
      const float* ctr = &tv[std::size_t(c) * rowLen];
      for (std::size_t q = 0; q < rowLen; ++q) dst[q] = g[0] * ctr[q];
      for (int k = 1; k <= R; ++k) {
        const float* p = &tv[std::size_t(c - k) * rowLen];
        const float* r = &tv[std::size_t(c + k) * rowLen];
        const float gk = g[std::size_t(k)];
        MORPHAGE_PARZEN_SIMD
        for (std::size_t q = 0; q < rowLen; ++q) dst[q] += gk * (p[q] + r[q]);
      }
    });
    tv.clear();
    tv.shrink_to_fit();
    reportProgress(progress, "Parzen map: interpolate", 3, 4);

    // Back to pixel centres. Node index o corresponds to c = o - 2; pixel i = h c + r.
    if (h == 1) {
      parallel_for(0, W_, [&](int i) {
        for (int j = 0; j < H_; ++j) {
          const float* src = &tc[(std::size_t(i + 2) * std::size_t(ncv) + std::size_t(j + 2)) * A_sz];
          Scalar* dst = &data_[index(i, j, 0)];
          for (int l = 0; l < A; ++l) dst[l] = Scalar(std::max(0.0f, src[l]));
        }
      });
    } else {
      std::vector<std::array<float, 6>> wr(static_cast<std::size_t>(h));
      for (int r = 0; r < h; ++r) {
        double w[6];
        lagrange6(double(r) / h, w);
        for (int k = 0; k < 6; ++k) wr[std::size_t(r)][std::size_t(k)] = float(w[k]);
      }
      // Along v first: tmp[o_u][j][l], then along u into the output.
      LargeVector<float> tj(std::size_t(ncu) * std::size_t(H_) * A_sz, 0.0f);
      parallel_for(0, ncu, [&](int ou2) {
        for (int j = 0; j < H_; ++j) {
          const int c = j / h, r = j % h;  // nodes c-2..c+3 are indices c..c+5
          float* dst = &tj[(std::size_t(ou2) * std::size_t(H_) + std::size_t(j)) * A_sz];
          for (int l = 0; l < A; ++l) dst[l] = 0.0f;
          for (int k = 0; k < 6; ++k) {
            const float wk = wr[std::size_t(r)][std::size_t(k)];
            const float* src = &tc[(std::size_t(ou2) * std::size_t(ncv) + std::size_t(c + k)) * A_sz];
            MORPHAGE_PARZEN_SIMD
            for (int l = 0; l < A; ++l) dst[l] += wk * src[l];
          }
        }
      });
      const std::size_t row = std::size_t(H_) * A_sz;
      parallel_for(0, W_, [&](int i) {
        const int c = i / h, r = i % h;
        std::vector<float> acc(row, 0.0f);
        for (int k = 0; k < 6; ++k) {
          const float wk = wr[std::size_t(r)][std::size_t(k)];
          const float* src = &tj[std::size_t(c + k) * row];
          MORPHAGE_PARZEN_SIMD
          for (std::size_t q = 0; q < row; ++q) acc[q] += wk * src[q];
        }
        Scalar* dst = &data_[index(i, 0, 0)];
        for (std::size_t q = 0; q < row; ++q) dst[q] = Scalar(std::max(0.0f, acc[q]));
      });
    }
    reportProgress(progress, "Parzen map", 4, 4);
  }

  int W_ = 0, H_ = 0, A_ = 0;
  double sigmaS_ = 10, sigmaPhi_ = 2;
  int h_ = 1;
  LargeVector<Scalar> data_;
};

}  // namespace morphage
