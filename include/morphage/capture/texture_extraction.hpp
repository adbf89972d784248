/// \file texture_extraction.hpp
/// Texture extraction from calibrated photos (thesis 2.5, 2.5.1): for every camera and every
/// texel of a geometry map,
///
/// 1. **visibility** by ray casting (geometry/bvh.hpp) from the texel's 3D point towards the
///    camera centre: visible when the point is in front of the camera, projects into the photo,
///    faces the camera (cosine between its vertex normal and the direction to the camera above
///    `minCosine`) and no triangle lies in between;
/// 2. **backward projection**: the texel's point is projected into the photo (camera_model.hpp,
///    OpenCV pixel convention) and the photo sampled bilinearly or bicubically (Catmull-Rom). The
///    taps are depth-tested against a depth buffer of the mesh seen from the camera, so a tap
///    that shows another surface (an occluder's edge, the background) never contributes: the
///    remaining taps are renormalised;
/// 3. **blend weights**: cos(angle between normal and camera direction)^angleExponent times the
///    offset negative Gaussian 1 - exp(-d^2 / 2 borderSigma^2) of the distance d (texels,
///    image/distance_transform.hpp) to the nearest covered texel the camera does not see;
/// 4. **normalised blending** of all cameras, sum_c w_c colour_c / sum_c w_c;
/// 5. **push-pull** hole filling (image/push_pull.hpp) of the covered and uncovered texels no
///    camera saw (optional), and per-vertex colours sampled from the texture.
///
/// Texture-space maps store row 0 at v = 1 (geometry_map.hpp). Colours are floats in [0, 1]
/// (8-bit photos / 255, 16-bit / 65535, float photos as they are).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "morphage/capture/camera_model.hpp"
#include "morphage/capture/geometry_map.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/parallel_progress.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/geometry/bvh.hpp"
#include "morphage/geometry/mesh_arrays.hpp"
#include "morphage/geometry/triangle_mesh.hpp"
#include "morphage/geometry/triangle_rasterizer.hpp"
#include "morphage/image/distance_transform.hpp"
#include "morphage/image/image.hpp"
#include "morphage/image/push_pull.hpp"
#include "morphage/traits/image_traits.hpp"

