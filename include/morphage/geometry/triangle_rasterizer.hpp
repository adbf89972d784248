/// \file triangle_rasterizer.hpp
/// Scan conversion of 2D triangles over a pixel grid, with barycentric coordinates and the
/// top-left fill rule (Direct3D / OpenGL rasterization rules), so triangles that share an edge
/// cover every pixel centre on it exactly once.
///
/// Raster coordinates follow OpenCV: pixel (x, y) is sampled at its centre, the point (x, y);
/// x runs right, y runs down. A UV domain of W x H texels with row 0 at v = 1 maps to raster
/// coordinates by `uvToRaster` (x = u W - 0.5, y = (1 - v) H - 0.5).
///
/// A pixel centre p is inside when all three edge functions are positive, or zero on a top or
/// left edge (a top edge is horizontal with the interior below it, a left edge has the interior
/// to its right, both with y down). Edge functions are evaluated with the edge's endpoints in a
/// canonical (lexicographic) order, so two triangles sharing an edge get exactly opposite values
/// and the rule is exact, not just up to rounding. Degenerate (zero-area) triangles and
/// non-finite vertices cover nothing. Either orientation is accepted.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <utility>

namespace morphage {

/// Raster coordinates (OpenCV pixel centres) of texture coordinate (u, v) in a W x H map whose
/// row 0 lies at v = 1.
inline Eigen::Vector2d uvToRaster(double u, double v, int width, int height) {
  return Eigen::Vector2d(u * width - 0.5, (1.0 - v) * height - 0.5);
}

/// Texture coordinate (u, v) of the centre of texel (x, y) of a W x H map with row 0 at v = 1.
inline Eigen::Vector2d texelCenterUV(int x, int y, int width, int height) {
  return Eigen::Vector2d((x + 0.5) / width, 1.0 - (y + 0.5) / height);
}

namespace detail {

inline bool rasterLess(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
}

// Edge function of edge a -> b at p, evaluated in canonical endpoint order.
inline double rasterEdge(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double px, double py) {
  if (rasterLess(a, b)) return (b.x() - a.x()) * (py - a.y()) - (b.y() - a.y()) * (px - a.x());
  return -((a.x() - b.x()) * (py - b.y()) - (a.y() - b.y()) * (px - b.x()));
}

// Top-left rule for edge a -> b of a triangle whose interior is on the positive side.
inline bool rasterTopLeft(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double dx = b.x() - a.x(), dy = b.y() - a.y();
  return dy < 0 || (dy == 0 && dx > 0);
}

}  // namespace detail

/// Visits every pixel centre (x, y) with rowBegin <= y < rowEnd, 0 <= x < width, covered by the
/// triangle (p0, p1, p2) in raster coordinates: `visit(x, y, b0, b1, b2)` with the barycentric
/// coordinates of the pixel centre (b0 + b1 + b2 = 1, each in [0, 1]; b_i belongs to p_i).
/// Pixels are visited row by row, left to right. Restricting rows lets callers split a grid into
/// bands and rasterize the bands in parallel with the same result. Returns the number of pixels
/// visited.
template <class Visit>
long long rasterizeTriangle(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, const Eigen::Vector2d& p2, int width,
                            int rowBegin, int rowEnd, Visit&& visit) {
  if (!p0.allFinite() || !p1.allFinite() || !p2.allFinite() || width <= 0 || rowEnd <= rowBegin) return 0;
  // Orientation: interior on the positive side of every edge.
  const double area2 = detail::rasterEdge(p0, p1, p2.x(), p2.y());
  if (area2 == 0 || !std::isfinite(area2)) return 0;
  const Eigen::Vector2d* v[3] = {&p0, &p1, &p2};
  int idx[3] = {0, 1, 2};
  if (area2 < 0) std::swap(idx[1], idx[2]);
  const Eigen::Vector2d& a = *v[idx[0]];
  const Eigen::Vector2d& b = *v[idx[1]];
  const Eigen::Vector2d& c = *v[idx[2]];
  // Edge k is opposite vertex k of (a, b, c): e0 = (b, c), e1 = (c, a), e2 = (a, b).
  const bool tl0 = detail::rasterTopLeft(b, c), tl1 = detail::rasterTopLeft(c, a), tl2 = detail::rasterTopLeft(a, b);
  const double minX = std::min({a.x(), b.x(), c.x()}), maxX = std::max({a.x(), b.x(), c.x()});
  const double minY = std::min({a.y(), b.y(), c.y()}), maxY = std::max({a.y(), b.y(), c.y()});
  const int x0 = std::max(0, int(std::ceil(std::max(minX, -1.0))));
  const int x1 = std::min(width - 1, int(std::floor(std::min(maxX, double(width)))));
  const int y0 = std::max(rowBegin, int(std::ceil(std::max(minY, double(rowBegin) - 1.0))));
  const int y1 = std::min(rowEnd - 1, int(std::floor(std::min(maxY, double(rowEnd)))));
  long long count = 0;
  for (int y = y0; y <= y1; ++y) {
    const double py = y;
    for (int x = x0; x <= x1; ++x) {
      const double px = x;
      const double w0 = detail::rasterEdge(b, c, px, py);
      if (w0 < 0 || (w0 == 0 && !tl0)) continue;
      const double w1 = detail::rasterEdge(c, a, px, py);
      if (w1 < 0 || (w1 == 0 && !tl1)) continue;
      const double w2 = detail::rasterEdge(a, b, px, py);
      if (w2 < 0 || (w2 == 0 && !tl2)) continue;
      const double s = w0 + w1 + w2;
      if (!(s > 0)) continue;
      double bc[3];
      bc[idx[0]] = w0 / s;
      bc[idx[1]] = w1 / s;
      bc[idx[2]] = w2 / s;
      visit(x, y, bc[0], bc[1], bc[2]);
      ++count;
    }
  }
  return count;
}

/// The same over all rows [0, height).
template <class Visit>
long long rasterizeTriangle(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, const Eigen::Vector2d& p2, int width,
                            int height, Visit&& visit) {
  return rasterizeTriangle(p0, p1, p2, width, 0, height, std::forward<Visit>(visit));
}

}  // namespace morphage
