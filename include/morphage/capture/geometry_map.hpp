/// \file geometry_map.hpp
/// Geometry maps: a mesh with texture coordinates rasterised into its UV domain (thesis 2.5 step
/// 2, Figure 2.13b; 5.7.1), the normal map of a geometry map by finite differences (eq. 5.16) and
/// the displacement between a refined and a smoothed geometry map along the smoothed normals
/// (5.5.2).
///
/// **Texture-space convention:** a W x H map stores row 0 at v = 1 (the OBJ image convention);
/// texel (x, y) is sampled at its centre, uv = ((x + 0.5) / W, 1 - (y + 0.5) / H)
/// (`texelCenterUV`); in raster coordinates the triangles are scan converted with the top-left
/// fill rule of geometry/triangle_rasterizer.hpp, so texels on a shared UV edge belong to exactly
/// one triangle.
///
/// **Storage:** `Image<Scalar>` with interleaved channels, `img(x, y, c)`, row-major by y, which
/// is the layout of an H x W x C NumPy array. Texels no triangle covers hold zeros, a
/// triangle id of -1 and mask 0; no NaN is ever stored. Consumers that read a geometry map from a
/// file call `validateGeometryMap` first, which rejects NaN/Inf with the texel named.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/core/parallel_progress.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/geometry/mesh_arrays.hpp"
#include "morphage/geometry/normals.hpp"
#include "morphage/geometry/triangle_mesh.hpp"
#include "morphage/geometry/triangle_rasterizer.hpp"
#include "morphage/image/image.hpp"

namespace morphage {

/// Options of computeGeometryMap.
struct GeometryMapOptions {
  bool barycentrics = false;  ///< also fill GeometryMap::barycentrics (3 channels)
  ProgressCallback progress;  ///< stage "geometry map", one unit per band of rows; false cancels
};

/// A mesh rasterised into its UV domain. All images are width x height.
template <class Scalar = float>
struct GeometryMap {
  Image<Scalar> positions;           ///< 3 channels: interpolated 3D position, 0 where uncovered
  Image<Scalar> normals;             ///< 3 channels: interpolated vertex normal, renormalised; 0 where uncovered
  Image<std::int32_t> triangleIds;   ///< 1 channel: triangle covering the texel centre, -1 where uncovered
  Image<Scalar> barycentrics;        ///< 3 channels, barycentrics in triangleIds' triangle (only if asked)
  Image<std::uint8_t> mask;          ///< 1 channel: 255 where covered, 0 elsewhere
  std::size_t coveredTexels = 0;     ///< texels with mask 255
  std::size_t overlappingTexels = 0; ///< texels covered by more than one triangle (overlapping UVs);
                                     ///< the lowest triangle id wins

