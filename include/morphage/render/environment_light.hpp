/// \file environment_light.hpp
/// Image-based lighting from an equirectangular radiance map (thesis 5.7: "rendering with
/// environ maps"): diffuse by nine-coefficient spherical-harmonics irradiance (Ramamoorthi and
/// Hanrahan 2001), specular from roughness-prefiltered levels.
///
/// Map convention (issue 15): W x H x 3 linear radiance, +y at the top row, column u in [0, 1)
/// at azimuth phi = 2 pi u - pi measured from -z towards +x. Texel (i, j) has its centre at
/// u = (i + 0.5) / W and polar angle theta = pi (j + 0.5) / H from +y, direction
/// (sin theta sin phi, cos theta, -sin theta cos phi); its solid angle is
/// (2 pi / W) (cos theta_j - cos theta_{j+1}) exactly, so a constant map integrates to 4 pi L.
///
/// Diffuse: irradiance(n) = sum_lm A_l L_lm Y_lm(n) approximates integral L(w) max(0, n.w) dw
/// (a constant L gives pi L exactly); the renderer adds albedo * irradiance(n).
/// Specular: level k holds the map convolved with the normalised Blinn-Phong-like lobe
/// max(0, r.w)^s_k, s_k = 2 / m_k^2 - 2 for roughness m_k in `roughnessLevels()`; the renderer
/// adds ks * F_schlick(n.v) * specular(r, m) with r the mirror direction (an approximation of
/// the integrated BRDF, documented in docs/render.md). The environment casts no shadows.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/image/image.hpp"
#include "morphage/render/brdf.hpp"

namespace morphage {

/// Spherical-harmonics irradiance and prefiltered specular levels of one environment map.
class EnvironmentLight {
public:
  using SHCoefficients = std::array<Eigen::Vector3d, 9>;

  EnvironmentLight() = default;

  /// From a W x H x 3 float radiance map (W >= 2, H >= 1, finite, >= 0); `scale` multiplies it.
  explicit EnvironmentLight(const ImageView<const float>& map, double scale = 1.0) {
    if (map.empty() || map.channels() != 3)
      throw InvalidArgument("EnvironmentLight: need a W x H x 3 radiance map, got " + std::to_string(map.width()) + "x" +
                            std::to_string(map.height()) + "x" + std::to_string(map.channels()));
    if (map.width() < 2) throw InvalidArgument("EnvironmentLight: the map must be at least 2 texels wide");
    if (!(scale >= 0 && std::isfinite(scale))) throw InvalidArgument("EnvironmentLight: scale must be finite and >= 0");
    W_ = int(map.width());
    H_ = int(map.height());
    L_.resize(std::size_t(W_) * std::size_t(H_));
    for (int j = 0; j < H_; ++j)
      for (int i = 0; i < W_; ++i) {
        Eigen::Vector3f c(map(std::size_t(i), std::size_t(j), 0), map(std::size_t(i), std::size_t(j), 1),
                          map(std::size_t(i), std::size_t(j), 2));
        if (!c.allFinite() || (c.array() < 0).any())
          throw InvalidArgument("EnvironmentLight: texel (" + std::to_string(i) + ", " + std::to_string(j) +
                                ") is negative or not finite");
        L_[std::size_t(j) * std::size_t(W_) + std::size_t(i)] = c * float(scale);
      }
    projectSH();
    prefilter();
  }

  /// A constant environment of radiance L (all directions).
  static EnvironmentLight constant(const Eigen::Vector3f& L) {
    Image<float> m(8, 4, 3);
    for (std::size_t j = 0; j < 4; ++j)
      for (std::size_t i = 0; i < 8; ++i)
        for (std::size_t c = 0; c < 3; ++c) m(i, j, c) = L(Eigen::Index(c));
    return EnvironmentLight(m.view());
  }

  bool empty() const noexcept { return L_.empty(); }
  int width() const noexcept { return W_; }
  int height() const noexcept { return H_; }

