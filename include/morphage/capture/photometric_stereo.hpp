/// \file photometric_stereo.hpp
/// `PhotometricStereo<Image>`: per-colour-channel normal maps and albedo from texture-space
/// radiance maps taken under three or more point (or distant) lights, thesis 2.7.1-2.7.4:
///
/// 1. **Specularity reduction** (2.7.1): per light j and texel i, the minimum over the cameras
///    that see the texel, p_ij = min_c p_ijc, with smooth border weights: a camera's weight is
///    the offset negative Gaussian 1 - exp(-d^2 / 2 s^2) of the texel's distance d to the
///    border of the camera's visibility (s = `borderSigma`), divided by the largest weight at
///    the texel, and camera c contributes w_c p_ijc + (1 - w_c) max_c' p_ijc' to the minimum,
///    so the result is continuous where a camera's view ends.
/// 2. **Normal estimation** (2.13-2.14): for every colour channel l, I_j a_il <l_ij, n_il> = p_ijl
///    with l_ij the unit vector from the texel's 3D point towards light j (scaled by the light's
///    intensity I_j); three lights are solved exactly, more in the least-squares sense, and
///    only the direction of the solution is kept.
/// 3. **Low-pass correction** (2.15): per light-set area (the texels lit by the same set of
///    lights), N_comb = N_sharp + G*(N_vertex - N_sharp), with G* the Gaussian (sigma
///    `lowpassSigma`) normalised convolution inside the area, then renormalised; texels lit by
///    fewer than three lights take the vertex normal. Skipped without a vertex-normal map.
/// 4. **Albedo** (2.7.4): a_il = sum_j s_ij p_ijl / sum_j s_ij^2 with s_ij = I_j <l_ij, n_il> > 0
///    over the lights that reach the texel (squared-Lambert weights), then grown into texels
///    where it is undefined by averaging the defined 8-neighbours, `albedoGrowIterations` times.
///
/// Texture-space maps store row 0 at v = 1 (the library's texture convention); the maps only
/// have to agree with each other and with the geometry map here.
#pragma once

#include <Eigen/Core>
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/image/distance_transform.hpp"
#include "morphage/image/gaussian_blur.hpp"
#include "morphage/image/image.hpp"
#include "morphage/traits/image_traits.hpp"

namespace morphage {

/// A calibrated light: a point light at `position`, or a distant light whose unit `direction`
/// points from the surface towards the light. `intensity` scales its radiance.
struct PhotometricLight {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  bool directional = false;
  double intensity = 1.0;