namespace morphage {

enum class TextureSampling { Bilinear, Bicubic };

struct TextureExtractionOptions {
  TextureSampling sampling = TextureSampling::Bilinear;
  double borderSigma = 6.0;     ///< texels: Gaussian falloff of the weight towards a visibility border
  double angleExponent = 1.0;   ///< weight = cos^angleExponent
  double minCosine = 0.15;      ///< texels seen at a grazing angle (cos below this) are not used
  double rayOffset = 1e-4;      ///< visibility rays start this far (times the mesh's bounding-box diagonal) off the surface
  double depthTolerance = 0.01; ///< relative depth slack of the tap depth test (plus 3 pixel footprints / cos)
  bool depthTestTaps = true;    ///< discard taps that show another surface (see the file comment)
  bool fillHoles = true;        ///< push-pull the texels no camera saw
};

/// What one camera contributes: its colour where it sees the texel (0 elsewhere), the
/// visibility mask and the cosine of the view angle.
struct CameraTexture {
  Image<float> color;          ///< W x H x C, unblended (the radiance map photometric stereo takes)
  Image<std::uint8_t> visible; ///< W x H: 1 where the camera sees the texel and a tap survived
  Image<float> cosine;         ///< W x H: cosine between the vertex normal and the direction to the camera
  std::size_t visibleTexels = 0;
};

struct TextureExtractionResult {
  Image<float> texture;               ///< W x H x C, in [0, 1]
  Image<std::uint8_t> seen;           ///< W x H: 255 where at least one camera contributed
  std::vector<Image<float>> weights;  ///< per camera W x H: its normalised blend weight
  std::vector<std::size_t> visibleTexels;  ///< per camera
  std::size_t coveredTexels = 0, seenTexels = 0, filledTexels = 0;
};

namespace detail {

template <class P>
constexpr float texValueScale() {
  if constexpr (std::is_same<P, std::uint8_t>::value) return 1.f / 255.f;
  else if constexpr (std::is_same<P, std::uint16_t>::value) return 1.f / 65535.f;
  else return 1.f;
}

/// Camera depth of the nearest surface at every pixel (+inf where none): the mesh rasterised in
/// the photo with its vertices projected through the camera model (distortion included).
inline Image<float> texDepthBuffer(const CameraModel& cam, const PointMatrix<double>& V, const TriangleMatrix& F) {
  const int W = cam.width(), H = cam.height();
  Image<float> z(std::size_t(W), std::size_t(H), 1, std::numeric_limits<float>::infinity());
  std::vector<Eigen::Vector2d> uv(std::size_t(V.rows()));
  std::vector<double> depth(std::size_t(V.rows()));
  std::vector<char> ok(std::size_t(V.rows()));
  parallel_for<Eigen::Index>(0, V.rows(), [&](Eigen::Index i) {
    const Eigen::Vector3d x = V.row(i).transpose();
    ok[std::size_t(i)] = cam.tryProject(x, uv[std::size_t(i)]) ? 1 : 0;
    depth[std::size_t(i)] = cam.depth(x);
  }, Eigen::Index(256));
  const int bands = std::max(1, std::min(H, 64));
  parallel_for<int>(0, bands, [&](int b) {
    const int r0 = int((long long)H * b / bands), r1 = int((long long)H * (b + 1) / bands);
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const std::size_t a = std::size_t(F(f, 0)), bb = std::size_t(F(f, 1)), c = std::size_t(F(f, 2));
      if (!ok[a] || !ok[bb] || !ok[c]) continue;
      const double ymin = std::min({uv[a].y(), uv[bb].y(), uv[c].y()}), ymax = std::max({uv[a].y(), uv[bb].y(), uv[c].y()});
      if (ymax < r0 - 1 || ymin > r1) continue;
      const double ia = 1.0 / depth[a], ib = 1.0 / depth[bb], ic = 1.0 / depth[c];
      rasterizeTriangle(uv[a], uv[bb], uv[c], W, r0, r1, [&](int x, int y, double b0, double b1, double b2) {
        const float d = float(1.0 / (b0 * ia + b1 * ib + b2 * ic));  // perspective-correct depth
        float& zz = z(std::size_t(x), std::size_t(y));
        if (d < zz) zz = d;
      });
    }
  });
  return z;
}

inline double texCubic(double t, int k) {  // Catmull-Rom weights for taps -1, 0, 1, 2
  const double t2 = t * t, t3 = t2 * t;
  switch (k) {
    case 0: return 0.5 * (-t3 + 2 * t2 - t);
    case 1: return 0.5 * (3 * t3 - 5 * t2 + 2);
    case 2: return 0.5 * (-3 * t3 + 4 * t2 + t);
    default: return 0.5 * (t3 - t2);
  }
}

}  // namespace detail

