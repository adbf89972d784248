/// \file scene_renderer.hpp
/// The thesis renderer (thesis 5.7): deferred shading in linear float over a G-buffer (face
/// id and perspective-correct barycentrics per sample), with Lambert, Blinn-Phong or
/// Torrance-Sparrow (brdf.hpp), any number of directional / point / spot lights (light.hpp),
/// shadows by shadow maps with percentage-closer soft shadows (shadow_map.hpp) or by rays
/// through the BVH, an environment map (environment_light.hpp), albedo from a mipmapped
/// texture, vertex colours or the material, and object-space normal maps in the texture
/// domain: one for all channels, or one per colour channel (channel c shaded with map c).
///
/// The camera is a template parameter (the RenderCamera concept below), so any pinhole-type or
/// orthographic model can drive it; render/camera.hpp's Camera is one.
///
/// Per sample with unit shading normal n_c of channel c, albedo a_c, viewer direction v:
///   radiance_c = sum_lights E_c vis (a_c max(0, n_c.l) + S(n_c, l, v)) + a_c ambient_c
///                + a_c irradiance_env(n_c)_c + ks F(n_c.v) prefiltered_env(r_c, m)_c
/// (E = intensity * color * attenuation, vis the shadow factor). Samples showing no surface get
/// `background`. Pixels average their k x k samples (sample (s, t) of pixel (i, j) at
/// (i + (s + 0.5) / k, j + (t + 0.5) / k)). Faces are lit on the side the camera sees.
///
/// RenderCamera concept (C is a RenderCamera when these compile):
///   c.width, c.height                   int image size in pixels;
///   c.nearPlane, c.farPlane             double depth range;
///   c.project(p)                        Eigen::Vector3d (pixel x, pixel y, depth) of world point p,
///                                       pixel centres at i + 0.5, row 0 at the top, depth affine
///                                       along world segments and pixel position linear in
///                                       1 / depth (pinhole) or in depth-independent form (orthographic);
///   c.pixelRay(x, y)                    std::pair<origin, unit direction> through pixel coords;
///   renderCameraIsPerspective(c)        true for pinhole models (overload it for your type, or give
///                                       it a member `bool isPerspective() const`).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/large_buffer.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/geometry/bvh.hpp"
#include "morphage/geometry/mesh_arrays.hpp"
#include "morphage/geometry/normals.hpp"
#include "morphage/image/image.hpp"
#include "morphage/render/brdf.hpp"
#include "morphage/render/camera.hpp"
#include "morphage/render/detail/triangle_raster.hpp"
#include "morphage/render/environment_light.hpp"
#include "morphage/render/light.hpp"
#include "morphage/render/shadow_map.hpp"
#include "morphage/render/texture_sampler.hpp"