  int width() const noexcept { return int(mask.width()); }
  int height() const noexcept { return int(mask.height()); }
  bool covered(int x, int y) const { return mask(std::size_t(x), std::size_t(y)) != 0; }
  Eigen::Matrix<Scalar, 3, 1> position(int x, int y) const {
    return {positions(x, y, 0), positions(x, y, 1), positions(x, y, 2)};
  }
  Eigen::Matrix<Scalar, 3, 1> normal(int x, int y) const { return {normals(x, y, 0), normals(x, y, 1), normals(x, y, 2)}; }
};

namespace detail {

template <class Scalar>
GeometryMap<Scalar> geometryMapOf(const PointMatrix<double>& V, const TriangleMatrix& F,
                                  const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>& UV,
                                  const TriangleMatrix& FUV, const PointMatrix<double>& N, int width, int height,
                                  const GeometryMapOptions& opt) {
  require(width >= 1 && height >= 1 && double(width) * double(height) <= double(1 << 30),
          "computeGeometryMap: size must be >= 1 and at most 2^30 texels, got " + std::to_string(width) + " x " +
              std::to_string(height));
  const std::size_t W = std::size_t(width), H = std::size_t(height);
  GeometryMap<Scalar> g;
  g.positions = Image<Scalar>(W, H, 3, Scalar(0));
  g.normals = Image<Scalar>(W, H, 3, Scalar(0));
  g.triangleIds = Image<std::int32_t>(W, H, 1, -1);
  g.mask = Image<std::uint8_t>(W, H, 1, 0);
  if (opt.barycentrics) g.barycentrics = Image<Scalar>(W, H, 3, Scalar(0));
  const Eigen::Index nf = F.rows();
  // Raster corners of every triangle and their row range.
  std::vector<Eigen::Vector2d> P(std::size_t(3 * nf));
  const int band = 32;
  const int nbands = (height + band - 1) / band;
  std::vector<std::vector<std::int32_t>> buckets(static_cast<std::size_t>(nbands));
  for (Eigen::Index f = 0; f < nf; ++f) {
    double lo = 1e300, hi = -1e300;
    bool finite = true;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Index t = FUV.rows() ? FUV(f, k) : F(f, k);
      const Eigen::Vector2d p = uvToRaster(UV(t, 0), UV(t, 1), width, height);
      P[std::size_t(3 * f + k)] = p;
      finite = finite && p.allFinite();
      lo = std::min(lo, p.y());
      hi = std::max(hi, p.y());
    }
    if (!finite || hi < 0 || lo > height - 1) continue;
    const int b0 = std::max(0, int(std::floor(std::max(lo, 0.0))) / band);
    const int b1 = std::min(nbands - 1, int(std::ceil(std::min(hi, double(height - 1)))) / band);
    for (int b = b0; b <= b1; ++b) buckets[std::size_t(b)].push_back(std::int32_t(f));
  }
  std::vector<std::size_t> coveredIn(static_cast<std::size_t>(nbands), 0), overlapIn(static_cast<std::size_t>(nbands), 0);
  reportProgress(opt.progress, "geometry map", 0, std::size_t(nbands));
  ParallelProgress bandsDone(opt.progress, "geometry map", std::size_t(nbands));
  parallel_for<int>(0, nbands, [&](int b) {
    const int r0 = b * band, r1 = std::min(height, r0 + band);
    for (const std::int32_t f : buckets[std::size_t(b)]) {
      const Eigen::Vector2d& p0 = P[std::size_t(3 * f)];
      const Eigen::Vector2d& p1 = P[std::size_t(3 * f + 1)];
      const Eigen::Vector2d& p2 = P[std::size_t(3 * f + 2)];
      const Eigen::Vector3d v0 = V.row(F(f, 0)).transpose(), v1 = V.row(F(f, 1)).transpose(),
                            v2 = V.row(F(f, 2)).transpose();
      const Eigen::Vector3d n0 = N.row(F(f, 0)).transpose(), n1 = N.row(F(f, 1)).transpose(),
                            n2 = N.row(F(f, 2)).transpose();
      rasterizeTriangle(p0, p1, p2, width, r0, r1, [&](int x, int y, double b0, double b1, double b2) {
        const std::size_t t = std::size_t(y) * W + std::size_t(x);
        std::int32_t& id = g.triangleIds.data()[t];
        if (id >= 0) {
          ++overlapIn[std::size_t(b)];
          return;
        }
        id = f;
        g.mask.data()[t] = 255;
        ++coveredIn[std::size_t(b)];
        const Eigen::Vector3d pos = b0 * v0 + b1 * v1 + b2 * v2;
        Eigen::Vector3d nrm = b0 * n0 + b1 * n1 + b2 * n2;
        const double len = nrm.norm();
        if (len > 0) nrm /= len;
        Scalar* P3 = g.positions.data() + 3 * t;
        Scalar* N3 = g.normals.data() + 3 * t;
        for (int c = 0; c < 3; ++c) {
          P3[c] = Scalar(pos(c));
          N3[c] = Scalar(nrm(c));
        }
        if (opt.barycentrics) {
          Scalar* B3 = g.barycentrics.data() + 3 * t;
          B3[0] = Scalar(b0);
          B3[1] = Scalar(b1);
          B3[2] = Scalar(b2);
        }
      });
    }
    bandsDone.tick();
  });
  bandsDone.finish();
  for (int b = 0; b < nbands; ++b) {
    g.coveredTexels += coveredIn[std::size_t(b)];
    g.overlappingTexels += overlapIn[std::size_t(b)];
  }
  return g;
}

}  // namespace detail

