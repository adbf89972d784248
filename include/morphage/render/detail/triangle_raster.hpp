/// \file triangle_raster.hpp
/// Scan conversion shared by the scene renderer and the shadow maps: triangles projected by
/// any pinhole-type camera (screen position linear in 1/depth, as RenderCamera promises) or an
/// orthographic one, clipped at the near plane in world space, covered by the same top-left tie
/// rule as rasterizer.hpp (pixel centres at i + 0.5), rows split into bands processed in
/// parallel with triangles visited in face order, so results do not depend on thread count.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "morphage/core/parallel_for.hpp"
#include "morphage/geometry/mesh_arrays.hpp"

namespace morphage {
namespace detail {

/// A (clipped) triangle in sample-grid coordinates.
struct RasterTriangle {
  double x[3], y[3];
  float invW[3];     ///< 1 / depth (perspective) or 1 (orthographic)
  float z[3];        ///< depth
  float bary[3][3];  ///< corner k's barycentric weights on the original face
  std::int32_t face;
  int x0, x1, y0, y1;  ///< covered sample range (inclusive)
};

/// Projects and clips the faces. `project(p)` maps a world point to (sample x, sample y, depth)
/// in the sample grid of size width x height; depth must be affine along world segments (true
/// for pinhole and orthographic cameras). Faces with skip[f] != 0 are left out.
template <class Project>
std::vector<RasterTriangle> setupRasterTriangles(const PointMatrix<double>& V, const TriangleMatrix& F,
                                                 const Project& project, bool persp, double nearPlane,
                                                 double farPlane, int width, int height,
                                                 const std::vector<char>* skip = nullptr) {
  PointMatrix<double> P(V.rows(), 3);
  parallel_for(Eigen::Index(0), V.rows(), [&](Eigen::Index i) {
    P.row(i) = project(Eigen::Vector3d(V.row(i).transpose())).transpose();
  }, Eigen::Index(1024));
  std::vector<RasterTriangle> out;
  out.reserve(std::size_t(F.rows()));
  struct CV {
    Eigen::Vector3d w;  // world point
    Eigen::Vector3d p;  // projected
    Eigen::Vector3d b;  // barycentric
  };
  for (Eigen::Index fi = 0; fi < F.rows(); ++fi) {
    if (skip && (*skip)[std::size_t(fi)]) continue;
    CV in[3];
    bool allIn = true, allFar = true;
    for (int k = 0; k < 3; ++k) {
      in[k].w = V.row(F(fi, k)).transpose();
      in[k].p = P.row(F(fi, k)).transpose();
      in[k].b = Eigen::Vector3d::Unit(k);
      allIn = allIn && in[k].p.z() >= nearPlane;
      allFar = allFar && in[k].p.z() > farPlane;
    }
    if (allFar) continue;
    CV poly[4];
    int n = 0;
    if (allIn) {
      for (int k = 0; k < 3; ++k) poly[n++] = in[k];
    } else {
      for (int k = 0; k < 3; ++k) {
        const CV& a = in[k];
        const CV& b = in[(k + 1) % 3];
        const bool ina = a.p.z() >= nearPlane, inb = b.p.z() >= nearPlane;
        if (ina) poly[n++] = a;
        if (ina != inb) {
          const double t = (nearPlane - a.p.z()) / (b.p.z() - a.p.z());
          CV c;
          c.w = a.w + t * (b.w - a.w);
          c.p = project(c.w);
          c.p.z() = nearPlane;
          c.b = a.b + t * (b.b - a.b);
          poly[n++] = c;
        }
      }
    }
    if (n < 3) continue;
    for (int t = 1; t + 1 < n; ++t) {
      RasterTriangle st;
      const CV* c[3] = {&poly[0], &poly[t], &poly[t + 1]};
      for (int k = 0; k < 3; ++k) {
        st.x[k] = c[k]->p.x();
        st.y[k] = c[k]->p.y();
        st.z[k] = float(c[k]->p.z());
        st.invW[k] = persp ? float(1.0 / c[k]->p.z()) : 1.0f;
        for (int j = 0; j < 3; ++j) st.bary[k][j] = float(c[k]->b(j));
      }
      const double area = (st.x[1] - st.x[0]) * (st.y[2] - st.y[0]) - (st.y[1] - st.y[0]) * (st.x[2] - st.x[0]);
      if (!(std::abs(area) > 0.0) || !std::isfinite(area)) continue;
      if (area < 0) {
        std::swap(st.x[1], st.x[2]);
        std::swap(st.y[1], st.y[2]);
        std::swap(st.invW[1], st.invW[2]);
        std::swap(st.z[1], st.z[2]);
        for (int j = 0; j < 3; ++j) std::swap(st.bary[1][j], st.bary[2][j]);
      }
      st.face = std::int32_t(fi);
      const double minx = std::min({st.x[0], st.x[1], st.x[2]}), maxx = std::max({st.x[0], st.x[1], st.x[2]});
      const double miny = std::min({st.y[0], st.y[1], st.y[2]}), maxy = std::max({st.y[0], st.y[1], st.y[2]});
      st.x0 = int(std::min(double(width), std::max(0.0, std::ceil(minx - 0.5))));
      st.x1 = int(std::max(-1.0, std::min(double(width - 1), std::floor(maxx - 0.5))));
      st.y0 = int(std::min(double(height), std::max(0.0, std::ceil(miny - 0.5))));
      st.y1 = int(std::max(-1.0, std::min(double(height - 1), std::floor(maxy - 0.5))));
      if (st.x0 > st.x1 || st.y0 > st.y1) continue;
      out.push_back(st);
    }
  }
  return out;
}

inline bool rasterOwnsEdge(double dx, double dy) { return dy > 0 || (dy == 0 && dx < 0); }

/// Visits every covered sample: depthTest(idx, depth) returns true to accept (and must then
/// store the depth), after which write(idx, triangle, l0, l1, l2, depth) receives the screen
/// barycentrics. Samples with depth outside [near, far] are skipped.
template <class Write>
void scanConvertTriangles(const std::vector<RasterTriangle>& tris, bool persp, double nearPlane, double farPlane,
                          int width, int height, float* depthBuffer, const Write& write) {
  const int band = 16;
  const int nb = (height + band - 1) / band;
  std::vector<std::size_t> start(std::size_t(nb) + 1, 0);
  for (const RasterTriangle& t : tris)
    for (int b = t.y0 / band; b <= t.y1 / band; ++b) ++start[std::size_t(b) + 1];
  for (int b = 0; b < nb; ++b) start[std::size_t(b) + 1] += start[std::size_t(b)];
  std::vector<std::uint32_t> list(start.back());
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < tris.size(); ++i)
      for (int b = tris[i].y0 / band; b <= tris[i].y1 / band; ++b) list[fill[std::size_t(b)]++] = std::uint32_t(i);
  }
  const float nearF = float(nearPlane), farF = float(farPlane);
  parallel_for(0, nb, [&](int bi) {
    const int r0 = bi * band, r1 = std::min(height, r0 + band) - 1;
    for (std::size_t li = start[std::size_t(bi)]; li < start[std::size_t(bi) + 1]; ++li) {
      const RasterTriangle& t = tris[list[li]];
      const int y0 = std::max(t.y0, r0), y1 = std::min(t.y1, r1);
      if (y0 > y1) continue;
      const double area = (t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - (t.y[1] - t.y[0]) * (t.x[2] - t.x[0]);
      const double invArea = 1.0 / area;
      double ex[3], ey[3], ec[3];
      bool own[3];
      for (int k = 0; k < 3; ++k) {
        const int a = (k + 1) % 3, b = (k + 2) % 3;
        const double dx = t.x[b] - t.x[a], dy = t.y[b] - t.y[a];
        own[k] = rasterOwnsEdge(dx, dy);
        // e_k(px, py) = dx (py - ya) - dy (px - xa) = ex px + ey py + ec
        ex[k] = -dy;
        ey[k] = dx;
        ec[k] = -dx * t.y[a] + dy * t.x[a];
      }
      for (int y = y0; y <= y1; ++y) {
        const double py = y + 0.5;
        for (int x = t.x0; x <= t.x1; ++x) {
          const double px = x + 0.5;
          double e[3];
          bool inside = true;
          for (int k = 0; k < 3 && inside; ++k) {
            e[k] = ex[k] * px + ey[k] * py + ec[k];
            inside = e[k] > 0 || (e[k] == 0 && own[k]);
          }
          if (!inside) continue;
          const float l0 = float(e[0] * invArea), l1 = float(e[1] * invArea), l2 = float(e[2] * invArea);
          float depth;
          if (persp) depth = 1.0f / (l0 * t.invW[0] + l1 * t.invW[1] + l2 * t.invW[2]);
          else depth = l0 * t.z[0] + l1 * t.z[1] + l2 * t.z[2];
          if (!(depth >= nearF && depth <= farF)) continue;
          const std::size_t idx = std::size_t(y) * std::size_t(width) + std::size_t(x);
          if (depth < depthBuffer[idx]) {
            depthBuffer[idx] = depth;
            write(idx, t, l0, l1, l2, depth);
          }
        }
      }
    }
  });
}

/// Barycentric weights on the original face from screen barycentrics (perspective-correct).
inline void rasterFaceWeights(const RasterTriangle& t, bool persp, float l0, float l1, float l2, float depth,
                              float w[3]) {
  float p0 = l0, p1 = l1, p2 = l2;
  if (persp) {
    p0 *= t.invW[0] * depth;
    p1 *= t.invW[1] * depth;
    p2 *= t.invW[2] * depth;
  }
  for (int j = 0; j < 3; ++j) w[j] = p0 * t.bary[0][j] + p1 * t.bary[1][j] + p2 * t.bary[2][j];
}

}  // namespace detail
}  // namespace morphage