  static PhotometricLight point(const Eigen::Vector3d& p, double intensity = 1.0) {
    PhotometricLight l;
    l.position = p, l.intensity = intensity;
    return l;
  }
  static PhotometricLight distant(const Eigen::Vector3d& towardsLight, double intensity = 1.0) {
    PhotometricLight l;
    l.direction = towardsLight, l.directional = true, l.intensity = intensity;
    return l;
  }
};

struct PhotometricStereoOptions {
  /// Without a shadow map for a light, a texel counts as unlit by it where the mean over the
  /// channels of its specularity-reduced radiance is at or below this (in fractions of full
  /// scale for 8/16-bit maps, in the maps' own units for float maps). A light that leaves any
  /// channel at zero (clamped: that channel's attached shadow) is never used at the texel.
  double shadowThreshold = 0.02;
  /// Sigma (texels) of the border weights of the specularity reduction (2.7.1).
  double borderSigma = 4.0;
  /// Sigma (texels) of the low-pass correction (2.15); 0 skips the correction.
  double lowpassSigma = 16.0;
  /// How the per-area Gaussian is evaluated (CoarseGrid: cost independent of sigma).
  BlurMethod lowpassMethod = BlurMethod::CoarseGrid;
  /// Passes of albedo growth into undefined texels (2.7.4).
  int albedoGrowIterations = 8;
  /// Minimum number of lights for a normal (3 = the thesis).
  int minLights = 3;
};

/// The maps PhotometricStereo produces; all W x H like the inputs (row 0 at v = 1).
struct PhotometricStereoResult {
  std::size_t channels = 0;              ///< C, the radiance maps' channels
  Image<float> normals;                  ///< W x H x 3C: channel l's unit normal at (3l, 3l+1, 3l+2); 0 where undefined
  Image<float> rawNormals;               ///< W x H x 3C: the normals before the low-pass correction (N_sharp)
  Image<float> albedo;                   ///< W x H x C (0 where undefined even after growth)
  Image<std::uint8_t> lightsUsed;        ///< W x H: number of lights that reach the texel and were used
  Image<std::uint32_t> lightSet;         ///< W x H: bit j set when light j was used
  std::size_t normalTexels = 0;          ///< texels with a photometric normal (>= minLights lights)
  std::size_t vertexNormalTexels = 0;    ///< texels that took the vertex normal
  std::size_t albedoGrownTexels = 0;     ///< texels whose albedo came from growth
  std::size_t areas = 0;                 ///< light-set areas corrected separately
};

namespace detail {
template <class P>
constexpr double psValueScale() {
  if constexpr (std::is_same<P, std::uint8_t>::value) return 1.0 / 255.0;
  else if constexpr (std::is_same<P, std::uint16_t>::value) return 1.0 / 65535.0;
  else return 1.0;
}
/// Central-difference normal of a geometry map (eq. 5.16), u along x, v up (row 0 at v = 1);
/// one-sided at borders and next to texels outside the mask. Zero when undefined.
inline Eigen::Vector3d psGeometryNormal(const Image<double>& P, const Image<std::uint8_t>& mask, std::size_t x, std::size_t y) {
  const std::size_t W = P.width(), H = P.height();
  auto at = [&](std::size_t xx, std::size_t yy) { return Eigen::Vector3d(P(xx, yy, 0), P(xx, yy, 1), P(xx, yy, 2)); };
  auto ok = [&](long long xx, long long yy) {
    return xx >= 0 && yy >= 0 && xx < (long long)W && yy < (long long)H && mask(std::size_t(xx), std::size_t(yy));
  };
  const long long X = (long long)x, Y = (long long)y;
  const long long xa = ok(X - 1, Y) ? X - 1 : X, xb = ok(X + 1, Y) ? X + 1 : X;
  const long long ya = ok(X, Y - 1) ? Y - 1 : Y, yb = ok(X, Y + 1) ? Y + 1 : Y;
  if (xa == xb || ya == yb) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d du = at(std::size_t(xb), y) - at(std::size_t(xa), y);
  const Eigen::Vector3d dv = at(x, std::size_t(ya)) - at(x, std::size_t(yb));  // v grows upwards
  const Eigen::Vector3d n = du.cross(dv);
  const double len = n.norm();
  return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}
}  // namespace detail

/// Photometric stereo in texture space (thesis 2.7). `Img` is any image type with
/// image_traits (the radiance maps: 8/16-bit or floating point, C channels). The class keeps
/// views of the radiance maps it is given: they must outlive compute().
///
///     PhotometricStereo<Image<float>> ps;
///     ps.setGeometryMap(positions.view(), mask.view());        // W x H x 3, W x H
///     ps.setVertexNormals(vertexNormals.view());               // optional: low-pass correction
///     auto j = ps.addLight(PhotometricLight::point({0, 1, 2}));
///     ps.addRadianceMap(j, camera0, map00);  ps.addRadianceMap(j, camera1, map01);
///     ...  (>= 3 lights)
///     PhotometricStereoResult r = ps.compute();
template <class Img>
class PhotometricStereo {
public:
  using pixel = typename image_traits<Img>::pixel;

  explicit PhotometricStereo(PhotometricStereoOptions options = {}) : opt_(options) { check_image<Img>(); }

  const PhotometricStereoOptions& options() const noexcept { return opt_; }
  PhotometricStereoOptions& options() noexcept { return opt_; }