/// Rasterises mesh `V`, `F` (#V x 3, #F x 3) with texture coordinates `UV` into a
/// width x height geometry map. `FUV` is #F x 3 indices into UV rows (per-corner UVs, seams
/// allowed) or empty (UV is #V x 2, per vertex). `N` is #V x 3 vertex normals or empty (then
/// angle-weighted vertex normals are computed). UVs outside [0, 1]^2 are clipped. Throws
/// InvalidArgument for mismatched sizes, out-of-range indices or non-finite input.
template <class Scalar = float, class DV, class DF, class DUV, class DFUV, class DN>
GeometryMap<Scalar> computeGeometryMap(const Eigen::MatrixBase<DV>& V, const Eigen::MatrixBase<DF>& F,
                                       const Eigen::MatrixBase<DUV>& UV, const Eigen::MatrixBase<DFUV>& FUV,
                                       const Eigen::MatrixBase<DN>& N, int width, int height,
                                       const GeometryMapOptions& options = {}) {
  const std::string what = "computeGeometryMap";
  const PointMatrix<double> Vd = validatedPoints(V, what + " vertices").template cast<double>();
  const TriangleMatrix Fi = validatedTriangles(F, Vd.rows(), what);
  require(UV.cols() == 2, what + ": UVs must be N x 2, got " + std::to_string(UV.rows()) + " x " + std::to_string(UV.cols()));
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> UVd = UV.template cast<double>();
  requireFinite(UVd, what + " UVs");
  TriangleMatrix FUVi;
  if (FUV.size() > 0) {
    require(FUV.rows() == Fi.rows() && FUV.cols() == 3, what + ": uv faces must be #F x 3 (" + std::to_string(Fi.rows()) +
                                                            " x 3), got " + std::to_string(FUV.rows()) + " x " +
                                                            std::to_string(FUV.cols()));
    FUVi = FUV.template cast<std::int32_t>();
    requireIndicesInRange(FUVi, UVd.rows(), what, "uv face", "uv", "uvs");
  } else {
    require(UVd.rows() == Vd.rows(), what + ": per-vertex UVs must have one row per vertex (" + std::to_string(Vd.rows()) +
                                         "), got " + std::to_string(UVd.rows()));
  }
  PointMatrix<double> Nd;
  if (N.size() > 0) {
    require(N.rows() == Vd.rows() && N.cols() == 3, what + ": normals must be #V x 3 (" + std::to_string(Vd.rows()) +
                                                        " x 3), got " + std::to_string(N.rows()) + " x " +
                                                        std::to_string(N.cols()));
    Nd = N.template cast<double>();
    requireFinite(Nd, what + " normals");
  } else {
    Nd = detail::vertexNormalsOf(Vd, Fi, NormalWeighting::Angle, nullptr);
  }
  return detail::geometryMapOf<Scalar>(Vd, Fi, UVd, FUVi, Nd, width, height, options);
}

/// Geometry map of a TriangleMesh (per-vertex or per-corner UVs; its normals when present,
/// angle-weighted vertex normals otherwise). Throws InvalidArgument when the mesh has no UVs.
template <class Scalar = float, class S>
GeometryMap<Scalar> computeGeometryMap(const TriangleMesh<S>& mesh, int width, int height,
                                       const GeometryMapOptions& options = {}) {
  mesh.validate("computeGeometryMap mesh");
  require(mesh.hasUVs(), "computeGeometryMap: the mesh has no texture coordinates (give it UVs, e.g. `morphage uv`)");
  const PointMatrix<S> noNormals;
  return computeGeometryMap<Scalar>(mesh.vertices, mesh.faces, mesh.uvs, mesh.uvFaces,
                                    mesh.hasNormals() ? mesh.normals : noNormals, width, height, options);
}

