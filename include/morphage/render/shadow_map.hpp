/// \file shadow_map.hpp
/// Shadow mapping for one light (thesis 5.7: "soft shadows computed using shadow mapping"):
/// a depth image of the scene seen from the light (orthographic for directional lights,
/// perspective for spot lights, six 90-degree cube faces for point lights), looked up with
/// percentage-closer filtering whose kernel follows the light size (percentage-closer soft
/// shadows: a blocker search gives the mean blocker depth d_b, the penumbra half-width at a
/// receiver at depth d_r is (d_r - d_b) tan(size / 2) for directional lights (size = angular
/// diameter) and (size / 2) (d_r - d_b) / d_b for point and spot lights (size = diameter)).
///
/// Bias is slope-scaled and receiver-plane aware: a tap `o` texels from the lookup point
/// compares against d_r - texel * (constantBias + slopeBias * tan(theta) * (1 + |o|)), theta the
/// angle between the geometric normal and the light, tan(theta) capped at maxSlope, so a lit
/// plane does not shadow itself at grazing angles.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"
#include "morphage/geometry/mesh_arrays.hpp"
#include "morphage/render/camera.hpp"
#include "morphage/core/large_buffer.hpp"
#include "morphage/render/detail/triangle_raster.hpp"
#include "morphage/render/light.hpp"

namespace morphage {

/// Settings of a ShadowMap.
struct ShadowMapOptions {
  int resolution = 2048;      ///< texels per side (per cube face for point lights: resolution / 2)
  double constantBias = 1.0;  ///< in texels
  double slopeBias = 1.0;     ///< times tan(theta), in texels
  double maxSlope = 20.0;     ///< cap on tan(theta)
  int maxKernelRadius = 64;   ///< cap on the PCF radius in texels
  int pcfTaps = 6;            ///< taps per side of the PCF grid for soft lights (2..16)
  int searchTaps = 4;         ///< taps per side of the blocker search (2..16)
};

/// The shadow map of one light over one mesh.
class ShadowMap {
public:
  ShadowMap() = default;

  /// Renders the depth of (V, F) from `light`. `bounds` must enclose every receiver that will be
  /// looked up (normally the mesh's own box).
  ShadowMap(const PointMatrix<double>& V, const TriangleMatrix& F, const Light& light,
            const Eigen::AlignedBox3d& bounds, const ShadowMapOptions& options = {})
      : light_(light), options_(options) {
    light.validate("ShadowMap: light");
    if (options.resolution < 8 || options.resolution > 16384)
      throw InvalidArgument("ShadowMapOptions: resolution must be in 8..16384, got " + std::to_string(options.resolution));
    if (options.pcfTaps < 2 || options.pcfTaps > 16 || options.searchTaps < 2 || options.searchTaps > 16)
      throw InvalidArgument("ShadowMapOptions: pcfTaps and searchTaps must be in 2..16");
    if (bounds.isEmpty()) throw InvalidArgument("ShadowMap: empty bounds");
    const auto grid = [](int n) {  // n x n tap offsets in [-1, 1]^2 and their lengths
      std::vector<Tap> taps;
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          Tap t;
          t.x = 2.0 * (i + 0.5) / n - 1.0;
          t.y = 2.0 * (j + 0.5) / n - 1.0;
          t.r = std::sqrt(t.x * t.x + t.y * t.y);
          taps.push_back(t);
        }
      return taps;
    };
    halfTan_ = light.type == LightType::Directional ? std::tan(0.5 * light.size * kPi / 180.0) : 0.0;
    searchTaps_ = grid(options.searchTaps);
    pcfTaps_ = grid(options.pcfTaps);
    const Eigen::Vector3d c = bounds.center();
    const double r = std::max(0.5 * bounds.diagonal().norm(), 1e-9);
    const int N = options.resolution;
    if (light.type == LightType::Directional) {
      const Eigen::Vector3d d = light.direction.normalized();
      const Eigen::Vector3d up = std::abs(d.y()) < 0.9 ? Eigen::Vector3d(0, 1, 0) : Eigen::Vector3d(1, 0, 0);
      Camera cam = Camera::orthographic(c + d * (2.0 * r), c, up, 2.0 * r * 1.02, N, N);
      cam.nearPlane = 0.5 * r;
      cam.farPlane = 3.5 * r;
      addFace(V, F, cam);
    } else if (light.type == LightType::Spot) {
      const Eigen::Vector3d a = light.direction.normalized();
      const Eigen::Vector3d up = std::abs(a.y()) < 0.9 ? Eigen::Vector3d(0, 1, 0) : Eigen::Vector3d(1, 0, 0);
      const double fov = std::min(170.0, 2.0 * light.coneDegrees * 1.05 + 1.0);
      Camera cam = Camera::lookAt(light.position, light.position + a, up, fov, N, N);
      setRange(cam, light.position, c, r);
      addFace(V, F, cam);
    } else {
      const int n = std::max(8, N / 2);
      const Eigen::Vector3d dirs[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
      const Eigen::Vector3d ups[6] = {{0, 1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}, {0, 1, 0}, {0, 1, 0}};
      for (int k = 0; k < 6; ++k) {
        // Slightly wider than 90 degrees so PCF kernels near a face border stay inside it.
        Camera cam = Camera::lookAt(light.position, light.position + dirs[k], ups[k], 96.0, n, n);
        setRange(cam, light.position, c, r);
        addFace(V, F, cam);
      }
    }
  }