  /// The geometry map: W x H x 3 texel positions (float or double) and an optional W x H
  /// coverage mask (nonzero = on the surface; empty = every texel). Positions must be finite
  /// where the mask is set.
  template <class S, class M = std::uint8_t>
  void setGeometryMap(ImageView<S> positions, ImageView<const M> mask = {}) {
    require(positions.channels() == 3, "PhotometricStereo::setGeometryMap: positions need 3 channels, got " +
                                           std::to_string(positions.channels()));
    W_ = positions.width(), H_ = positions.height();
    require(W_ > 0 && H_ > 0, "PhotometricStereo::setGeometryMap: empty geometry map");
    if (!mask.empty() && (mask.width() != W_ || mask.height() != H_ || mask.channels() != 1))
      throw InvalidArgument("PhotometricStereo::setGeometryMap: mask is " + std::to_string(mask.width()) + "x" +
                            std::to_string(mask.height()) + "x" + std::to_string(mask.channels()) + ", expected " +
                            std::to_string(W_) + "x" + std::to_string(H_) + "x1");
    P_ = Image<double>(W_, H_, 3);
    mask_ = Image<std::uint8_t>(W_, H_, 1, 1);
    for (std::size_t y = 0; y < H_; ++y)
      for (std::size_t x = 0; x < W_; ++x) {
        if (!mask.empty()) mask_(x, y) = mask(x, y) != M(0) ? 1 : 0;
        for (std::size_t c = 0; c < 3; ++c) {
          const double v = double(positions(x, y, c));
          if (mask_(x, y) && !std::isfinite(v))
            throw InvalidArgument("PhotometricStereo::setGeometryMap: non-finite position at texel (" + std::to_string(x) + ", " +
                                  std::to_string(y) + ") inside the mask");
          P_(x, y, c) = mask_(x, y) ? v : 0.0;
        }
      }
  }

  /// The interpolated vertex normals rendered into texture space (W x H x 3, need not be unit):
  /// the low-frequency reference of the low-pass correction (2.15) and the normals used where
  /// fewer than three lights reach.
  template <class S>
  void setVertexNormals(ImageView<S> normals) {
    requireGeometry("setVertexNormals");
    if (normals.width() != W_ || normals.height() != H_ || normals.channels() != 3)
      throw InvalidArgument("PhotometricStereo::setVertexNormals: normals are " + std::to_string(normals.width()) + "x" +
                            std::to_string(normals.height()) + "x" + std::to_string(normals.channels()) + ", expected " +
                            std::to_string(W_) + "x" + std::to_string(H_) + "x3");
    Nv_ = Image<float>(W_, H_, 3, 0.f);
    for (std::size_t y = 0; y < H_; ++y)
      for (std::size_t x = 0; x < W_; ++x) {
        if (!mask_(x, y)) continue;
        Eigen::Vector3d n(double(normals(x, y, 0)), double(normals(x, y, 1)), double(normals(x, y, 2)));
        const double len = n.norm();
        if (!std::isfinite(len) || len == 0)
          throw InvalidArgument("PhotometricStereo::setVertexNormals: zero or non-finite normal at texel (" + std::to_string(x) +
                                ", " + std::to_string(y) + ") inside the mask");
        for (int c = 0; c < 3; ++c) Nv_(x, y, std::size_t(c)) = float(n[c] / len);
      }
  }

  /// Adds a light; returns its index j.
  std::size_t addLight(const PhotometricLight& light) {
    require(light.intensity > 0 && std::isfinite(light.intensity), "PhotometricStereo::addLight: light " +
                                                                        std::to_string(lights_.size()) + " intensity must be positive, got " +
                                                                        std::to_string(light.intensity));
    requireFinite(light.directional ? light.direction : light.position, "PhotometricStereo::addLight: light " + std::to_string(lights_.size()));
    if (light.directional)
      require(light.direction.norm() > 0, "PhotometricStereo::addLight: light " + std::to_string(lights_.size()) + " has a zero direction");
    require(lights_.size() < 32, "PhotometricStereo::addLight: at most 32 lights");
    lights_.push_back(light);
    maps_.emplace_back();
    shadow_.emplace_back();
    return lights_.size() - 1;
  }
  std::size_t lights() const noexcept { return lights_.size(); }

  /// The texture-space radiance map of light j seen by camera `camera` (any id; the same id
  /// for the same camera under every light). Kept by reference.
  void addRadianceMap(std::size_t light, std::size_t camera, const Img& map) {
    require(light < lights_.size(), "PhotometricStereo::addRadianceMap: light " + std::to_string(light) + " was not added (" +
                                        std::to_string(lights_.size()) + " lights)");
    maps_[light].push_back({camera, makeView(map)});
  }
  void addRadianceMap(std::size_t, std::size_t, Img&&) = delete;  ///< a temporary would dangle

