/// \file rasterizer.hpp
/// A small z-buffer rasterizer so every module can show its results as pictures: perspective or
/// orthographic cameras (camera.hpp), near-plane clipping, perspective-correct interpolation,
/// Lambert shading with a directional light plus ambient, colors from a constant, per-vertex
/// colors, a texture (bilinear), a per-vertex scalar field through the viridis colormap, or the
/// normal direction; optional supersampling; and visibility buffers (depth, face id and
/// barycentrics per pixel) for texture extraction. Output is 8-bit RGB in linear [0, 1] scaled
/// by 255 (no gamma), so shaded values can be checked analytically.
///
/// Coverage follows a top-left style tie rule on pixel centres: two triangles sharing an edge
/// never both cover a pixel centre on it, and a pixel centre is covered when it is inside or on
/// an owned edge. Depth ties go to the lower face index. Results do not depend on thread count.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "morphage/core/colour_map.hpp"
#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/geometry/mesh_arrays.hpp"
#include "morphage/geometry/normals.hpp"
#include "morphage/geometry/triangle_mesh.hpp"
#include "morphage/image/image.hpp"
#include "morphage/render/camera.hpp"

namespace morphage {

/// Where the surface albedo comes from.
enum class ColorSource {
  Auto,          ///< Texture if one is given with UVs, else VertexColors if given, else Uniform
  Uniform,       ///< RenderOptions::baseColor
  VertexColors,  ///< MeshAppearance::vertexColors, interpolated
  Texture,       ///< MeshAppearance::texture sampled at the interpolated UVs (bilinear)
  ScalarField,   ///< MeshAppearance::scalars, interpolated, through viridis
  Normals        ///< 0.5 * (n + 1) of the world-space shading normal, unlit
};

/// Rendering settings.
struct RenderOptions {
  ColorSource colorSource = ColorSource::Auto;
  Eigen::Vector3d background = Eigen::Vector3d(1, 1, 1);  ///< RGB in [0, 1]
  Eigen::Vector3d baseColor = Eigen::Vector3d(0.8, 0.8, 0.8);  ///< albedo for ColorSource::Uniform
  /// Direction from the surface towards the light (need not be unit). In the camera frame
  /// (x right, y up, z towards the viewer) when lightInCameraFrame, else in world coordinates.
  Eigen::Vector3d lightDirection = Eigen::Vector3d(-0.3, 0.4, 1.0);
  bool lightInCameraFrame = true;
  double ambient = 0.25;  ///< intensity = ambient + diffuse * max(0, n . l)
  double diffuse = 0.75;
  bool shade = true;           ///< false: albedo only (unlit)
  bool smoothNormals = true;   ///< interpolate vertex normals (else flat face normals)
  bool cullBackFaces = false;  ///< skip triangles facing away (else both sides are drawn and lit)
  int supersampling = 1;       ///< k: k x k samples per pixel, box-filtered (1..8)
  bool visibilityBuffers = true;  ///< also fill RenderResult::depth / faceId / barycentric
  Eigen::Vector3d missingColor = Eigen::Vector3d(0.5, 0.5, 0.5);  ///< scalar-field NaN color
};

/// Optional per-vertex or per-corner attributes; empty members are unused.
struct MeshAppearance {
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> vertexColors;  ///< #V by 3 RGB in [0, 1]
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> normals;       ///< #V by 3; empty: computed (angle-weighted)
  /// UVs in [0, 1]^2, v = 0 at the bottom row of the texture (OBJ convention): #V by 2 when
  /// uvFaces is empty, else indexed per corner by uvFaces.
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uvs;
  TriangleMatrix uvFaces;                ///< #F by 3 indices into uvs, or empty
  ImageView<const std::uint8_t> texture;  ///< 1, 3 or 4 channels (alpha ignored)
  Eigen::VectorXd scalars;                ///< #V values for ColorSource::ScalarField; NaN = missing
  double scalarMin = std::numeric_limits<double>::quiet_NaN();  ///< colormap range; NaN: data min
  double scalarMax = std::numeric_limits<double>::quiet_NaN();  ///< colormap range; NaN: data max
};

/// A rendered picture and (optionally) its visibility buffers, all width x height.
struct RenderResult {
  Image<std::uint8_t> image;    ///< 3 channels RGB
  Image<float> depth;           ///< 1 channel: camera depth of the visible surface, +inf for background
  Image<std::int32_t> faceId;   ///< 1 channel: visible face index, -1 for background
  Image<float> barycentric;     ///< 2 channels: (w1, w2) of the visible face (w0 = 1 - w1 - w2)
  /// Number of pixels whose centre shows a face (needs visibilityBuffers).
  std::size_t coveredPixels() const {
    std::size_t n = 0;
    for (std::int32_t f : faceId.pixels()) n += f >= 0 ? 1 : 0;
    return n;
  }
};

/// Appearance of a TriangleMesh: its colors, normals and UVs (per vertex or per corner), and
/// `texture` when given (the caller loads mesh.textureFile; the view must outlive rendering).
template <class S>
MeshAppearance appearanceOf(const TriangleMesh<S>& mesh, ImageView<const std::uint8_t> texture = {}) {
  MeshAppearance a;
  if (mesh.hasColors()) a.vertexColors = mesh.colors.template cast<double>();
  if (mesh.hasNormals()) a.normals = mesh.normals.template cast<double>();
  if (mesh.hasUVs()) {
    a.uvs = mesh.uvs.template cast<double>();
    a.uvFaces = mesh.uvFaces;
  }
  a.texture = texture;
  return a;
}

namespace detail {

/// A (clipped) triangle in screen space ready for scan conversion.
struct ScreenTriangle {
  double x[3], y[3];     ///< pixel coordinates of the corners (sample grid)
  double invW[3];        ///< 1 / depth (perspective) or 1 (orthographic)
  double z[3];           ///< camera depth (orthographic interpolation)
  double bary[3][3];     ///< barycentrics of the corners in the original face
  std::int32_t face;
  int x0, x1, y0, y1;    ///< inclusive sample bounding box, clipped to the image
};

/// Per-sample surface record.
struct GBuffer {
  int width = 0, height = 0;
  std::vector<double> depth;
  std::vector<std::int32_t> face;
  std::vector<float> b1, b2;
  void reset(int w, int h) {
    width = w;
    height = h;
    const std::size_t n = std::size_t(w) * std::size_t(h);
    depth.assign(n, std::numeric_limits<double>::infinity());
    face.assign(n, -1);
    b1.assign(n, 0.f);
    b2.assign(n, 0.f);
  }
};

/// Projects and near-clips all faces for `cam` (whose width/height are the sample grid).
inline std::vector<ScreenTriangle> projectTriangles(const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& V,
                                                    const TriangleMatrix& F, const Camera& cam,
                                                    const std::vector<char>& skip) {
  const Eigen::Matrix3d R = cam.rotation();
  const bool persp = cam.projection == Projection::Perspective;
  const double f = cam.focalPixels(), cx = 0.5 * cam.width, cy = 0.5 * cam.height;
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Q(V.rows(), 3);
  for (Eigen::Index i = 0; i < V.rows(); ++i) Q.row(i) = (R * (V.row(i).transpose() - cam.eye)).transpose();

  std::vector<ScreenTriangle> out;
  out.reserve(std::size_t(F.rows()));
  struct ClipVertex {
    Eigen::Vector3d q;
    Eigen::Vector3d b;
  };
  for (Eigen::Index fi = 0; fi < F.rows(); ++fi) {
    if (skip[std::size_t(fi)]) continue;
    ClipVertex in[3];
    for (int k = 0; k < 3; ++k) {
      in[k].q = Q.row(F(fi, k)).transpose();
      in[k].b = Eigen::Vector3d::Unit(k);
    }
    // Sutherland-Hodgman against depth >= near: at most 4 vertices remain.
    ClipVertex poly[4];
    int n = 0;
    const double zn = cam.nearPlane;
    for (int k = 0; k < 3; ++k) {
      const ClipVertex& a = in[k];
      const ClipVertex& b = in[(k + 1) % 3];
      const bool ina = a.q.z() >= zn, inb = b.q.z() >= zn;
      if (ina) poly[n++] = a;
      if (ina != inb) {
        const double t = (zn - a.q.z()) / (b.q.z() - a.q.z());
        poly[n++] = ClipVertex{a.q + t * (b.q - a.q), a.b + t * (b.b - a.b)};
      }
    }
    if (n < 3) continue;
    bool allFar = true;
    for (int k = 0; k < n; ++k) allFar = allFar && poly[k].q.z() > cam.farPlane;
    if (allFar) continue;
    for (int t = 1; t + 1 < n; ++t) {
      ScreenTriangle st;
      const ClipVertex* c[3] = {&poly[0], &poly[t], &poly[t + 1]};
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d& q = c[k]->q;
        const double s = persp ? f / q.z() : f;
        st.x[k] = cx + s * q.x();
        st.y[k] = cy - s * q.y();
        st.invW[k] = persp ? 1.0 / q.z() : 1.0;
        st.z[k] = q.z();
        for (int j = 0; j < 3; ++j) st.bary[k][j] = c[k]->b(j);
      }
      const double area = (st.x[1] - st.x[0]) * (st.y[2] - st.y[0]) - (st.y[1] - st.y[0]) * (st.x[2] - st.x[0]);
      if (!(std::abs(area) > 0.0) || !std::isfinite(area)) continue;
      if (area < 0) {  // one winding for the scan converter
        std::swap(st.x[1], st.x[2]);
        std::swap(st.y[1], st.y[2]);
        std::swap(st.invW[1], st.invW[2]);
        std::swap(st.z[1], st.z[2]);
        for (int j = 0; j < 3; ++j) std::swap(st.bary[1][j], st.bary[2][j]);
      }
      st.face = std::int32_t(fi);
      const double minx = std::min({st.x[0], st.x[1], st.x[2]}), maxx = std::max({st.x[0], st.x[1], st.x[2]});
      const double miny = std::min({st.y[0], st.y[1], st.y[2]}), maxy = std::max({st.y[0], st.y[1], st.y[2]});
      // Sample centres at i + 0.5 inside [min, max].
      // Clamped on both sides before converting: corners just past the near plane can project
      // far outside the int range.
      st.x0 = int(std::min(double(cam.width), std::max(0.0, std::ceil(minx - 0.5))));
      st.x1 = int(std::max(-1.0, std::min(double(cam.width - 1), std::floor(maxx - 0.5))));
      st.y0 = int(std::min(double(cam.height), std::max(0.0, std::ceil(miny - 0.5))));
      st.y1 = int(std::max(-1.0, std::min(double(cam.height - 1), std::floor(maxy - 0.5))));
      if (st.x0 > st.x1 || st.y0 > st.y1) continue;
      out.push_back(st);
    }
  }
  return out;
}

/// Edge ownership for points exactly on an edge (antisymmetric, so shared edges go to one side).
inline bool ownsEdge(double dx, double dy) { return dy > 0 || (dy == 0 && dx < 0); }

/// Scan-converts into the G-buffer; rows are split into bands processed in parallel, each band
/// visiting triangles in order (deterministic).
inline void scanConvert(const std::vector<ScreenTriangle>& tris, bool persp, double nearPlane, double farPlane,
                        GBuffer& g) {
  const int band = 16;
  const int nb = (g.height + band - 1) / band;
  // Triangles per band, in face order (a counting pass, then a fill pass).
  std::vector<std::size_t> start(std::size_t(nb) + 1, 0);
  for (const ScreenTriangle& t : tris)
    for (int b = t.y0 / band; b <= t.y1 / band; ++b) ++start[std::size_t(b) + 1];
  for (int b = 0; b < nb; ++b) start[std::size_t(b) + 1] += start[std::size_t(b)];
  std::vector<std::uint32_t> list(start.back());
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < tris.size(); ++i)
      for (int b = tris[i].y0 / band; b <= tris[i].y1 / band; ++b) list[fill[std::size_t(b)]++] = std::uint32_t(i);
  }
  parallel_for(0, nb, [&](int bi) {
    const int r0 = bi * band, r1 = std::min(g.height, r0 + band) - 1;
    for (std::size_t li = start[std::size_t(bi)]; li < start[std::size_t(bi) + 1]; ++li) {
      const ScreenTriangle& t = tris[list[li]];
      const int y0 = std::max(t.y0, r0), y1 = std::min(t.y1, r1);
      if (y0 > y1) continue;
      const double area = (t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - (t.y[1] - t.y[0]) * (t.x[2] - t.x[0]);
      const double invArea = 1.0 / area;
      bool own[3];
      for (int k = 0; k < 3; ++k) {
        const int a = (k + 1) % 3, b = (k + 2) % 3;  // edge opposite corner k
        own[k] = ownsEdge(t.x[b] - t.x[a], t.y[b] - t.y[a]);
      }
      for (int y = y0; y <= y1; ++y) {
        const double py = y + 0.5;
        for (int x = t.x0; x <= t.x1; ++x) {
          const double px = x + 0.5;
          double e[3];
          bool inside = true;
          for (int k = 0; k < 3 && inside; ++k) {
            const int a = (k + 1) % 3, b = (k + 2) % 3;
            e[k] = (t.x[b] - t.x[a]) * (py - t.y[a]) - (t.y[b] - t.y[a]) * (px - t.x[a]);
            inside = e[k] > 0 || (e[k] == 0 && own[k]);
          }
          if (!inside) continue;
          const double l0 = e[0] * invArea, l1 = e[1] * invArea, l2 = e[2] * invArea;
          double depth, w[3];
          if (persp) {
            const double iw = l0 * t.invW[0] + l1 * t.invW[1] + l2 * t.invW[2];
            depth = 1.0 / iw;
            const double p0 = l0 * t.invW[0] * depth, p1 = l1 * t.invW[1] * depth, p2 = l2 * t.invW[2] * depth;
            for (int j = 0; j < 3; ++j) w[j] = p0 * t.bary[0][j] + p1 * t.bary[1][j] + p2 * t.bary[2][j];
          } else {
            depth = l0 * t.z[0] + l1 * t.z[1] + l2 * t.z[2];
            for (int j = 0; j < 3; ++j) w[j] = l0 * t.bary[0][j] + l1 * t.bary[1][j] + l2 * t.bary[2][j];
          }
          if (depth < nearPlane || depth > farPlane) continue;
          const std::size_t idx = std::size_t(y) * std::size_t(g.width) + std::size_t(x);
          if (depth < g.depth[idx]) {
            g.depth[idx] = depth;
            g.face[idx] = t.face;
            g.b1[idx] = float(w[1]);
            g.b2[idx] = float(w[2]);
          }
        }
      }
    }
  });
}

