/// \file subdivide.hpp
/// Midpoint (1-to-4) subdivision of a triangle mesh: every edge gets its midpoint, every
/// triangle becomes four. The surface keeps its shape (no smoothing), so a registration template
/// gains degrees of freedom without moving; per-vertex colors and UVs, and per-corner UVs
/// (uvFaces), are interpolated the same way. Normals are dropped (recompute them).
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/geometry/triangle_mesh.hpp"

namespace morphage {

namespace detail {
/// Splits the triangles `tri` over `count` points: appends one midpoint index per distinct edge
/// through `addMidpoint(a, b)` (which returns the new index) and returns the 4x triangles.
template <class Triangles, class AddMidpoint>
Triangles splitTriangles(const Triangles& tri, std::int64_t count, AddMidpoint&& addMidpoint, const char* what) {
  std::unordered_map<std::uint64_t, typename Triangles::Scalar> mid;
  mid.reserve(std::size_t(tri.rows()) * 2);
  auto midpoint = [&](std::int64_t a, std::int64_t b) {
    const std::uint64_t key = std::uint64_t(std::min(a, b)) * std::uint64_t(count) + std::uint64_t(std::max(a, b));
    const auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    const auto id = static_cast<typename Triangles::Scalar>(addMidpoint(a, b));
    mid.emplace(key, id);
    return id;
  };
  requireIndicesInRange(tri, count, std::string("subdivideMidpoint: ") + what, "triangle", "point", "points");
  Triangles out(4 * tri.rows(), 3);
  for (Eigen::Index f = 0; f < tri.rows(); ++f) {
    const auto a = tri(f, 0), b = tri(f, 1), c = tri(f, 2);
    const auto ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    out.row(4 * f) << a, ab, ca;
    out.row(4 * f + 1) << ab, b, bc;
    out.row(4 * f + 2) << ca, bc, c;
    out.row(4 * f + 3) << ab, bc, ca;
  }
  return out;
}

/// Rows [0, n) of `rows` followed by the appended midpoint rows.
template <class Points>
Points withAppended(const Points& rows, const std::vector<typename Points::Scalar>& extra) {
  const Eigen::Index n = rows.rows(), c = Points::ColsAtCompileTime;
  Points out(n + Eigen::Index(extra.size()) / c, c);
  out.topRows(n) = rows;
  for (std::size_t i = 0; i < extra.size(); ++i) out(n + Eigen::Index(i) / c, Eigen::Index(i) % c) = extra[i];
  return out;
}
}  // namespace detail

/// One level of midpoint subdivision (see the file comment). Vertex i of the input is vertex i
/// of the output, so landmarks given as vertex indices stay valid. Throws InvalidArgument for a
/// face index out of range.
template <class S>
TriangleMesh<S> subdivideMidpoint(const TriangleMesh<S>& m) {
  using Mesh = TriangleMesh<S>;
  const std::int64_t nv = m.vertices.rows();
  const bool colors = m.hasColors(), vertexUVs = m.hasPerVertexUVs();
  std::vector<S> V, C, UV;
  Mesh out;
  out.faces = detail::splitTriangles(m.faces, nv, [&](std::int64_t a, std::int64_t b) {
    for (int d = 0; d < 3; ++d) V.push_back(S(0.5) * (m.vertices(a, d) + m.vertices(b, d)));
    if (colors)
      for (int d = 0; d < 3; ++d) C.push_back(S(0.5) * (m.colors(a, d) + m.colors(b, d)));
    if (vertexUVs)
      for (int d = 0; d < 2; ++d) UV.push_back(S(0.5) * (m.uvs(a, d) + m.uvs(b, d)));
    return nv + std::int64_t(V.size() / 3) - 1;
  }, "face");
  out.vertices = detail::withAppended(m.vertices, V);
  if (colors) out.colors = detail::withAppended(m.colors, C);
  if (vertexUVs) out.uvs = detail::withAppended(m.uvs, UV);
  if (m.hasUVs() && m.uvFaces.rows() == m.faces.rows() && m.uvFaces.rows() > 0) {
    const std::int64_t nt = m.uvs.rows();
    out.uvFaces = detail::splitTriangles(m.uvFaces, nt, [&](std::int64_t a, std::int64_t b) {
      for (int d = 0; d < 2; ++d) UV.push_back(S(0.5) * (m.uvs(a, d) + m.uvs(b, d)));
      return nt + std::int64_t(UV.size() / 2) - 1;
    }, "uv face");
    out.uvs = detail::withAppended(m.uvs, UV);
  }
  out.textureFile = m.textureFile;
  return out;
}

}  // namespace morphage