/// The texture-space view of one camera (steps 1-2): visibility, cosine and the sampled colour
/// of every covered texel. `V`, `F` are the mesh the geometry map was made from (for the depth
/// buffer), `bvh` its BVH. `Img` is any image type with image_traits (1-4 channels).
template <class Img, class GS>
CameraTexture cameraTexture(const GeometryMap<GS>& gm, const PointMatrix<double>& V, const TriangleMatrix& F, const BVH<double>& bvh,
                            const CameraModel& cam, const Img& photo, const TextureExtractionOptions& opt = {},
                            const ProgressCallback& progress = {}) {
  check_image<Img>();
  const auto view = makeView(photo);
  using P = std::remove_const_t<std::remove_pointer_t<decltype(view.data())>>;
  const float scale = detail::texValueScale<P>();
  if (view.width() != std::size_t(cam.width()) || view.height() != std::size_t(cam.height()))
    throw InvalidArgument("cameraTexture: the photo of camera '" + cam.name() + "' is " + std::to_string(view.width()) + "x" +
                          std::to_string(view.height()) + ", the camera is " + std::to_string(cam.width()) + "x" +
                          std::to_string(cam.height()));
  require(view.channels() >= 1 && view.channels() <= 4, "cameraTexture: photos need 1-4 channels");
  const std::size_t W = gm.mask.width(), H = gm.mask.height(), C = view.channels();
  const int PW = cam.width(), PH = cam.height();
  CameraTexture out;
  out.color = Image<float>(W, H, C, 0.f);
  out.visible = Image<std::uint8_t>(W, H, 1, 0);
  out.cosine = Image<float>(W, H, 1, 0.f);
  const Eigen::AlignedBox<double, 3> box = bvh.bounds();
  const double diag = box.isEmpty() ? 1.0 : (box.max() - box.min()).norm();
  const double eps = opt.rayOffset * diag;
  const Eigen::Vector3d centre = cam.center();
  Image<float> zbuf;
  double anglePerPixel = 0;
  if (opt.depthTestTaps) {
    zbuf = detail::texDepthBuffer(cam, V, F);
    const CameraRay r0 = cam.tryRay(Eigen::Vector2d(0.5 * PW, 0.5 * PH)), r1 = cam.tryRay(Eigen::Vector2d(0.5 * PW + 1, 0.5 * PH));
    anglePerPixel = std::acos(std::min(1.0, r0.direction.dot(r1.direction)));
  }
  const bool cubic = opt.sampling == TextureSampling::Bicubic;
  ParallelProgress rows(progress, "texture: camera " + cam.name(), H);
  std::atomic<std::size_t> count{0};
  parallel_for<std::size_t>(0, H, [&](std::size_t y) {
    std::size_t local = 0;
    float acc[4];
    for (std::size_t x = 0; x < W; ++x) {
      if (!gm.mask(x, y)) continue;
      const Eigen::Vector3d p(double(gm.positions(x, y, 0)), double(gm.positions(x, y, 1)), double(gm.positions(x, y, 2)));
      const Eigen::Vector3d n(double(gm.normals(x, y, 0)), double(gm.normals(x, y, 1)), double(gm.normals(x, y, 2)));
      Eigen::Vector3d toCam = centre - p;
      const double dist = toCam.norm();
      if (!(dist > 0)) continue;
      toCam /= dist;
      const double cosine = n.dot(toCam);
      if (!(cosine > opt.minCosine)) continue;
      Eigen::Vector2d uv;
      if (!cam.tryProject(p, uv) || !cam.inImage(uv)) continue;
      Ray<double> ray;
      ray.origin = p + eps * toCam;
      ray.direction = toCam;
      ray.tMin = 0;
      ray.tMax = dist - 2 * eps;
      if (bvh.occluded(ray)) continue;
      // taps
      const double depth = cam.depth(p);
      const double tol = opt.depthTolerance * depth + 3.0 * depth * anglePerPixel / std::max(cosine, 0.05);
      const int x0 = int(std::floor(uv.x())) - (cubic ? 1 : 0), y0 = int(std::floor(uv.y())) - (cubic ? 1 : 0);
      const double tx = uv.x() - std::floor(uv.x()), ty = uv.y() - std::floor(uv.y());
      const int taps = cubic ? 4 : 2;
      double wsum = 0;
      for (std::size_t c = 0; c < C; ++c) acc[c] = 0;
      for (int j = 0; j < taps; ++j) {
        const int py = std::min(std::max(y0 + j, 0), PH - 1);
        const double wy = cubic ? detail::texCubic(ty, j) : (j ? ty : 1 - ty);
        for (int i = 0; i < taps; ++i) {
          const int px = std::min(std::max(x0 + i, 0), PW - 1);
          const double w = wy * (cubic ? detail::texCubic(tx, i) : (i ? tx : 1 - tx));
          if (w == 0) continue;
          if (opt.depthTestTaps && !(std::abs(double(zbuf(std::size_t(px), std::size_t(py))) - depth) <= tol)) continue;
          wsum += w;
          const auto* pix = view.row(std::size_t(py)) + std::size_t(px) * C;
          for (std::size_t c = 0; c < C; ++c) acc[c] += float(w) * float(pix[c]);
        }
      }
      if (!(wsum > 0.25)) continue;  // (almost) every tap shows another surface
      for (std::size_t c = 0; c < C; ++c) {
        const float val = acc[c] / float(wsum) * scale;
        out.color(x, y, c) = std::is_integral<P>::value ? std::min(1.f, std::max(0.f, val)) : val;
      }
      out.visible(x, y) = 1;
      out.cosine(x, y) = float(cosine);
      ++local;
    }
    count += local;
    rows.tick();
  }, std::size_t(4));
  rows.finish();
  out.visibleTexels = count;
  return out;
}