/// Bilinear texture lookup, clamp-to-edge, v = 0 at the bottom row.
inline Eigen::Vector3d sampleTexture(const ImageView<const std::uint8_t>& tex, double u, double v) {
  const double fx = u * double(tex.width()) - 0.5, fy = (1.0 - v) * double(tex.height()) - 0.5;
  const double x0f = std::floor(fx), y0f = std::floor(fy);
  const double ax = fx - x0f, ay = fy - y0f;
  const auto clampi = [](double i, std::size_t n) {
    return std::size_t(std::min(std::max(i, 0.0), double(n - 1)));
  };
  const std::size_t xs[2] = {clampi(x0f, tex.width()), clampi(x0f + 1, tex.width())};
  const std::size_t ys[2] = {clampi(y0f, tex.height()), clampi(y0f + 1, tex.height())};
  const double wx[2] = {1 - ax, ax}, wy[2] = {1 - ay, ay};
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  const std::size_t ch = tex.channels();
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const double w = wx[i] * wy[j];
      for (int k = 0; k < 3; ++k) c(k) += w * double(tex(xs[i], ys[j], ch >= 3 ? std::size_t(k) : 0));
    }
  return c / 255.0;
}

}  // namespace detail

/// Renders adapted meshes with one camera and one set of options.
class Rasterizer {
public:
  explicit Rasterizer(const Camera& camera, const RenderOptions& options = {}) : camera_(camera), options_(options) {
    camera_.validate();
    if (options_.supersampling < 1 || options_.supersampling > 8)
      throw InvalidArgument("RenderOptions: supersampling must be in 1..8, got " + std::to_string(options_.supersampling));
    if (!options_.background.allFinite() || !options_.baseColor.allFinite() || !options_.lightDirection.allFinite())
      throw InvalidArgument("RenderOptions: colors and light direction must be finite");
    if (!(options_.lightDirection.norm() > 0)) throw InvalidArgument("RenderOptions: light direction is zero");
  }