  /// Where camera `camera` sees the surface (W x H, nonzero = seen). Without one, a camera sees
  /// every texel of the mask where its maps are finite.
  template <class M>
  void setCameraVisibility(std::size_t camera, ImageView<const M> seen) {
    requireGeometry("setCameraVisibility");
    requireSize(seen, 1, "setCameraVisibility: camera " + std::to_string(camera));
    Image<std::uint8_t> v(W_, H_, 1, 0);
    for (std::size_t y = 0; y < H_; ++y)
      for (std::size_t x = 0; x < W_; ++x) v(x, y) = seen(x, y) != M(0) ? 1 : 0;
    visibility_[camera] = std::move(v);
  }

  /// Which texels light j reaches (shadow rays; nonzero = lit). Without one, the radiance
  /// threshold of the options decides.
  template <class M>
  void setShadowMap(std::size_t light, ImageView<const M> lit) {
    requireGeometry("setShadowMap");
    require(light < lights_.size(), "PhotometricStereo::setShadowMap: light " + std::to_string(light) + " was not added");
    requireSize(lit, 1, "setShadowMap: light " + std::to_string(light));
    Image<std::uint8_t> v(W_, H_, 1, 0);
    for (std::size_t y = 0; y < H_; ++y)
      for (std::size_t x = 0; x < W_; ++x) v(x, y) = lit(x, y) != M(0) ? 1 : 0;
    shadow_[light] = std::move(v);
  }