  /// Direction of texel-space coordinates (u, t), t = theta / pi in [0, 1] from the top.
  static Eigen::Vector3d direction(double u, double t) {
    const double phi = 2.0 * kPi * u - kPi, th = kPi * t;
    return {std::sin(th) * std::sin(phi), std::cos(th), -std::sin(th) * std::cos(phi)};
  }
  /// Solid angle of a texel in row j of a W x H map.
  static double texelSolidAngle(int j, int W, int H) {
    return 2.0 * kPi / W * (std::cos(kPi * j / H) - std::cos(kPi * (j + 1) / H));
  }
  /// Stored radiance of texel (i, j).
  const Eigen::Vector3f& texel(int i, int j) const { return L_[std::size_t(j) * std::size_t(W_) + std::size_t(i)]; }

  /// Radiance towards unit direction d (bilinear, wrapping in azimuth).
  Eigen::Vector3f radiance(const Eigen::Vector3f& d) const { return lookup(L_, W_, H_, d); }

  /// The nine SH coefficients L_lm (order: 00, 1-1, 10, 11, 2-2, 2-1, 20, 21, 22).
  const SHCoefficients& shCoefficients() const noexcept { return sh_; }

  /// The real SH basis at unit direction n, same order.
  static std::array<double, 9> shBasis(const Eigen::Vector3d& n) {
    const double x = n.x(), y = n.y(), z = n.z();
    const double c0 = 0.5 * std::sqrt(1.0 / kPi), c1 = std::sqrt(3.0 / (4.0 * kPi)), c2 = 0.5 * std::sqrt(15.0 / kPi),
                 c3 = 0.25 * std::sqrt(5.0 / kPi), c4 = 0.25 * std::sqrt(15.0 / kPi);
    return {c0, c1 * y, c1 * z, c1 * x, c2 * x * y, c2 * y * z, c3 * (3 * z * z - 1), c2 * x * z, c4 * (x * x - y * y)};
  }

  /// Irradiance integral L(w) max(0, n.w) dw by the SH approximation, unit n.
  Eigen::Vector3f irradiance(const Eigen::Vector3f& n) const {
    if (L_.empty()) return Eigen::Vector3f::Zero();
    const auto Y = shBasis(n.cast<double>());
    const double A[9] = {kPi, 2 * kPi / 3, 2 * kPi / 3, 2 * kPi / 3, kPi / 4, kPi / 4, kPi / 4, kPi / 4, kPi / 4};
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    for (int k = 0; k < 9; ++k) e += A[k] * Y[std::size_t(k)] * sh_[std::size_t(k)];
    return e.cwiseMax(0.0).cast<float>();
  }

  /// The same integral by brute-force summation over the map's texels (reference; O(W H)).
  Eigen::Vector3d irradianceBruteForce(const Eigen::Vector3d& n) const {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    for (int j = 0; j < H_; ++j) {
      const double dw = texelSolidAngle(j, W_, H_);
      for (int i = 0; i < W_; ++i) {
        const double c = n.dot(direction((i + 0.5) / W_, (j + 0.5) / H_));
        if (c > 0) e += c * dw * texel(i, j).cast<double>();
      }
    }
    return e;
  }

  /// Roughness m of each prefiltered level (increasing); below the first, the map itself.
  const std::vector<float>& roughnessLevels() const noexcept { return levelM_; }