/// The whole extraction (steps 1-5) of a mesh (V, F with the UVs the geometry map `gm` was made
/// with) from one photo per camera. Throws InvalidArgument when the numbers of cameras and
/// photos differ, photos disagree in channels or size, or no camera sees any texel.
template <class Img, class GS>
TextureExtractionResult extractTexture(const GeometryMap<GS>& gm, const PointMatrix<double>& V, const TriangleMatrix& F,
                                       const std::vector<CameraModel>& cameras, const std::vector<const Img*>& photos,
                                       const TextureExtractionOptions& opt = {}, const ProgressCallback& progress = {}) {
  require(!cameras.empty(), "extractTexture: no cameras");
  require(cameras.size() == photos.size(), "extractTexture: " + std::to_string(cameras.size()) + " cameras but " +
                                               std::to_string(photos.size()) + " photos");
  require(opt.borderSigma > 0 && opt.angleExponent >= 0, "extractTexture: borderSigma must be > 0 and angleExponent >= 0");
  const std::size_t W = gm.mask.width(), H = gm.mask.height();
  const BVH<double> bvh(V, F);
  std::vector<CameraTexture> views;
  std::size_t C = 0;
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    require(photos[k] != nullptr, "extractTexture: photo " + std::to_string(k) + " is null");
    views.push_back(cameraTexture(gm, V, F, bvh, cameras[k], *photos[k], opt, progress));
    if (k == 0) C = views[0].color.channels();
    if (views[k].color.channels() != C)
      throw InvalidArgument("extractTexture: the photo of camera '" + cameras[k].name() + "' has " +
                            std::to_string(views[k].color.channels()) + " channels, the first has " + std::to_string(C));
  }
  TextureExtractionResult r;
  r.texture = Image<float>(W, H, C, 0.f);
  r.seen = Image<std::uint8_t>(W, H, 1, 0);
  Image<float> wsum(W, H, 1, 0.f);
  const double s2 = 2 * opt.borderSigma * opt.borderSigma;
  for (std::size_t k = 0; k < views.size(); ++k) {
    const CameraTexture& v = views[k];
    r.visibleTexels.push_back(v.visibleTexels);
    // distance to the nearest covered texel this camera does not see
    Image<std::uint8_t> sites(W, H, 1, 0);
    for (std::size_t t = 0; t < W * H; ++t) sites.pixels()[t] = gm.mask.pixels()[t] && !v.visible.pixels()[t] ? 1 : 0;
    const Image<double> d2 = squaredDistanceTransform(ImageView<const std::uint8_t>(sites.view()));
    Image<float> w(W, H, 1, 0.f);
    for (std::size_t t = 0; t < W * H; ++t) {
      if (!v.visible.pixels()[t]) continue;
      const double border = std::isfinite(d2.pixels()[t]) ? 1.0 - std::exp(-d2.pixels()[t] / s2) : 1.0;
      w.pixels()[t] = float(std::pow(double(v.cosine.pixels()[t]), opt.angleExponent) * border);
      wsum.pixels()[t] += w.pixels()[t];
      for (std::size_t c = 0; c < C; ++c) r.texture.pixels()[t * C + c] += w.pixels()[t] * v.color.pixels()[t * C + c];
    }
    r.weights.push_back(std::move(w));
  }
  for (std::size_t t = 0; t < W * H; ++t) {
    if (gm.mask.pixels()[t]) ++r.coveredTexels;
    if (!(wsum.pixels()[t] > 0)) continue;
    r.seen.pixels()[t] = 255;
    ++r.seenTexels;
    for (std::size_t c = 0; c < C; ++c) r.texture.pixels()[t * C + c] /= wsum.pixels()[t];
    for (auto& w : r.weights) w.pixels()[t] /= wsum.pixels()[t];
  }
  if (r.seenTexels == 0) {
    std::string names;
    for (const auto& c : cameras) names += (names.empty() ? "'" : ", '") + c.name() + "'";
    throw InvalidArgument("extractTexture: no camera (" + names + ") sees any of the " + std::to_string(r.coveredTexels) +
                          " covered texels (check the cameras' poses and the mesh's units)");
  }
  if (opt.fillHoles) {
    r.filledTexels = W * H - r.seenTexels;
    pushPullFill(r.texture.view(), ImageView<const std::uint8_t>(r.seen.view()), progress);
  }
  return r;
}