  /// Runs 2.7.1-2.7.4. Throws InvalidArgument for inconsistent inputs (sizes, channels,
  /// fewer than three lights, a light behind every texel) and Cancelled when `progress` asks.
  PhotometricStereoResult compute(const ProgressCallback& progress = {}) const {
    requireGeometry("compute");
    const std::size_t J = lights_.size();
    require(J >= 3, "PhotometricStereo::compute: need at least 3 lights, got " + std::to_string(J));
    require(opt_.minLights >= 3, "PhotometricStereo::compute: minLights must be >= 3, got " + std::to_string(opt_.minLights));
    require(opt_.borderSigma > 0 && opt_.lowpassSigma >= 0 && opt_.albedoGrowIterations >= 0,
            "PhotometricStereo::compute: borderSigma must be > 0, lowpassSigma and albedoGrowIterations >= 0");
    std::size_t C = 0;
    for (std::size_t j = 0; j < J; ++j) {
      require(!maps_[j].empty(), "PhotometricStereo::compute: light " + std::to_string(j) + " has no radiance map");
      for (std::size_t k = 0; k < maps_[j].size(); ++k) {
        const auto& m = maps_[j][k].view;
        const std::string who = "radiance map " + std::to_string(k) + " of light " + std::to_string(j);
        if (m.width() != W_ || m.height() != H_)
          throw InvalidArgument("PhotometricStereo::compute: " + who + " is " + std::to_string(m.width()) + "x" +
                                std::to_string(m.height()) + ", expected the geometry map's " + std::to_string(W_) + "x" +
                                std::to_string(H_));
        if (C == 0) C = m.channels();
        if (m.channels() != C)
          throw InvalidArgument("PhotometricStereo::compute: " + who + " has " + std::to_string(m.channels()) +
                                " channels, the first map has " + std::to_string(C));
      }
    }
    require(C <= 8, "PhotometricStereo::compute: at most 8 channels, got " + std::to_string(C));
    const double scale = detail::psValueScale<pixel>();
    requireLightsInFront();

    // border weights of the specularity reduction, per camera with a visibility map
    std::map<std::size_t, Image<float>> weight;
    for (const auto& kv : visibility_) {
      Image<std::uint8_t> unseen(W_, H_, 1, 0);
      for (std::size_t i = 0; i < W_ * H_; ++i) unseen.pixels()[i] = kv.second.pixels()[i] ? 0 : 1;
      const Image<double> d2 = squaredDistanceTransform(ImageView<const std::uint8_t>(unseen.view()));
      Image<float> w(W_, H_, 1);
      const double s2 = 2 * opt_.borderSigma * opt_.borderSigma;
      for (std::size_t i = 0; i < W_ * H_; ++i) w.pixels()[i] = float(1.0 - std::exp(-d2.pixels()[i] / s2));
      weight.emplace(kv.first, std::move(w));
    }
    Prepared pre;
    pre.vis.resize(J), pre.wt.resize(J);
    for (std::size_t j = 0; j < J; ++j)
      for (const MapRef& m : maps_[j]) {
        auto v = visibility_.find(m.camera);
        auto w = weight.find(m.camera);
        pre.vis[j].push_back(v == visibility_.end() ? nullptr : v->second.data());
        pre.wt[j].push_back(w == weight.end() ? nullptr : w->second.data());
      }
    reportProgress(progress, "photometric stereo: border weights", 1, 4);

    PhotometricStereoResult r;
    r.channels = C;
    r.rawNormals = Image<float>(W_, H_, 3 * C, 0.f);
    r.lightsUsed = Image<std::uint8_t>(W_, H_, 1, 0);
    r.lightSet = Image<std::uint32_t>(W_, H_, 1, 0);
    // pass 1: specularity-reduced radiance -> lit set -> normals
    const int minLights = opt_.minLights;
    parallel_for<std::size_t>(0, H_, [&](std::size_t y) {
      double g[32][8];
      Eigen::Vector3d l[32];
      const RowMaps rm = rowMaps(y, pre);
      for (std::size_t x = 0; x < W_; ++x) {
        if (!mask_(x, y)) continue;
        const std::uint32_t set = litSet(x, y, C, scale, rm, g, l);
        const int n = popcount(set);
        if (n < minLights) {
          r.lightSet(x, y) = set;
          r.lightsUsed(x, y) = std::uint8_t(n);
          continue;
        }
        Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
        for (std::size_t j = 0; j < J; ++j)
          if (set >> j & 1u) A.noalias() += l[j] * l[j].transpose();
        const double tr = A.trace();
        const double det = A.determinant();
        if (!(det > 1e-10 * tr * tr * tr)) {  // lights (nearly) coplanar with the texel: no unique normal
          r.lightSet(x, y) = set;
          r.lightsUsed(x, y) = std::uint8_t(n);
          continue;
        }
        const Eigen::Matrix3d Ai = A.inverse();
        bool ok = true;
        float out[24];
        for (std::size_t c = 0; c < C; ++c) {
          Eigen::Vector3d b = Eigen::Vector3d::Zero();
          for (std::size_t j = 0; j < J; ++j)
            if (set >> j & 1u) b += l[j] * g[j][c];
          const Eigen::Vector3d m = Ai * b;
          const double len = m.norm();
          if (!(len > 0) || !std::isfinite(len)) {
            ok = false;
            break;
          }
          for (int q = 0; q < 3; ++q) out[3 * c + std::size_t(q)] = float(m[q] / len);
        }
        r.lightSet(x, y) = set;
        r.lightsUsed(x, y) = std::uint8_t(n);
        if (!ok) continue;
        for (std::size_t q = 0; q < 3 * C; ++q) r.rawNormals(x, y, q) = out[q];
      }
    }, std::size_t(4));
    reportProgress(progress, "photometric stereo: normals", 2, 4);

    // low-pass correction per light-set area
    const bool haveVertex = !Nv_.empty();
    Image<std::int32_t> label(W_, H_, 1, -1);
    std::map<std::uint32_t, std::int32_t> ids;
    std::uint32_t lastSet = 0;
    std::int32_t lastId = -1;
    for (std::size_t y = 0; y < H_; ++y)
      for (std::size_t x = 0; x < W_; ++x) {
        if (!mask_(x, y) || r.lightsUsed(x, y) < minLights || r.rawNormals(x, y, 0) * r.rawNormals(x, y, 0) +
                                                                       r.rawNormals(x, y, 1) * r.rawNormals(x, y, 1) +
                                                                       r.rawNormals(x, y, 2) * r.rawNormals(x, y, 2) == 0.f)
          continue;
        const std::uint32_t set = r.lightSet(x, y);
        if (set != lastSet) {  // neighbouring texels mostly share their light set
          lastSet = set;
          lastId = ids.emplace(set, std::int32_t(ids.size())).first->second;
        }
        label(x, y) = lastId;
        ++r.normalTexels;
      }
    r.areas = ids.size();
    if (haveVertex && opt_.lowpassSigma > 0 && !ids.empty()) {
      // The difference to the vertex normals is blurred in the normals' own buffer, in place
      // (at 2048^2 x 3 channels each full-size float map is 150 MB of fresh memory).
      r.normals = Image<float>(W_, H_, 3 * C);
      parallel_for<std::size_t>(0, H_, [&](std::size_t y) {
        for (std::size_t x = 0; x < W_; ++x)
          if (label(x, y) >= 0)
            for (std::size_t c = 0; c < C; ++c)
              for (std::size_t q = 0; q < 3; ++q) r.normals(x, y, 3 * c + q) = Nv_(x, y, q) - r.rawNormals(x, y, 3 * c + q);
      }, std::size_t(16));
      gaussianBlurByLabelInPlace(r.normals.view(), ImageView<const std::int32_t>(label.view()), opt_.lowpassSigma,
                                 opt_.lowpassMethod);
      parallel_for<std::size_t>(0, H_, [&](std::size_t y) {
        for (std::size_t x = 0; x < W_; ++x) {
          if (label(x, y) < 0) {
            for (std::size_t q = 0; q < 3 * C; ++q) r.normals(x, y, q) = r.rawNormals(x, y, q);
            continue;
          }
          for (std::size_t c = 0; c < C; ++c) {
            float v[3];
            for (std::size_t q = 0; q < 3; ++q) v[q] = r.rawNormals(x, y, 3 * c + q) + r.normals(x, y, 3 * c + q);
            const float len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            for (std::size_t q = 0; q < 3; ++q) r.normals(x, y, 3 * c + q) = len > 0 ? v[q] / len : Nv_(x, y, q);
          }
        }
      }, std::size_t(8));
    } else {
      r.normals = r.rawNormals;
    }
    if (haveVertex)
      for (std::size_t y = 0; y < H_; ++y)
        for (std::size_t x = 0; x < W_; ++x)
          if (mask_(x, y) && label(x, y) < 0) {
            ++r.vertexNormalTexels;
            for (std::size_t c = 0; c < C; ++c)
              for (std::size_t q = 0; q < 3; ++q) r.normals(x, y, 3 * c + q) = Nv_(x, y, q);
          }
    reportProgress(progress, "photometric stereo: low-pass correction", 3, 4);

    // albedo with squared-Lambert weights, from the final normals
    r.albedo = Image<float>(W_, H_, C, 0.f);
    Image<std::uint8_t> defined(W_, H_, 1, 0);
    parallel_for<std::size_t>(0, H_, [&](std::size_t y) {
      double g[32][8];
      Eigen::Vector3d l[32];
      const RowMaps rm = rowMaps(y, pre);
      for (std::size_t x = 0; x < W_; ++x) {
        if (!mask_(x, y)) continue;
        const std::uint32_t set = r.lightSet(x, y) ? litSet(x, y, C, scale, rm, g, l) : 0u;
        if (!set) continue;
        bool all = true;
        for (std::size_t c = 0; c < C; ++c) {
          const Eigen::Vector3d nrm(r.normals(x, y, 3 * c), r.normals(x, y, 3 * c + 1), r.normals(x, y, 3 * c + 2));
          double num = 0, den = 0;
          for (std::size_t j = 0; j < J; ++j) {
            if (!(set >> j & 1u)) continue;
            const double s = l[j].dot(nrm);
            if (s <= 0) continue;
            num += s * g[j][c], den += s * s;
          }
          if (den > 0) r.albedo(x, y, c) = float(num / den);
          else all = false;
        }
        defined(x, y) = all ? 1 : 0;
      }
    }, std::size_t(4));
    // growth into undefined texels of the mask
    for (int it = 0; it < opt_.albedoGrowIterations; ++it) {
      std::vector<std::pair<std::size_t, std::size_t>> grown;
      for (std::size_t y = 0; y < H_; ++y)
        for (std::size_t x = 0; x < W_; ++x) {
          if (!mask_(x, y) || defined(x, y)) continue;
          float acc[8] = {0};
          int cnt = 0;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const long long xx = (long long)x + dx, yy = (long long)y + dy;
              if ((dx == 0 && dy == 0) || xx < 0 || yy < 0 || xx >= (long long)W_ || yy >= (long long)H_) continue;
              if (defined(std::size_t(xx), std::size_t(yy)) != 1) continue;
              ++cnt;
              for (std::size_t c = 0; c < C; ++c) acc[c] += r.albedo(std::size_t(xx), std::size_t(yy), c);
            }
          if (!cnt) continue;
          for (std::size_t c = 0; c < C; ++c) r.albedo(x, y, c) = acc[c] / float(cnt);
          grown.push_back({x, y});
        }
      if (grown.empty()) break;
      for (const auto& p : grown) defined(p.first, p.second) = 1;
      r.albedoGrownTexels += grown.size();
    }
    reportProgress(progress, "photometric stereo: albedo", 4, 4);
    return r;
  }

private:
  struct MapRef {
    std::size_t camera;
    ImageView<const pixel> view;
  };