/// Throws InvalidArgument when a geometry map (positions, or any image whose channels come in
/// groups of 3) is unusable: empty, channels not a multiple of 3, or a NaN/Inf value; the message
/// names `what` (e.g. the file), the texel (x, y) and the channel. When `mask` is given it must
/// have the same width and height and one channel.
template <class T>
void validateGeometryMap(ImageView<const T> positions, const std::string& what,
                         const ImageView<const std::uint8_t>* mask = nullptr) {
  require(!positions.empty(), what + ": the geometry map is empty");
  require(positions.channels() >= 3 && positions.channels() % 3 == 0,
          what + ": a geometry map has 3 values (x, y, z) per texel (or 3 per colour channel), got " +
              std::to_string(positions.channels()) + " channels");
  if (mask) {
    require(mask->width() == positions.width() && mask->height() == positions.height() && mask->channels() == 1,
            what + ": the mask is " + std::to_string(mask->width()) + " x " + std::to_string(mask->height()) + " x " +
                std::to_string(mask->channels()) + ", expected " + std::to_string(positions.width()) + " x " +
                std::to_string(positions.height()) + " x 1");
  }
  for (std::size_t y = 0; y < positions.height(); ++y)
    for (std::size_t x = 0; x < positions.width(); ++x)
      for (std::size_t c = 0; c < positions.channels(); ++c)
        if (!std::isfinite(double(positions(x, y, c))))
          throw InvalidArgument(what + ": non-finite value (" + std::to_string(double(positions(x, y, c))) +
                                ") at texel (x " + std::to_string(x) + ", y " + std::to_string(y) + ") channel " +
                                std::to_string(c) + "; geometry maps must be finite everywhere (mark uncovered texels "
                                "in the mask, not with NaN)");
}

/// The same for an Image.
template <class T>
void validateGeometryMap(const Image<T>& positions, const std::string& what, const Image<std::uint8_t>* mask = nullptr) {
  if (mask) {
    const ImageView<const std::uint8_t> mv = mask->view();
    validateGeometryMap<T>(positions.view(), what, &mv);
  } else {
    validateGeometryMap<T>(positions.view(), what, nullptr);
  }
}

/// A map defined on part of its domain: values (channels as documented by the producer) and
/// a mask (255 where defined).
template <class Scalar>
struct MaskedMap {
  Image<Scalar> values;
  Image<std::uint8_t> mask;
};

/// Normal map of a geometry map by finite differences, eq. 5.16:
/// M_n = (d_u M_g x d_v M_g) / |d_u M_g x d_v M_g|, u to the right (columns), v upwards (rows
/// decreasing, as row 0 is v = 1). Derivatives are central differences where both neighbours
/// are defined (mask), one-sided where only one is, and the normal is undefined (mask 0, value
/// 0) where a direction has no defined neighbour or the cross product vanishes. For a mesh whose
/// UV layout is counter-clockwise and whose triangles are counter-clockwise seen from outside,
/// the normals point outwards. `positions` may hold 3C channels (C geometries, e.g. one per
/// colour channel); the result has 3C channels, its mask is the intersection over the C groups.
/// `mask` may be empty (every texel defined). Throws InvalidArgument for bad sizes or NaN.
template <class Scalar>
MaskedMap<Scalar> normalMapFromGeometry(const Image<Scalar>& positions, const Image<std::uint8_t>& mask = {}) {
  const Image<std::uint8_t>* mp = mask.empty() ? nullptr : &mask;
  validateGeometryMap(positions, "normalMapFromGeometry positions", mp);
  const std::size_t W = positions.width(), H = positions.height(), C = positions.channels();
  MaskedMap<Scalar> out{Image<Scalar>(W, H, C, Scalar(0)), Image<std::uint8_t>(W, H, 1, 0)};
  auto defined = [&](long long x, long long y) {
    return x >= 0 && y >= 0 && x < (long long)W && y < (long long)H && (!mp || mask(std::size_t(x), std::size_t(y)) != 0);
  };
  parallel_for<long long>(0, (long long)H, [&](long long y) {
    for (long long x = 0; x < (long long)W; ++x) {
      if (!defined(x, y)) continue;
      const bool xl = defined(x - 1, y), xr = defined(x + 1, y), yu = defined(x, y - 1), yd = defined(x, y + 1);
      if (!(xl || xr) || !(yu || yd)) continue;
      // Written in place (no per-texel allocation) and cleared again if a group degenerates.
      bool ok = true;
      for (std::size_t g = 0; g < C && ok; g += 3) {
        auto P = [&](long long px, long long py) {
          return Eigen::Vector3d(double(positions(std::size_t(px), std::size_t(py), g)),
                                 double(positions(std::size_t(px), std::size_t(py), g + 1)),
                                 double(positions(std::size_t(px), std::size_t(py), g + 2)));
        };
        // d/du: along +x; d/dv: along -y (row 0 at v = 1). Positive scale factors do not change
        // the direction of the cross product.
        const Eigen::Vector3d du = (xr ? P(x + 1, y) : P(x, y)) - (xl ? P(x - 1, y) : P(x, y));
        const Eigen::Vector3d dv = (yu ? P(x, y - 1) : P(x, y)) - (yd ? P(x, y + 1) : P(x, y));
        Eigen::Vector3d c = du.cross(dv);
        const double len = c.norm();
        ok = len > 0 && std::isfinite(len);
        if (ok)
          for (std::size_t k = 0; k < 3; ++k) out.values(std::size_t(x), std::size_t(y), g + k) = Scalar(c(long(k)) / len);
      }
      if (!ok) {
        for (std::size_t k = 0; k < C; ++k) out.values(std::size_t(x), std::size_t(y), k) = Scalar(0);
        continue;
      }
      out.mask(std::size_t(x), std::size_t(y)) = 255;
    }
  });
  return out;
}