  const Light& light() const noexcept { return light_; }
  std::size_t numFaces() const noexcept { return faces_.size(); }
  const Camera& faceCamera(std::size_t k) const { return faces_.at(k).cam; }
  /// Depth texel (x, y) of face k (+inf where nothing was drawn).
  float depth(std::size_t k, int x, int y) const {
    const Face& f = faces_.at(k);
    return f.depth[std::size_t(y) * std::size_t(f.cam.width) + std::size_t(x)];
  }

  /// Fraction of the light reaching world point p (1 lit, 0 shadowed) with geometric normal n
  /// (unit, on the side facing the light or not). Points outside the map are lit.
  float visibility(const Eigen::Vector3d& p, const Eigen::Vector3d& n) const {
    if (faces_.empty()) return 1.0f;
    Eigen::Vector3d l;
    double dist;
    light_.towards(p, l, dist);
    const Face& f = faces_[pickFace(p)];
    const Eigen::Vector3d q = f.project(p);
    const double dr = q.z();
    if (!std::isfinite(q.x()) || !(dr > 0)) return 1.0f;
    const double cosT = std::min(1.0, std::abs(n.dot(l)));
    const double tanT = std::min(options_.maxSlope, std::sqrt(std::max(0.0, 1.0 - cosT * cosT)) / std::max(cosT, 1e-9));
    const bool ortho = f.cam.projection == Projection::Orthographic;
    const double texel = ortho ? f.cam.viewHeight / f.cam.height
                               : dr * 2.0 * std::tan(0.5 * f.cam.fovY * kPi / 180.0) / f.cam.height;  // world units
    const double tx = q.x() - 0.5, ty = q.y() - 0.5;  // texel-centre coordinates
    const double biasC = options_.constantBias, biasS = options_.slopeBias * tanT;
    // Depth gradient of the receiver plane per texel is about texel * tanT, so the bias of a tap
    // grows with its distance from the lookup point.
    const auto lit = [&](double ox, double oy) -> float {  // bilinear PCF tap at offset (ox, oy) texels
      const double fx = tx + ox, fy = ty + oy;
      const double x0 = std::floor(fx), y0 = std::floor(fy);
      const double ax = fx - x0, ay = fy - y0;
      const double ref = dr - texel * (biasC + biasS * (1.5 + std::sqrt(ox * ox + oy * oy)));
      float s = 0;
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
          const float d = f.at(int(x0) + i, int(y0) + j);
          const double w = (i ? ax : 1 - ax) * (j ? ay : 1 - ay);
          s += float(w) * (d >= ref ? 1.0f : 0.0f);
        }
      return s;
    };
    if (!(light_.size > 0)) return lit(0, 0);
    // Blocker search.
    const double halfTan = halfTan_;
    const auto penumbra = [&](double db) {  // world half-width at the receiver
      return light_.type == LightType::Directional ? (dr - db) * halfTan
                                                    : 0.5 * light_.size * (dr - db) / std::max(db, 1e-12);
    };
    const double cap = double(options_.maxKernelRadius);
    const double searchR = std::min(cap, std::max(1.0, penumbra(double(f.minDepth)) / texel));
    double sum = 0;
    int count = 0;
    const double base = dr - texel * (biasC + 1.5 * biasS), slope = texel * biasS;
    for (const Tap& t : searchTaps_) {
      const double ox = searchR * t.x, oy = searchR * t.y;
      const float d = f.at(int(std::floor(tx + ox + 0.5)), int(std::floor(ty + oy + 0.5)));
      if (d < base - slope * searchR * t.r) {
        sum += d;
        ++count;
      }
    }
    if (count == 0) return lit(0, 0);
    const double radius = std::min(cap, penumbra(sum / count) / texel);
    if (radius < 0.75) return lit(0, 0);
    const int P = options_.pcfTaps;
    float s = 0;
    if (radius < 2.0 * P) {  // taps closer than about 4 texels: bilinear taps keep the gradient smooth
      for (int j = 0; j < P; ++j)
        for (int i = 0; i < P; ++i)
          s += lit(radius * (2.0 * (i + 0.5) / P - 1.0), radius * (2.0 * (j + 0.5) / P - 1.0));
      return s / float(P * P);
    }
    for (const Tap& t : pcfTaps_) {
      const double ox = radius * t.x, oy = radius * t.y;
      s += f.at(int(std::floor(tx + ox + 0.5)), int(std::floor(ty + oy + 0.5))) >= base - slope * radius * t.r ? 1.0f : 0.0f;
    }
    return s / float(P * P);
  }

private:
  struct Face {
    Camera cam;
    Eigen::Matrix3d R;  // cached projection
    Eigen::Vector3d eye;
    double focal = 1, cx = 0, cy = 0;
    bool persp = false;
    Eigen::Vector3d project(const Eigen::Vector3d& p) const {
      const Eigen::Vector3d q = R * (p - eye);
      const double s = persp ? focal / q.z() : focal;
      return {cx + s * q.x(), cy - s * q.y(), q.z()};
    }
    LargeVector<float> depth;  // huge pages: a fresh 2048^2 map page-faulted for ~100 ms
    float minDepth = std::numeric_limits<float>::infinity();
    float at(int x, int y) const {
      if (x < 0 || y < 0 || x >= cam.width || y >= cam.height) return std::numeric_limits<float>::infinity();
      return depth[std::size_t(y) * std::size_t(cam.width) + std::size_t(x)];
    }
  };