  static int popcount(std::uint32_t v) {
    int n = 0;
    for (; v; v &= v - 1) ++n;
    return n;
  }

  void requireGeometry(const char* who) const {
    if (P_.empty()) throw InvalidArgument(std::string("PhotometricStereo::") + who + ": call setGeometryMap first");
  }
  template <class M>
  void requireSize(const ImageView<const M>& v, std::size_t channels, const std::string& who) const {
    if (v.width() != W_ || v.height() != H_ || v.channels() != channels)
      throw InvalidArgument("PhotometricStereo::" + who + " map is " + std::to_string(v.width()) + "x" + std::to_string(v.height()) + "x" +
                            std::to_string(v.channels()) + ", expected " + std::to_string(W_) + "x" + std::to_string(H_) + "x" +
                            std::to_string(channels));
  }

  /// Unit vector from the point P (3 values) towards light j, times the intensity; zero at the light.
  Eigen::Vector3d lightVectorAt(std::size_t j, const double* P) const {
    const PhotometricLight& L = lights_[j];
    const Eigen::Vector3d d = L.directional ? L.direction : Eigen::Vector3d(L.position - Eigen::Vector3d(P[0], P[1], P[2]));
    const double len = d.norm();
    return len > 0 ? Eigen::Vector3d(d * (L.intensity / len)) : Eigen::Vector3d::Zero();
  }
  /// The same at texel (x, y) of the geometry map.
  Eigen::Vector3d lightVector(std::size_t j, std::size_t x, std::size_t y) const { return lightVectorAt(j, &P_(x, y, 0)); }