/// Displacement of a refined geometry map against a smoothed one along the smoothed normals
/// (thesis 5.5.2): d = <p_refined - p_smoothed, n> / |n|^2 (= <p_refined - p_smoothed, n> for unit
/// normals). `refined` may hold 3C channels (one geometry per colour channel, thesis 2.7.5); the
/// result has C channels. Defined (mask 255) where `mask` (empty: everywhere) is set and the
/// normal is non-zero; 0 elsewhere. All maps must have the same width and height; `smoothed` and
/// `smoothedNormals` have 3 channels. Throws InvalidArgument for bad sizes or NaN.
template <class Scalar>
MaskedMap<Scalar> displacementMap(const Image<Scalar>& refined, const Image<Scalar>& smoothed,
                                  const Image<Scalar>& smoothedNormals, const Image<std::uint8_t>& mask = {}) {
  const Image<std::uint8_t>* mp = mask.empty() ? nullptr : &mask;
  validateGeometryMap(refined, "displacementMap refined", mp);
  validateGeometryMap(smoothed, "displacementMap smoothed", mp);
  validateGeometryMap(smoothedNormals, "displacementMap smoothed normals", mp);
  const std::size_t W = refined.width(), H = refined.height(), C = refined.channels() / 3;
  auto sameSize = [&](const Image<Scalar>& im, const char* name) {
    require(im.width() == W && im.height() == H && im.channels() == 3,
            std::string("displacementMap: ") + name + " is " + std::to_string(im.width()) + " x " +
                std::to_string(im.height()) + " x " + std::to_string(im.channels()) + ", expected " + std::to_string(W) +
                " x " + std::to_string(H) + " x 3");
  };
  sameSize(smoothed, "smoothed");
  sameSize(smoothedNormals, "smoothed normals");
  MaskedMap<Scalar> out{Image<Scalar>(W, H, C, Scalar(0)), Image<std::uint8_t>(W, H, 1, 0)};
  parallel_for<std::size_t>(0, H, [&](std::size_t y) {
    for (std::size_t x = 0; x < W; ++x) {
      if (mp && mask(x, y) == 0) continue;
      const Eigen::Vector3d n(double(smoothedNormals(x, y, 0)), double(smoothedNormals(x, y, 1)),
                              double(smoothedNormals(x, y, 2)));
      const double n2 = n.squaredNorm();
      if (!(n2 > 0)) continue;
      const Eigen::Vector3d ps(double(smoothed(x, y, 0)), double(smoothed(x, y, 1)), double(smoothed(x, y, 2)));
      for (std::size_t c = 0; c < C; ++c) {
        const Eigen::Vector3d pr(double(refined(x, y, 3 * c)), double(refined(x, y, 3 * c + 1)),
                                 double(refined(x, y, 3 * c + 2)));
        out.values(x, y, c) = Scalar((pr - ps).dot(n) / n2);
      }
      out.mask(x, y) = 255;
    }
  });
  return out;
}

}  // namespace morphage