  static void setRange(Camera& cam, const Eigen::Vector3d& eye, const Eigen::Vector3d& c, double r) {
    const double d = (c - eye).norm();
    cam.nearPlane = std::max(1e-6 * r, std::max(d - r, 0.0) * 0.98 + 1e-4 * r);
    if (d < r) cam.nearPlane = 1e-4 * r;
    cam.farPlane = (d + r) * 1.02 + 1e-6;
  }

  std::size_t pickFace(const Eigen::Vector3d& p) const {
    if (faces_.size() == 1) return 0;
    const Eigen::Vector3d d = p - light_.position;
    const Eigen::Vector3d a = d.cwiseAbs();
    if (a.x() >= a.y() && a.x() >= a.z()) return d.x() >= 0 ? 0 : 1;
    if (a.y() >= a.z()) return d.y() >= 0 ? 2 : 3;
    return d.z() >= 0 ? 4 : 5;
  }

  void addFace(const PointMatrix<double>& V, const TriangleMatrix& F, const Camera& cam) {
    Face f;
    f.cam = cam;
    f.R = cam.rotation();
    f.eye = cam.eye;
    f.focal = cam.focalPixels();
    f.cx = 0.5 * cam.width;
    f.cy = 0.5 * cam.height;
    f.persp = cam.projection == Projection::Perspective;
    const std::size_t n = std::size_t(cam.width) * std::size_t(cam.height);
    f.depth.assign(n, std::numeric_limits<float>::infinity());
    const bool persp = cam.projection == Projection::Perspective;
    const Eigen::Matrix3d R = cam.rotation();
    const double foc = cam.focalPixels(), cx = 0.5 * cam.width, cy = 0.5 * cam.height;
    const Eigen::Vector3d eye = cam.eye;
    const auto project = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d {
      const Eigen::Vector3d q = R * (p - eye);
      const double s = persp ? foc / q.z() : foc;
      return {cx + s * q.x(), cy - s * q.y(), q.z()};
    };
    const auto tris = detail::setupRasterTriangles(V, F, project, persp, cam.nearPlane, cam.farPlane, cam.width, cam.height);
    detail::scanConvertTriangles(tris, persp, cam.nearPlane, cam.farPlane, cam.width, cam.height, f.depth.data(),
                                 [](std::size_t, const detail::RasterTriangle&, float, float, float, float) {});
    for (float d : f.depth) f.minDepth = std::min(f.minDepth, d);
    faces_.push_back(std::move(f));
  }

  struct Tap {
    double x, y, r;
  };

  Light light_;
  ShadowMapOptions options_;
  std::vector<Face> faces_;
  std::vector<Tap> searchTaps_, pcfTaps_;
  double halfTan_ = 0;
};

}  // namespace morphage