  /// A light that faces no texel of the mask (by the vertex normals, or the geometry map's
  /// own normals) cannot be used: that is an error in the light file.
  void requireLightsInFront() const {
    for (std::size_t j : lightsBehindEveryTexel()) {
      const PhotometricLight& L = lights_[j];
      const Eigen::Vector3d v = L.directional ? L.direction : L.position;
      throw InvalidArgument("PhotometricStereo: light " + std::to_string(j) + " (" + (L.directional ? "direction " : "position ") +
                            std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " + std::to_string(v.z()) +
                            ") is behind every texel of the geometry map");
    }
  }

public:
  /// The lights that face no texel of the mask (judged by the vertex normals when set, else by
  /// the geometry map's own normals, eq. 5.16): compute() refuses them.
  std::vector<std::size_t> lightsBehindEveryTexel() const {
    requireGeometry("lightsBehindEveryTexel");
    std::vector<std::size_t> out;
    for (std::size_t j = 0; j < lights_.size(); ++j) {
      bool front = false, anyNormal = false;
      for (std::size_t y = 0; y < H_ && !front; ++y)
        for (std::size_t x = 0; x < W_ && !front; ++x) {
          if (!mask_(x, y)) continue;
          const Eigen::Vector3d n = Nv_.empty() ? detail::psGeometryNormal(P_, mask_, x, y)
                                                : Eigen::Vector3d(Nv_(x, y, 0), Nv_(x, y, 1), Nv_(x, y, 2));
          if (n.squaredNorm() == 0) continue;
          anyNormal = true;
          front = lightVector(j, x, y).dot(n) > 0;
        }
      if (anyNormal && !front) out.push_back(j);
    }
    return out;
  }

private:

  /// Per map: where its camera's visibility and border weight live (null = everywhere, 1).
  struct Prepared {
    std::vector<std::vector<const std::uint8_t*>> vis;
    std::vector<std::vector<const float*>> wt;
  };

  /// One radiance map at one texel row: its pixels, its camera's visibility and border weights
  /// (null: seen everywhere, weight 1). Gathered once per row, so the per-texel loop only offsets.
  struct MapRow {
    const pixel* px;
    const std::uint8_t* vis;
    const float* wt;
  };
  struct RowMaps {
    std::vector<MapRow> rows;         ///< light j's maps are rows[first[j] .. first[j + 1])
    std::vector<std::size_t> first;
  };
  RowMaps rowMaps(std::size_t y, const Prepared& pre) const {
    RowMaps r;
    r.first.push_back(0);
    for (std::size_t j = 0; j < lights_.size(); ++j) {
      for (std::size_t mi = 0; mi < maps_[j].size() && mi < 16; ++mi)
        r.rows.push_back({maps_[j][mi].view.row(y), pre.vis[j][mi] ? pre.vis[j][mi] + y * W_ : nullptr,
                          pre.wt[j][mi] ? pre.wt[j][mi] + y * W_ : nullptr});
      r.first.push_back(r.rows.size());
    }
    return r;
  }

  /// Specularity-reduced radiance g[j][c] and light vectors l[j] of texel (x, y) (`rm`: row y's
  /// maps); returns the set of lights that reach it (seen by a camera, lit).
  std::uint32_t litSet(std::size_t x, std::size_t y, std::size_t C, double scale, const RowMaps& rm, double (&g)[32][8],
                       Eigen::Vector3d (&l)[32]) const {
    std::uint32_t set = 0;
    const double* P = P_.row(y) + 3 * x;
    for (std::size_t j = 0; j < lights_.size(); ++j) {
      // candidates: seen cameras with their weights
      double v[16][8], w[16];
      std::size_t k = 0;
      double wmax = 0;
      for (std::size_t mi = rm.first[j]; mi < rm.first[j + 1]; ++mi) {
        const MapRow& m = rm.rows[mi];
        if (m.vis && !m.vis[x]) continue;
        const pixel* px = m.px + x * C;
        double sum = 0;  // finite iff every value is (a sum of at most 8 finite values cannot overflow)
        for (std::size_t c = 0; c < C; ++c) sum += v[k][c] = double(px[c]) * scale;
        if (!std::isfinite(sum)) continue;
        w[k] = m.wt ? double(m.wt[x]) : 1.0;
        wmax = std::max(wmax, w[k]);
        ++k;
      }
      if (k == 0) continue;
      double mean = 0;
      bool positive = true;
      for (std::size_t c = 0; c < C; ++c) {
        double lo = v[0][c];
        if (k > 1) {
          double hi = v[0][c];
          for (std::size_t q = 1; q < k; ++q) hi = std::max(hi, v[q][c]);
          lo = hi;
          for (std::size_t q = 0; q < k; ++q) {
            const double wq = wmax > 0 ? w[q] / wmax : 1.0;
            lo = std::min(lo, wq * v[q][c] + (1 - wq) * hi);
          }
        }
        g[j][c] = lo;
        mean += lo;
        positive = positive && lo > 0;
      }
      if (!positive) continue;
      mean /= double(C);
      const bool lit = shadow_[j].empty() ? mean > opt_.shadowThreshold : shadow_[j](x, y) != 0 && mean > 0;
      if (!lit) continue;
      l[j] = lightVectorAt(j, P);
      if (l[j].squaredNorm() == 0) continue;
      set |= 1u << j;
    }
    return set;
  }

  PhotometricStereoOptions opt_;
  std::size_t W_ = 0, H_ = 0;
  Image<double> P_;
  Image<std::uint8_t> mask_;
  Image<float> Nv_;
  std::vector<PhotometricLight> lights_;
  std::vector<std::vector<MapRef>> maps_;
  std::vector<Image<std::uint8_t>> shadow_;
  std::map<std::size_t, Image<std::uint8_t>> visibility_;
};

}  // namespace morphage