namespace morphage {

/// RenderCamera perspective test for render/camera.hpp's Camera.
inline bool renderCameraIsPerspective(const Camera& c) { return c.projection == Projection::Perspective; }
/// RenderCamera perspective test for types with a member isPerspective().
template <class C>
auto renderCameraIsPerspective(const C& c) -> decltype(c.isPerspective()) {
  return c.isPerspective();
}

/// Per-vertex / per-corner data and maps of the rendered surface; empty members are unused.
/// The samplers are not owned and must outlive rendering.
struct RenderSurface {
  PointMatrix<double> normals;  ///< #V x 3; empty: angle-weighted vertex normals
  Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> vertexColors;  ///< #V x 3 linear RGB
  /// UVs (v = 0 at the texture's bottom row): #V x 2 when uvFaces is empty, else per corner.
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uvs;
  TriangleMatrix uvFaces;
  const TextureSampler* texture = nullptr;  ///< albedo (linear RGB; 1 channel = grey), needs uvs
  /// Object-space unit normals (3 channels) in the texture domain: none, one for all colour
  /// channels, or three (red, green, blue). Need uvs; all of one size.
  std::vector<const TextureSampler*> normalMaps;
};

/// Shadow computation.
enum class ShadowMode {
  None,       ///< every light reaches every point facing it
  ShadowMap,  ///< shadow maps with percentage-closer soft shadows
  RayCast     ///< rays through the BVH (soft lights: raySamples rays over the light's extent)
};

/// What the scene holds apart from the mesh and the camera.
struct RenderScene {
  std::vector<Light> lights;
  Eigen::Vector3f ambient = Eigen::Vector3f::Zero();
  Eigen::Vector3f background = Eigen::Vector3f::Zero();
  Material material;
  std::shared_ptr<const EnvironmentLight> environment;  ///< optional
};

/// Renderer settings.
struct SceneRenderOptions {
  ShadowMode shadows = ShadowMode::None;
  ShadowMapOptions shadowMap;
  int raySamples = 16;           ///< rays per soft light in ShadowMode::RayCast (1..256)
  int supersample = 1;           ///< k x k samples per pixel (1..8)
  /// With supersample > 1, shade the k x k samples only where a pixel straddles an edge (a
  /// sample shows background, or the samples' depths spread over more than 1% of the mesh's
  /// bounding radius); elsewhere shade once at the pixel centre, with the texture level of a
  /// pixel's footprint. Anti-aliased silhouettes at about the cost of one sample per pixel.
  bool supersampleEdgesOnly = false;
  /// Also fill SceneRenderResult::shading: the same render with the uniform albedo
  /// `shadingAlbedo` instead of the texture or colours (a shading-only picture), in one pass.
  bool shadingImage = false;
  Eigen::Vector3f shadingAlbedo = Eigen::Vector3f::Constant(0.62f);
  bool buffers = false;          ///< also fill depth, normal and albedo images
  ProgressCallback progress;     ///< stages; return false to cancel (throws Cancelled)
};

/// A rendered linear image and optional buffers (W x H).
struct SceneRenderResult {
  Image<float> color;   ///< 3 channels, linear radiance
  Image<float> shading; ///< 3 channels, linear radiance with the uniform shading albedo (shadingImage)
  Image<float> depth;   ///< 1 channel camera depth of the centre sample, +inf for background (buffers)
  Image<float> normal;  ///< 3 channels shading normal (green channel's), 0 for background (buffers)
  Image<float> albedo;  ///< 3 channels, 0 for background (buffers)
  Image<std::uint8_t> coverage;  ///< 1 channel: 255 where the centre sample shows the surface
};

/// Deferred renderer for one mesh and scene; render() may be called with several cameras.
class SceneRenderer {
public:
  /// Validates everything and builds the camera-independent parts (normals, shadow maps or the
  /// BVH). Throws InvalidArgument naming the first bad input.
  SceneRenderer(const PointMatrix<double>& V, const TriangleMatrix& F, const RenderSurface& surface,
                const RenderScene& scene, const SceneRenderOptions& options = {})
      : V_(V), F_(F), surface_(surface), scene_(scene), options_(options) {
    validate();
    const Eigen::Index nf = F_.rows();
    FN_.resize(nf, 3);
    const PointMatrix<double> fn = faceNormals(V_, F_);
    FN_ = fn.cast<float>();
    if (surface_.normals.rows() > 0) VN_ = surface_.normals.cast<float>();
    else VN_ = vertexNormals(V_, F_, NormalWeighting::Angle).cast<float>();
    for (Eigen::Index i = 0; i < VN_.rows(); ++i) {
      const float n = VN_.row(i).norm();
      if (n > 0) VN_.row(i) /= n;
    }
    bounds_.setEmpty();
    for (Eigen::Index i = 0; i < V_.rows(); ++i) bounds_.extend(Eigen::Vector3d(V_.row(i).transpose()));
    if (bounds_.isEmpty()) bounds_.extend(Eigen::Vector3d::Zero());
    radius_ = std::max(0.5 * bounds_.diagonal().norm(), 1e-9);
    // Texture-space area per face (for mip selection).
    uvArea_.assign(std::size_t(nf), 0.0f);
    if (hasUV()) {
      for (Eigen::Index f = 0; f < nf; ++f) {
        Eigen::Vector2d t[3];
        for (int k = 0; k < 3; ++k) t[k] = uvOf(f, k);
        uvArea_[std::size_t(f)] =
            float(0.5 * std::abs((t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[1] - t[0]).y() * (t[2] - t[0]).x()));
      }
    }
    if (!surface_.normalMaps.empty())
      nmLodOffset_ = 0.5f * std::log2(float(surface_.normalMaps[0]->width()) * float(surface_.normalMaps[0]->height()));
    if (options_.shadows == ShadowMode::ShadowMap) {
      for (std::size_t i = 0; i < scene_.lights.size(); ++i) {
        reportProgress(options_.progress, "shadow map", i, scene_.lights.size());
        shadowMaps_.emplace_back(V_, F_, scene_.lights[i], bounds_, options_.shadowMap);
      }
    } else if (options_.shadows == ShadowMode::RayCast) {
      bvh_ = std::make_unique<BVH<double>>(V_, F_);
    }
  }