  const Camera& camera() const noexcept { return camera_; }
  const RenderOptions& options() const noexcept { return options_; }

  /// Renders `mesh` with optional attributes. O(#F + pixels * k^2 * overlap). Throws
  /// InvalidArgument for bad indices, non-finite vertices or attributes of the wrong size.
  template <class M>
  RenderResult render(const M& mesh, const MeshAppearance& appearance = {}) const {
    const auto Vs = validatedVertices(mesh, "Rasterizer::render");
    const auto F = validatedFaces(mesh, std::size_t(Vs.rows()), "Rasterizer::render");
    return renderArrays(Vs.template cast<double>(), F, appearance);
  }

  /// Renders a per-vertex scalar field (e.g. distances) through viridis, shaded by default;
  /// range [minValue, maxValue] (NaN: from the finite data). NaN values show missingColor.
  template <class M>
  RenderResult renderScalarField(const M& mesh, const Eigen::Ref<const Eigen::VectorXd>& values,
                                 double minValue = std::numeric_limits<double>::quiet_NaN(),
                                 double maxValue = std::numeric_limits<double>::quiet_NaN()) const {
    MeshAppearance a;
    a.scalars = values;
    a.scalarMin = minValue;
    a.scalarMax = maxValue;
    RenderOptions o = options_;
    o.colorSource = ColorSource::ScalarField;
    return Rasterizer(camera_, o).render(mesh, a);
  }

private:
  using MatX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