/// Per-vertex colours (#V x C) sampled bilinearly from a texture (row 0 at v = 1) at the
/// vertices' UVs: per-vertex UVs directly, per-corner UVs (uvFaces) averaged over the corners
/// of each vertex.
template <class S>
Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> vertexColorsFromTexture(const TriangleMesh<S>& mesh,
                                                                                                const Image<float>& texture) {
  require(mesh.hasUVs(), "vertexColorsFromTexture: the mesh has no texture coordinates");
  require(!texture.empty(), "vertexColorsFromTexture: empty texture");
  const std::size_t W = texture.width(), H = texture.height(), C = texture.channels();
  auto sample = [&](double u, double v, Eigen::Index row, Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& out) {
    const Eigen::Vector2d p = uvToRaster(u, v, int(W), int(H));
    const double fx = std::min(std::max(p.x(), 0.0), double(W - 1)), fy = std::min(std::max(p.y(), 0.0), double(H - 1));
    const std::size_t x0 = std::size_t(fx), y0 = std::size_t(fy), x1 = std::min(x0 + 1, W - 1), y1 = std::min(y0 + 1, H - 1);
    const double tx = fx - double(x0), ty = fy - double(y0);
    for (std::size_t c = 0; c < C; ++c)
      out(row, Eigen::Index(c)) += (1 - ty) * ((1 - tx) * texture(x0, y0, c) + tx * texture(x1, y0, c)) +
                                   ty * ((1 - tx) * texture(x0, y1, c) + tx * texture(x1, y1, c));
  };
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> out =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>::Zero(mesh.vertices.rows(), Eigen::Index(C));
  if (mesh.hasPerVertexUVs()) {
    for (Eigen::Index i = 0; i < mesh.vertices.rows(); ++i) sample(double(mesh.uvs(i, 0)), double(mesh.uvs(i, 1)), i, out);
    return out;
  }
  std::vector<int> n(std::size_t(mesh.vertices.rows()), 0);
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Index vi = mesh.faces(f, k), ti = mesh.uvFaces(f, k);
      sample(double(mesh.uvs(ti, 0)), double(mesh.uvs(ti, 1)), vi, out);
      ++n[std::size_t(vi)];
    }
  for (Eigen::Index i = 0; i < out.rows(); ++i)
    if (n[std::size_t(i)]) out.row(i) /= double(n[std::size_t(i)]);
  return out;
}

}  // namespace morphage