  /// Prefiltered radiance around mirror direction r for roughness m (interpolated between levels).
  Eigen::Vector3f specular(const Eigen::Vector3f& r, float m) const {
    if (L_.empty()) return Eigen::Vector3f::Zero();
    if (m <= levelM_.front()) {
      const float t = m / levelM_.front();
      return (1 - t) * radiance(r) + t * lookup(levels_[0], levelW_[0], levelH_[0], r);
    }
    for (std::size_t k = 0; k + 1 < levelM_.size(); ++k)
      if (m <= levelM_[k + 1]) {
        const float t = (m - levelM_[k]) / (levelM_[k + 1] - levelM_[k]);
        return (1 - t) * lookup(levels_[k], levelW_[k], levelH_[k], r) +
               t * lookup(levels_[k + 1], levelW_[k + 1], levelH_[k + 1], r);
      }
    const std::size_t k = levelM_.size() - 1;
    return lookup(levels_[k], levelW_[k], levelH_[k], r);
  }

private:
  static Eigen::Vector3f lookup(const std::vector<Eigen::Vector3f>& L, int W, int H, const Eigen::Vector3f& d) {
    const float y = std::min(1.0f, std::max(-1.0f, d.y()));
    const float th = std::acos(y);
    const float phi = std::atan2(d.x(), -d.z());  // 0 at -z, pi/2 at +x
    float u = (phi + float(kPi)) / float(2 * kPi);
    const float fx = u * W - 0.5f, fy = th / float(kPi) * H - 0.5f;
    const float x0f = std::floor(fx), y0f = std::floor(fy);
    const float ax = fx - x0f, ay = fy - y0f;
    const auto wrap = [W](int i) { return ((i % W) + W) % W; };
    const auto clampy = [H](int j) { return std::min(std::max(j, 0), H - 1); };
    const int x0 = wrap(int(x0f)), x1 = wrap(int(x0f) + 1), y0 = clampy(int(y0f)), y1 = clampy(int(y0f) + 1);
    const auto at = [&](int i, int j) -> const Eigen::Vector3f& { return L[std::size_t(j) * std::size_t(W) + std::size_t(i)]; };
    return (1 - ax) * (1 - ay) * at(x0, y0) + ax * (1 - ay) * at(x1, y0) + (1 - ax) * ay * at(x0, y1) +
           ax * ay * at(x1, y1);
  }

  /// Exact integrals of the nine basis functions over every texel (radiance constant per
  /// texel): closed forms in mu = cos(theta) and phi, so a constant map projects exactly.
  void projectSH() {
    for (auto& c : sh_) c.setZero();
    const double c0 = 0.5 * std::sqrt(1.0 / kPi), c1 = std::sqrt(3.0 / (4.0 * kPi)), c2 = 0.5 * std::sqrt(15.0 / kPi),
                 c3 = 0.25 * std::sqrt(5.0 / kPi), c4 = 0.25 * std::sqrt(15.0 / kPi);
    const auto S = [](double m) { return 0.5 * (m * std::sqrt(std::max(0.0, 1 - m * m)) + std::asin(m)); };
    const auto T = [](double m) { return -std::pow(std::max(0.0, 1 - m * m), 1.5) / 3.0; };
    for (int j = 0; j < H_; ++j) {
      const double m0 = std::cos(kPi * j / H_), m1 = std::cos(kPi * (j + 1) / H_);
      const double I0 = m0 - m1, I1 = 0.5 * (m0 * m0 - m1 * m1), I2 = (m0 * m0 * m0 - m1 * m1 * m1) / 3.0;
      const double Is = S(m0) - S(m1), Ims = T(m0) - T(m1), Is2 = I0 - I2;
      for (int i = 0; i < W_; ++i) {
        const double a = 2.0 * kPi * i / W_ - kPi, b = 2.0 * kPi * (i + 1) / W_ - kPi, P1 = b - a;
        const double Ps = std::cos(a) - std::cos(b), Pc = std::sin(b) - std::sin(a);
        const double d2 = (std::sin(2 * b) - std::sin(2 * a)) / 4.0;
        const double Pcc = P1 / 2 + d2, Pss = P1 / 2 - d2;
        const double Psc = 0.5 * (std::sin(b) * std::sin(b) - std::sin(a) * std::sin(a));
        const double Y[9] = {c0 * I0 * P1,       c1 * I1 * P1, -c1 * Is * Pc, c1 * Is * Ps,
                             c2 * Ims * Ps,      -c2 * Ims * Pc, c3 * (3 * Is2 * Pcc - I0 * P1),
                             -c2 * Is2 * Psc,    c4 * (Is2 * Pss - I2 * P1)};
        const Eigen::Vector3d Lc = texel(i, j).cast<double>();
        for (int k = 0; k < 9; ++k) sh_[std::size_t(k)] += Y[k] * Lc;
      }
    }
  }