  ColorSource resolveSource(const MeshAppearance& a) const {
    if (options_.colorSource != ColorSource::Auto) return options_.colorSource;
    if (a.uvs.rows() > 0 && !a.texture.empty()) return ColorSource::Texture;
    if (a.vertexColors.rows() > 0) return ColorSource::VertexColors;
    return ColorSource::Uniform;
  }

  void checkAppearance(const MeshAppearance& a, ColorSource src, Eigen::Index nv, Eigen::Index nf) const {
    const auto rows = [](Eigen::Index got, Eigen::Index want, const char* what) {
      if (got != want)
        throw InvalidArgument(std::string("Rasterizer: ") + what + " has " + std::to_string(got) + " rows, expected " +
                              std::to_string(want));
    };
    if (a.normals.rows() > 0) {
      rows(a.normals.rows(), nv, "MeshAppearance::normals");
      morphage::requireFinite(a.normals, "MeshAppearance::normals");
    }
    if (src == ColorSource::VertexColors) {
      rows(a.vertexColors.rows(), nv, "MeshAppearance::vertexColors");
      morphage::requireFinite(a.vertexColors, "MeshAppearance::vertexColors");
    }
    if (src == ColorSource::Texture) {
      if (a.texture.empty()) throw InvalidArgument("Rasterizer: ColorSource::Texture without a texture");
      if (a.texture.channels() != 1 && a.texture.channels() != 3 && a.texture.channels() != 4)
        throw InvalidArgument("Rasterizer: texture must have 1, 3 or 4 channels, got " +
                              std::to_string(a.texture.channels()));
      morphage::requireFinite(a.uvs, "MeshAppearance::uvs");
      if (a.uvFaces.rows() > 0) {
        rows(a.uvFaces.rows(), nf, "MeshAppearance::uvFaces");
        requireIndicesInRange(a.uvFaces, a.uvs.rows(), "Rasterizer: MeshAppearance::uvFaces", "uv face", "uv", "uvs");
      } else {
        rows(a.uvs.rows(), nv, "MeshAppearance::uvs (per vertex)");
      }
    }
    if (src == ColorSource::ScalarField) rows(a.scalars.size(), nv, "MeshAppearance::scalars");
  }