  /// Changes the albedo between renders and keeps everything built (normals, mip selection,
  /// shadow maps, BVH): `texture` (not owned; nullptr: the vertex colours or the material's
  /// albedo) and the material. For a textured and a shading-only render of one surface.
  void setAlbedo(const TextureSampler* texture, const Material& material) {
    if (texture && texture->empty()) throw InvalidArgument("SceneRenderer::setAlbedo: empty texture");
    if (texture && surface_.uvs.rows() == 0)
      throw InvalidArgument("SceneRenderer::setAlbedo: a texture needs texture coordinates (the surface has none)");
    material.validate();
    surface_.texture = texture;
    scene_.material = material;
  }

  const Eigen::AlignedBox3d& bounds() const noexcept { return bounds_; }
  const std::vector<ShadowMap>& shadowMaps() const noexcept { return shadowMaps_; }

  /// Renders with camera `cam` (a RenderCamera).
  template <class Cam>
  SceneRenderResult render(const Cam& cam) const {
    SceneRenderResult r;
    render(cam, r);
    return r;
  }

  /// Renders into `r`, reusing its images (and this renderer's sample buffers) when the sizes
  /// match, so repeated renders do not allocate. One render at a time per SceneRenderer object
  /// (the sample buffers are shared); use one object per thread to render concurrently.
  template <class Cam>
  void render(const Cam& cam, SceneRenderResult& r) const {
    const int W = cam.width, H = cam.height, k = options_.supersample;
    if (W <= 0 || H <= 0) throw InvalidArgument("SceneRenderer: camera image size must be positive");
    const bool persp = renderCameraIsPerspective(cam);
    const int SW = W * k, SH = H * k;
    const double nearPlane = cam.nearPlane, farPlane = cam.farPlane;
    if (!(nearPlane > 0 && farPlane > nearPlane)) throw InvalidArgument("SceneRenderer: need 0 < near < far");
    // Viewer: the eye (perspective) or the view direction (orthographic).
    const auto centreRay = cam.pixelRay(0.5 * W, 0.5 * H);
    const Eigen::Vector3d eye = centreRay.first;
    const Eigen::Vector3d viewAxis = centreRay.second.normalized();
    reportProgress(options_.progress, "rasterize", 0, 1);
    const double kd = double(k);
    const auto project = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d {
      const Eigen::Vector3d q = cam.project(p);
      return {q.x() * kd, q.y() * kd, q.z()};
    };
    const auto tris = detail::setupRasterTriangles(V_, F_, project, persp, nearPlane, farPlane, SW, SH);
    // Facing per face and mip base level (texture-space area per screen sample area).
    const Eigen::Index nf = F_.rows();
    std::vector<char> back(std::size_t(nf), 0);
    for (Eigen::Index f = 0; f < nf; ++f) {
      const Eigen::Vector3d n = FN_.row(f).transpose().cast<double>();
      const Eigen::Vector3d toEye = persp ? Eigen::Vector3d(eye - V_.row(F_(f, 0)).transpose()) : Eigen::Vector3d(-viewAxis);
      back[std::size_t(f)] = n.dot(toEye) < 0 ? 1 : 0;
    }
    std::vector<float> lodBase(std::size_t(nf), -100.0f);
    if (hasUV()) {
      for (const auto& t : tris) {
        const double a = 0.5 * std::abs((t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - (t.y[1] - t.y[0]) * (t.x[2] - t.x[0]));
        // The clipped piece's area relative to the whole face: its barycentric area.
        const double b = 0.5 * std::abs((t.bary[1][1] - t.bary[0][1]) * (t.bary[2][2] - t.bary[0][2]) -
                                        (t.bary[1][2] - t.bary[0][2]) * (t.bary[2][1] - t.bary[0][1]));
        const double uvA = double(uvArea_[std::size_t(t.face)]) * 2.0 * b;
        if (a > 0 && uvA > 0) lodBase[std::size_t(t.face)] = float(0.5 * std::log2(uvA / a));
      }
    }
    GBuffer& g = scratch_.samples;
    rasterize(tris, persp, nearPlane, farPlane, SW, SH, g);
    // Edges-only supersampling: a second G-buffer at the pixel centres.
    const bool adaptive = options_.supersampleEdgesOnly && k > 1;
    GBuffer& gc = scratch_.centres;
    if (adaptive) {
      const auto projectPixel = [&](const Eigen::Vector3d& p) { return cam.project(p); };
      rasterize(detail::setupRasterTriangles(V_, F_, projectPixel, persp, nearPlane, farPlane, W, H), persp, nearPlane,
                farPlane, W, H, gc);
    }
    const float depthSpread = float(0.02 * radius_);  // 1% of the bounding box diagonal
    const float pixelLod = std::log2(float(k));         // a pixel covers k^2 samples
    reportProgress(options_.progress, "shade", 0, std::size_t(H));
    const auto sized = [&](const auto& img, std::size_t ch) {
      return img.width() == std::size_t(W) && img.height() == std::size_t(H) && img.channels() == ch;
    };
    const bool withShading = options_.shadingImage;
    if (!sized(r.color, 3)) r.color = Image<float>(std::size_t(W), std::size_t(H), 3);
    if (withShading && !sized(r.shading, 3)) r.shading = Image<float>(std::size_t(W), std::size_t(H), 3);
    if (!sized(r.coverage, 1)) r.coverage = Image<std::uint8_t>(std::size_t(W), std::size_t(H), 1);
    if (options_.buffers) {
      r.depth = Image<float>(std::size_t(W), std::size_t(H), 1, std::numeric_limits<float>::infinity());
      r.normal = Image<float>(std::size_t(W), std::size_t(H), 3);
      r.albedo = Image<float>(std::size_t(W), std::size_t(H), 3);
    }
    const int cs = k / 2;  // centre sample
    parallel_for(0, H, [&](int y) {
      for (int x = 0; x < W; ++x) {
        const std::size_t px = std::size_t(x), py = std::size_t(y);
        // Shades G-buffer entry idx into c (and sh); the pixel's buffers take the entry when asked.
        const auto shadeAt = [&](const GBuffer& b, std::size_t idx, float lodShift, bool toBuffers, Eigen::Vector3f& c,
                                 Eigen::Vector3f& sh) {
          Sample s;
          s.face = b.face[idx];
          s.w[1] = b.b1[idx];
          s.w[2] = b.b2[idx];
          s.w[0] = 1.0f - s.w[1] - s.w[2];
          s.back = back[std::size_t(s.face)] != 0;
          s.lodBase = lodBase[std::size_t(s.face)] + lodShift;
          shade(s, persp, eye, viewAxis, c, withShading ? &sh : nullptr);
          if (options_.buffers && toBuffers) {
            r.depth(px, py) = b.depth[idx];
            for (int ch = 0; ch < 3; ++ch) {
              r.normal(px, py, std::size_t(ch)) = s.n[1](ch);
              r.albedo(px, py, std::size_t(ch)) = s.albedo(ch);
            }
          }
        };
        const auto store = [&](const Eigen::Vector3f& c, const Eigen::Vector3f& sh) {
          for (int ch = 0; ch < 3; ++ch) {
            r.color(px, py, std::size_t(ch)) = c(ch);
            if (withShading) r.shading(px, py, std::size_t(ch)) = sh(ch);
          }
        };
        if (adaptive && interiorPixel(g, gc, x, y, W, SW, k, depthSpread)) {
          Eigen::Vector3f c, sh;
          shadeAt(gc, py * std::size_t(W) + px, pixelLod, true, c, sh);
          r.coverage(px, py) = 255;
          store(c, sh);
          continue;
        }
        Eigen::Vector3f sum = Eigen::Vector3f::Zero(), sumShading = Eigen::Vector3f::Zero();
        r.coverage(px, py) = 0;
        for (int sy = 0; sy < k; ++sy)
          for (int sx = 0; sx < k; ++sx) {
            const std::size_t idx = std::size_t(y * k + sy) * std::size_t(SW) + std::size_t(x * k + sx);
            if (g.face[idx] < 0) {
              sum += scene_.background;
              sumShading += scene_.background;
              continue;
            }
            const bool centre = sx == cs && sy == cs;
            Eigen::Vector3f c, sh;
            shadeAt(g, idx, 0.0f, centre, c, sh);
            if (centre) r.coverage(px, py) = 255;
            sum += c;
            if (withShading) sumShading += sh;
          }
        const float inv = 1.0f / float(k * k);
        store(sum * inv, sumShading * inv);
      }
    }, 4);
    reportProgress(options_.progress, "shade", std::size_t(H), std::size_t(H));
  }

private:
  struct Sample {
    std::int32_t face = -1;
    float w[3] = {1, 0, 0};
    bool back = false;
    float lodBase = 0;
    Eigen::Vector3f n[3];  // shading normal per channel
    Eigen::Vector3f albedo;
  };

  bool hasUV() const { return surface_.uvs.rows() > 0; }
  Eigen::Vector2d uvOf(Eigen::Index f, int k) const {
    return surface_.uvs.row(surface_.uvFaces.rows() > 0 ? surface_.uvFaces(f, k) : F_(f, k)).transpose();
  }

  void validate() {
    requireFinite(V_, "SceneRenderer: vertices");
    requireIndicesInRange(F_, V_.rows(), "SceneRenderer: faces", "face", "vertex", "vertices");
    const Eigen::Index nv = V_.rows(), nf = F_.rows();
    const auto rows = [](Eigen::Index got, Eigen::Index want, const std::string& what) {
      if (got != want)
        throw InvalidArgument("SceneRenderer: " + what + " has " + std::to_string(got) + " rows, expected " +
                              std::to_string(want));
    };
    if (surface_.normals.rows() > 0) {
      rows(surface_.normals.rows(), nv, "RenderSurface::normals");
      requireFinite(surface_.normals, "RenderSurface::normals");
    }
    if (surface_.vertexColors.rows() > 0) {
      rows(surface_.vertexColors.rows(), nv, "RenderSurface::vertexColors");
      requireFinite(surface_.vertexColors, "RenderSurface::vertexColors");
    }
    const bool needUV = surface_.texture || !surface_.normalMaps.empty();
    if (needUV) {
      if (surface_.uvs.rows() == 0) throw InvalidArgument("SceneRenderer: a texture or normal map needs texture coordinates (the mesh has none)");
      requireFinite(surface_.uvs, "RenderSurface::uvs");
      if (surface_.uvFaces.rows() > 0) {
        rows(surface_.uvFaces.rows(), nf, "RenderSurface::uvFaces");
        requireIndicesInRange(surface_.uvFaces, surface_.uvs.rows(), "SceneRenderer: uv faces", "uv face", "uv", "uvs");
      } else {
        rows(surface_.uvs.rows(), nv, "RenderSurface::uvs (per vertex)");
      }
    }
    if (surface_.texture) {
      if (surface_.texture->empty()) throw InvalidArgument("SceneRenderer: empty texture");
    }
    if (!(surface_.normalMaps.empty() || surface_.normalMaps.size() == 1 || surface_.normalMaps.size() == 3))
      throw InvalidArgument("SceneRenderer: give 0, 1 or 3 normal maps, got " + std::to_string(surface_.normalMaps.size()));
    for (std::size_t i = 0; i < surface_.normalMaps.size(); ++i) {
      const TextureSampler* m = surface_.normalMaps[i];
      if (!m || m->empty()) throw InvalidArgument("SceneRenderer: normal map " + std::to_string(i) + " is empty");
      if (m->channels() != 3)
        throw InvalidArgument("SceneRenderer: normal map " + std::to_string(i) + " must have 3 channels, got " +
                              std::to_string(m->channels()));
      const TextureSampler* m0 = surface_.normalMaps[0];
      if (m->width() != m0->width() || m->height() != m0->height())
        throw InvalidArgument("SceneRenderer: normal map " + std::to_string(i) + " is " + std::to_string(m->width()) +
                              "x" + std::to_string(m->height()) + ", normal map 0 is " + std::to_string(m0->width()) +
                              "x" + std::to_string(m0->height()));
    }
    scene_.material.validate();
    for (std::size_t i = 0; i < scene_.lights.size(); ++i) scene_.lights[i].validate("light " + std::to_string(i));
    if (!scene_.ambient.allFinite() || (scene_.ambient.array() < 0).any())
      throw InvalidArgument("RenderScene: ambient must be finite and >= 0");
    if (!scene_.background.allFinite()) throw InvalidArgument("RenderScene: background must be finite");
    if (options_.supersample < 1 || options_.supersample > 8)
      throw InvalidArgument("SceneRenderOptions: supersample must be in 1..8, got " + std::to_string(options_.supersample));
    if (!options_.shadingAlbedo.allFinite() || (options_.shadingAlbedo.array() < 0).any())
      throw InvalidArgument("SceneRenderOptions: shadingAlbedo must be finite and >= 0");
    if (options_.raySamples < 1 || options_.raySamples > 256)
      throw InvalidArgument("SceneRenderOptions: raySamples must be in 1..256, got " + std::to_string(options_.raySamples));
  }

  /// Ray-cast visibility of light i from p (geometric normal ng, facing the light side).
  float rayVisibility(const Light& L, const Eigen::Vector3d& p, const Eigen::Vector3d& ng, const Eigen::Vector3d& l,
                      double dist) const {
    const double eps = 1e-5 * radius_;
    const Eigen::Vector3d o = p + (ng.dot(l) >= 0 ? 1.0 : -1.0) * ng * (4 * eps);
    const auto blocked = [&](const Eigen::Vector3d& dir, double tmax) {
      Ray<double> ray;
      ray.origin = o;
      ray.direction = dir;
      ray.tMin = eps;
      ray.tMax = tmax;
      return bvh_->occluded(ray);
    };
    if (!(L.size > 0) || options_.raySamples == 1) return blocked(l, dist) ? 0.0f : 1.0f;
    // Stratified samples over the light's disk (deterministic), perpendicular to l.
    const Eigen::Vector3d a = std::abs(l.x()) < 0.9 ? Eigen::Vector3d(1, 0, 0) : Eigen::Vector3d(0, 1, 0);
    const Eigen::Vector3d e1 = l.cross(a).normalized(), e2 = l.cross(e1);
    const int n = options_.raySamples;
    const int side = int(std::ceil(std::sqrt(double(n))));
    int lit = 0, used = 0;
    for (int s = 0; s < side * side && used < n; ++s) {
      const double fu = (s % side + 0.5) / side, fv = (s / side + 0.5) / side;
      // Concentric square-to-disk map.
      const double sx = 2 * fu - 1, sy = 2 * fv - 1;
      double rr, th;
      if (sx == 0 && sy == 0) { rr = 0; th = 0; }
      else if (std::abs(sx) > std::abs(sy)) { rr = sx; th = kPi / 4 * (sy / sx); }
      else { rr = sy; th = kPi / 2 - kPi / 4 * (sx / sy); }
      const double dx = rr * std::cos(th), dy = rr * std::sin(th);
      ++used;
      if (L.type == LightType::Directional) {
        const double t = std::tan(0.5 * L.size * kPi / 180.0);
        const Eigen::Vector3d d = (l + t * (dx * e1 + dy * e2)).normalized();
        lit += blocked(d, std::numeric_limits<double>::infinity()) ? 0 : 1;
      } else {
        const Eigen::Vector3d q = L.position + 0.5 * L.size * (dx * e1 + dy * e2);
        const Eigen::Vector3d d = q - o;
        const double dd = d.norm();
        lit += blocked(d / dd, dd) ? 0 : 1;
      }
    }
    return float(lit) / float(used);
  }

  /// Face id (-1: background), barycentrics 1 and 2, and camera depth per raster position.
  struct GBuffer {
    LargeVector<float> depth, b1, b2;
    LargeVector<std::int32_t> face;
  };

  static void rasterize(const std::vector<detail::RasterTriangle>& tris, bool persp, double nearPlane, double farPlane,
                        int W, int H, GBuffer& g) {
    const std::size_t n = std::size_t(W) * std::size_t(H);
    g.depth.resize(n);
    g.face.resize(n);
    g.b1.resize(n);
    g.b2.resize(n);
    parallel_for(0, H, [&](int y) {
      const std::size_t a = std::size_t(y) * std::size_t(W), b = a + std::size_t(W);
      std::fill(g.depth.begin() + std::ptrdiff_t(a), g.depth.begin() + std::ptrdiff_t(b), std::numeric_limits<float>::infinity());
      std::fill(g.face.begin() + std::ptrdiff_t(a), g.face.begin() + std::ptrdiff_t(b), -1);
    }, 64);
    detail::scanConvertTriangles(tris, persp, nearPlane, farPlane, W, H, g.depth.data(),
                                 [&](std::size_t idx, const detail::RasterTriangle& t, float l0, float l1, float l2,
                                     float d) {
                                   float w[3];
                                   detail::rasterFaceWeights(t, persp, l0, l1, l2, d, w);
                                   g.face[idx] = t.face;
                                   g.b1[idx] = w[1];
                                   g.b2[idx] = w[2];
                                 });
  }

  /// True when pixel (x, y) lies inside the surface: its centre and all k x k samples show it
  /// and their depths spread over at most `spread` (no silhouette or occlusion edge).
  static bool interiorPixel(const GBuffer& g, const GBuffer& gc, int x, int y, int W, int SW, int k, float spread) {
    const std::size_t c = std::size_t(y) * std::size_t(W) + std::size_t(x);
    if (gc.face[c] < 0) return false;
    float lo = gc.depth[c], hi = lo;
    for (int sy = 0; sy < k; ++sy)
      for (int sx = 0; sx < k; ++sx) {
        const std::size_t idx = std::size_t(y * k + sy) * std::size_t(SW) + std::size_t(x * k + sx);
        if (g.face[idx] < 0) return false;
        lo = std::min(lo, g.depth[idx]);
        hi = std::max(hi, g.depth[idx]);
      }
    return hi - lo <= spread;
  }

  /// Radiance of sample s into `color`; with `shading`, also the radiance with the uniform
  /// shading albedo. Both are albedo (x) diffuse + specular of the same lighting.
  void shade(Sample& s, bool persp, const Eigen::Vector3d& eye, const Eigen::Vector3d& viewAxis, Eigen::Vector3f& color,
             Eigen::Vector3f* shading) const {
    const Eigen::Index f = s.face;
    const int i0 = F_(f, 0), i1 = F_(f, 1), i2 = F_(f, 2);
    const Eigen::Vector3d p = double(s.w[0]) * V_.row(i0).transpose() + double(s.w[1]) * V_.row(i1).transpose() +
                              double(s.w[2]) * V_.row(i2).transpose();
    const float sign = s.back ? -1.0f : 1.0f;
    Eigen::Vector3f ng = sign * FN_.row(f).transpose();
    Eigen::Vector3f n = s.w[0] * VN_.row(i0).transpose() + s.w[1] * VN_.row(i1).transpose() + s.w[2] * VN_.row(i2).transpose();
    const float nn = n.norm();
    n = nn > 1e-12f ? Eigen::Vector3f(sign * n / nn) : ng;
    if (ng.squaredNorm() == 0) ng = n;
    const Eigen::Vector3d vd = persp ? Eigen::Vector3d((eye - p).normalized()) : Eigen::Vector3d(-viewAxis);
    const Eigen::Vector3f v = vd.cast<float>();
    // Texture coordinates.
    float u = 0, vt = 0;
    if (hasUV()) {
      Eigen::Vector2d uv = Eigen::Vector2d::Zero();
      for (int k = 0; k < 3; ++k) uv += double(s.w[k]) * uvOf(f, k);
      u = float(uv.x());
      vt = float(uv.y());
    }
    // Albedo.
    const Material& mat = scene_.material;
    if (surface_.texture) {
      float t[4] = {0, 0, 0, 0};
      const TextureSampler& T = *surface_.texture;
      T.sample(u, vt, s.lodBase + 0.5f * std::log2(float(T.width()) * float(T.height())), t);
      s.albedo = T.channels() >= 3 ? Eigen::Vector3f(t[0], t[1], t[2]) : Eigen::Vector3f(t[0], t[0], t[0]);
    } else if (surface_.vertexColors.rows() > 0) {
      s.albedo = s.w[0] * surface_.vertexColors.row(i0).transpose() + s.w[1] * surface_.vertexColors.row(i1).transpose() +
                 s.w[2] * surface_.vertexColors.row(i2).transpose();
    } else {
      s.albedo = mat.albedo;
    }
    // Normals per channel.
    const std::size_t nm = surface_.normalMaps.size();
    for (std::size_t c = 0; c < 3; ++c) {
      if (nm == 0 || (nm == 1 && c > 0)) {
        s.n[c] = nm == 0 ? n : s.n[0];
        continue;
      }
      const TextureSampler& M = *surface_.normalMaps[nm == 1 ? 0 : c];
      float t[3];
      // Nearest mip level (bilinear): normals are renormalised anyway, trilinear would double the cost.
      M.sampleLevel(std::size_t(std::max(0.0f, std::round(s.lodBase + nmLodOffset_))), u, vt, t);
      Eigen::Vector3f m(t[0], t[1], t[2]);
      const float mn = m.norm();
      s.n[c] = mn > 1e-12f ? Eigen::Vector3f(sign * m / mn) : n;
    }
    const bool shared = nm <= 1;
    // radiance = albedo (x) diffuse + specular, so another albedo reuses the lighting.
    Eigen::Vector3f diffuse = scene_.ambient, specular = Eigen::Vector3f::Zero();
    const Eigen::Vector3d ngd = ng.cast<double>();
    for (std::size_t li = 0; li < scene_.lights.size(); ++li) {
      const Light& L = scene_.lights[li];
      Eigen::Vector3d ld;
      double dist;
      L.towards(p, ld, dist);
      const Eigen::Vector3f l = ld.cast<float>();
      // Nothing to add when no channel's normal faces the light.
      bool any = false;
      for (int c = 0; c < 3; ++c) any = any || s.n[c].dot(l) > 0;
      if (!any) continue;
      double att = L.attenuation(ld, dist);
      if (att <= 0) continue;
      float vis = 1.0f;
      // With shadows on, a light behind the visible side of the surface (n_g.l <= 0) is blocked
      // by the surface itself, whatever a normal map says.
      if (options_.shadows != ShadowMode::None && !(ngd.dot(ld) > 0)) continue;
      if (options_.shadows == ShadowMode::ShadowMap) vis = shadowMaps_[li].visibility(p, ngd);
      else if (options_.shadows == ShadowMode::RayCast) vis = rayVisibility(L, p, ngd, ld, dist);
      if (vis <= 0) continue;
      const Eigen::Vector3f E = (L.intensity * float(att) * vis) * L.color;
      if (shared) {
        const float nl = s.n[0].dot(l);
        if (nl > 0) {
          diffuse += nl * E;
          specular += specularTerm(mat, s.n[0], l, v) * E;
        }
      } else {
        for (int c = 0; c < 3; ++c) {
          const float nl = s.n[c].dot(l);
          if (!(nl > 0)) continue;
          diffuse(c) += E(c) * nl;
          specular(c) += E(c) * specularTerm(mat, s.n[c], l, v);
        }
      }
    }
    if (scene_.environment) {
      const EnvironmentLight& env = *scene_.environment;
      const float m = mat.brdf == BRDF::Phong ? roughnessOfPhongExponent(mat.shininess) : mat.roughness;
      const auto envTerms = [&](const Eigen::Vector3f& nc, Eigen::Vector3f& e, Eigen::Vector3f& spec) {
        e = env.irradiance(nc);
        spec.setZero();
        const float nv = nc.dot(v);
        if (mat.brdf != BRDF::Lambert && mat.specular > 0 && nv > 0) {
          const Eigen::Vector3f rr = 2.0f * nv * nc - v;
          spec = (mat.specular * detail::schlickF(nv, mat.f0())) * env.specular(rr, m);
        }
      };
      Eigen::Vector3f e, spec;
      if (shared) {
        envTerms(s.n[0], e, spec);
        diffuse += e;
        specular += spec;
      } else {
        for (int c = 0; c < 3; ++c) {
          envTerms(s.n[c], e, spec);
          diffuse(c) += e(c);
          specular(c) += spec(c);
        }
      }
    }
    color = s.albedo.cwiseProduct(diffuse) + specular;
    if (shading) *shading = options_.shadingAlbedo.cwiseProduct(diffuse) + specular;
  }

  PointMatrix<double> V_;
  TriangleMatrix F_;
  RenderSurface surface_;
  RenderScene scene_;
  SceneRenderOptions options_;
  Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> FN_, VN_;
  Eigen::AlignedBox3d bounds_;
  double radius_ = 1;
  std::vector<float> uvArea_;
  float nmLodOffset_ = 0;  // 0.5 log2(texels) of the normal maps
  std::vector<ShadowMap> shadowMaps_;
  std::unique_ptr<BVH<double>> bvh_;
  struct Scratch {
    GBuffer samples, centres;
  };
  mutable Scratch scratch_;
};

}  // namespace morphage