  /// Area-weighted box reduction of the map to w x h (w divides nothing in particular: each
  /// source texel goes to the target texel containing its centre).
  std::vector<Eigen::Vector3f> reduced(int w, int h) const {
    std::vector<Eigen::Vector3d> acc(std::size_t(w) * std::size_t(h), Eigen::Vector3d::Zero());
    std::vector<double> wsum(acc.size(), 0.0);
    for (int j = 0; j < H_; ++j) {
      const double dw = texelSolidAngle(j, W_, H_);
      const int tj = std::min(h - 1, int((j + 0.5) / H_ * h));
      for (int i = 0; i < W_; ++i) {
        const int ti = std::min(w - 1, int((i + 0.5) / W_ * w));
        acc[std::size_t(tj) * std::size_t(w) + std::size_t(ti)] += dw * texel(i, j).cast<double>();
        wsum[std::size_t(tj) * std::size_t(w) + std::size_t(ti)] += dw;
      }
    }
    std::vector<Eigen::Vector3f> out(acc.size(), Eigen::Vector3f::Zero());
    for (std::size_t k = 0; k < acc.size(); ++k)
      if (wsum[k] > 0) out[k] = (acc[k] / wsum[k]).cast<float>();
    return out;
  }

  void prefilter() {
    levelM_ = {0.1f, 0.2f, 0.35f, 0.5f, 0.75f, 1.0f};
    const int sw = std::min(W_, 128), sh = std::max(1, std::min(H_, 64));
    const std::vector<Eigen::Vector3f> src = reduced(sw, sh);
    std::vector<Eigen::Vector3d> sdir(src.size());
    std::vector<double> sdw(src.size());
    for (int j = 0; j < sh; ++j)
      for (int i = 0; i < sw; ++i) {
        sdir[std::size_t(j) * std::size_t(sw) + std::size_t(i)] = direction((i + 0.5) / sw, (j + 0.5) / sh);
        sdw[std::size_t(j) * std::size_t(sw) + std::size_t(i)] = texelSolidAngle(j, sw, sh);
      }
    levels_.clear();
    levelW_.clear();
    levelH_.clear();
    for (float m : levelM_) {
      const double s = phongExponentOfRoughness(m);
      const int w = m < 0.3f ? 64 : 32, h = w / 2;
      std::vector<Eigen::Vector3f> out(std::size_t(w) * std::size_t(h));
      parallel_for(0, h, [&](int j) {
        for (int i = 0; i < w; ++i) {
          const Eigen::Vector3d r = direction((i + 0.5) / w, (j + 0.5) / h);
          Eigen::Vector3d acc = Eigen::Vector3d::Zero();
          double ws = 0;
          for (std::size_t k = 0; k < src.size(); ++k) {
            const double c = r.dot(sdir[k]);
            if (c <= 0) continue;
            const double wt = std::exp(s * std::log(c)) * sdw[k];
            acc += wt * src[k].cast<double>();
            ws += wt;
          }
          out[std::size_t(j) * std::size_t(w) + std::size_t(i)] =
              ws > 0 ? Eigen::Vector3f((acc / ws).cast<float>()) : Eigen::Vector3f::Zero();
        }
      });
      levels_.push_back(std::move(out));
      levelW_.push_back(w);
      levelH_.push_back(h);
    }
  }

  int W_ = 0, H_ = 0;
  std::vector<Eigen::Vector3f> L_;
  SHCoefficients sh_{};
  std::vector<float> levelM_;
  std::vector<std::vector<Eigen::Vector3f>> levels_;
  std::vector<int> levelW_, levelH_;
};

}  // namespace morphage