  RenderResult renderArrays(const MatX3& V, const TriangleMatrix& F, const MeshAppearance& a) const {
    const ColorSource src = resolveSource(a);
    checkAppearance(a, src, V.rows(), F.rows());
    const bool persp = camera_.projection == Projection::Perspective;

    // Face normals and facing (used for culling and two-sided lighting).
    const MatX3 FN = faceNormals(V, F);
    MatX3 VN;
    if (a.normals.rows() > 0) {
      VN = a.normals;
    } else if (options_.smoothNormals) {
      VN = vertexNormals(V, F, NormalWeighting::Angle);
    }
    std::vector<char> backFacing(std::size_t(F.rows())), skip(std::size_t(F.rows()), 0);
    const Eigen::Vector3d fwd = camera_.forward();
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Eigen::Vector3d n = FN.row(f).transpose();
      const Eigen::Vector3d toEye = persp ? Eigen::Vector3d(camera_.eye - V.row(F(f, 0)).transpose()) : Eigen::Vector3d(-fwd);
      backFacing[std::size_t(f)] = n.dot(toEye) < 0 ? 1 : 0;
      if (options_.cullBackFaces && backFacing[std::size_t(f)]) skip[std::size_t(f)] = 1;
    }

    // Scalar range.
    double smin = a.scalarMin, smax = a.scalarMax;
    if (src == ColorSource::ScalarField && (std::isnan(smin) || std::isnan(smax))) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (Eigen::Index i = 0; i < a.scalars.size(); ++i)
        if (std::isfinite(a.scalars(i))) {
          lo = std::min(lo, a.scalars(i));
          hi = std::max(hi, a.scalars(i));
        }
      if (std::isnan(smin)) smin = std::isfinite(lo) ? lo : 0.0;
      if (std::isnan(smax)) smax = std::isfinite(hi) ? hi : 1.0;
    }

    Eigen::Vector3d light = options_.lightDirection.normalized();
    if (options_.lightInCameraFrame) light = camera_.rotation().transpose() * Eigen::Vector3d(light.x(), light.y(), -light.z());

    // Shading of one sample.
    const auto shadeSample = [&](std::int32_t f, double w1, double w2) -> Eigen::Vector3d {
      const double w0 = 1.0 - w1 - w2;
      const double w[3] = {w0, w1, w2};
      Eigen::Vector3d n = FN.row(f).transpose();
      if (VN.rows() > 0 && options_.smoothNormals) {
        Eigen::Vector3d s = Eigen::Vector3d::Zero();
        for (int k = 0; k < 3; ++k) s += w[k] * VN.row(F(f, k)).transpose();
        if (s.norm() > 1e-12) n = s.normalized();
      }
      if (n.squaredNorm() == 0) n = -fwd;
      if (backFacing[std::size_t(f)]) n = -n;  // two-sided: light the visible side
      Eigen::Vector3d albedo = options_.baseColor;
      switch (src) {
        case ColorSource::VertexColors:
          albedo.setZero();
          for (int k = 0; k < 3; ++k) albedo += w[k] * a.vertexColors.row(F(f, k)).transpose();
          break;
        case ColorSource::Texture: {
          Eigen::Vector2d uv = Eigen::Vector2d::Zero();
          for (int k = 0; k < 3; ++k)
            uv += w[k] * a.uvs.row(a.uvFaces.rows() > 0 ? a.uvFaces(f, k) : F(f, k)).transpose();
          albedo = detail::sampleTexture(a.texture, uv.x(), uv.y());
          break;
        }
        case ColorSource::ScalarField: {
          double s = 0;
          for (int k = 0; k < 3; ++k) s += w[k] * a.scalars(F(f, k));
          if (!std::isfinite(s)) albedo = options_.missingColor;
          else albedo = viridis(smax > smin ? (s - smin) / (smax - smin) : 0.5);
          break;
        }
        case ColorSource::Normals: {
          // Orientation as stored (not flipped), so the picture shows the mesh's own normals.
          const Eigen::Vector3d m = backFacing[std::size_t(f)] ? Eigen::Vector3d(-n) : n;
          return (0.5 * (m + Eigen::Vector3d::Ones())).cwiseMax(0.0).cwiseMin(1.0);
        }
        default:
          break;
      }
      if (!options_.shade) return albedo.cwiseMax(0.0).cwiseMin(1.0);
      const double intensity = options_.ambient + options_.diffuse * std::max(0.0, n.dot(light));
      return (albedo * intensity).cwiseMax(0.0).cwiseMin(1.0);
    };

    const int W = camera_.width, H = camera_.height, k = options_.supersampling;
    Camera sampleCam = camera_;
    sampleCam.width = W * k;
    sampleCam.height = H * k;
    detail::GBuffer g;
    g.reset(W * k, H * k);
    detail::scanConvert(detail::projectTriangles(V, F, sampleCam, skip), persp, camera_.nearPlane, camera_.farPlane, g);

    RenderResult r;
    r.image = Image<std::uint8_t>(std::size_t(W), std::size_t(H), 3);
    parallel_for(0, H, [&](int y) {
      for (int x = 0; x < W; ++x) {
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (int sy = 0; sy < k; ++sy)
          for (int sx = 0; sx < k; ++sx) {
            const std::size_t idx = std::size_t(y * k + sy) * std::size_t(W * k) + std::size_t(x * k + sx);
            const std::int32_t f = g.face[idx];
            sum += f >= 0 ? shadeSample(f, g.b1[idx], g.b2[idx]) : Eigen::Vector3d(options_.background);
          }
        sum /= double(k * k);
        for (int c = 0; c < 3; ++c)
          r.image(std::size_t(x), std::size_t(y), std::size_t(c)) =
              std::uint8_t(std::lround(std::min(1.0, std::max(0.0, sum(c))) * 255.0));
      }
    });

    if (options_.visibilityBuffers) {
      detail::GBuffer g1;
      if (k == 1) {
        g1 = std::move(g);
      } else {  // pixel-centre samples, exactly as an unsupersampled render would see them
        g1.reset(W, H);
        detail::scanConvert(detail::projectTriangles(V, F, camera_, skip), persp, camera_.nearPlane,
                            camera_.farPlane, g1);
      }
      r.depth = Image<float>(std::size_t(W), std::size_t(H), 1);
      r.faceId = Image<std::int32_t>(std::size_t(W), std::size_t(H), 1);
      r.barycentric = Image<float>(std::size_t(W), std::size_t(H), 2);
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
          const std::size_t idx = std::size_t(y) * std::size_t(W) + std::size_t(x);
          r.depth(std::size_t(x), std::size_t(y)) =
              g1.face[idx] >= 0 ? float(g1.depth[idx]) : std::numeric_limits<float>::infinity();
          r.faceId(std::size_t(x), std::size_t(y)) = g1.face[idx];
          r.barycentric(std::size_t(x), std::size_t(y), 0) = g1.b1[idx];
          r.barycentric(std::size_t(x), std::size_t(y), 1) = g1.b2[idx];
        }
    }
    return r;
  }

  Camera camera_;
  RenderOptions options_;
};

/// One-call rendering: `Rasterizer(camera, options).render(mesh, appearance)`.
template <class M>
RenderResult renderMesh(const M& mesh, const Camera& camera, const RenderOptions& options = {},
                        const MeshAppearance& appearance = {}) {
  return Rasterizer(camera, options).render(mesh, appearance);
}

/// One-call scalar-field rendering (distance maps and the like), see Rasterizer::renderScalarField.
template <class M>
RenderResult renderScalarField(const M& mesh, const Camera& camera, const Eigen::Ref<const Eigen::VectorXd>& values,
                               const RenderOptions& options = {},
                               double minValue = std::numeric_limits<double>::quiet_NaN(),
                               double maxValue = std::numeric_limits<double>::quiet_NaN()) {
  return Rasterizer(camera, options).renderScalarField(mesh, values, minValue, maxValue);
}

}  // namespace morphage
