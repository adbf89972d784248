/// \file marching_tetrahedra.hpp
/// Iso-surface of a sampled scalar volume by marching tetrahedra (used for the skull surface of
/// thesis 4.2.3 / 6.2 from a CT volume). Every grid cube is split into the 6 tetrahedra of the
/// Kuhn (Freudenthal) decomposition, which is the same on both sides of every cube face, so the
/// pieces of neighbouring cubes meet exactly. Surface vertices sit on tetrahedron edges and are
/// welded by edge (the pair of grid points), so every surface edge is shared by exactly two
/// triangles: the result is closed (the volume is treated as surrounded by one layer of samples
/// below the level, so a shape touching the border is capped there) and no lookup table is needed.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "morphage/core/error.hpp"
#include "morphage/geometry/triangle_mesh.hpp"

namespace morphage {

/// Extracts the surface {x : f(x) = level} of the volume `values` (dims[0]*dims[1]*dims[2]
/// samples, x fastest: values[x + dims[0]*(y + dims[1]*z)]) sampled at
/// origin + (x*spacing(0), y*spacing(1), z*spacing(2)). The region f >= level is "inside";
/// triangles are counter-clockwise seen from outside, i.e. their normals point towards
/// decreasing f (outwards for a bright object such as bone in CT). Samples outside the grid count
/// as below the level, so the surface is always closed and edge-manifold.
/// \throws InvalidArgument when values.size() != dims product, a dimension is 0, spacing is not
///         positive, or a value / level is not finite.
template <class Scalar = double>
TriangleMesh<Scalar> marchingTetrahedra(const std::vector<float>& values, const std::array<std::size_t, 3>& dims,
                                        const Eigen::Vector3d& spacing, double level,
                                        const Eigen::Vector3d& origin = Eigen::Vector3d::Zero()) {
  const std::size_t nx = dims[0], ny = dims[1], nz = dims[2];
  if (nx == 0 || ny == 0 || nz == 0 || values.size() / nx / ny != nz || values.size() != nx * ny * nz)
    throw InvalidArgument("marchingTetrahedra: " + std::to_string(values.size()) + " values for a " +
                          std::to_string(nx) + "x" + std::to_string(ny) + "x" + std::to_string(nz) + " grid");
  if (!(spacing.minCoeff() > 0) || !spacing.allFinite() || !origin.allFinite())
    throw InvalidArgument("marchingTetrahedra: spacing must be positive and finite, origin finite");
  if (!std::isfinite(level)) throw InvalidArgument("marchingTetrahedra: level is not finite");
  double vmin = level;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]))
      throw InvalidArgument("marchingTetrahedra: value " + std::to_string(i) + " is not finite");
    vmin = std::min(vmin, double(values[i]));
  }
  // The virtual border layer lies one voxel outside the grid, below the level.
  const double outside = vmin - 1.0 - std::abs(level) * 1e-3;
  const std::int64_t px = std::int64_t(nx) + 2, py = std::int64_t(ny) + 2, pz = std::int64_t(nz) + 2;
  auto sample = [&](std::int64_t x, std::int64_t y, std::int64_t z) -> double {
    if (x < 0 || y < 0 || z < 0 || x >= std::int64_t(nx) || y >= std::int64_t(ny) || z >= std::int64_t(nz)) return outside;
    return double(values[std::size_t(x) + nx * (std::size_t(y) + ny * std::size_t(z))]);
  };
  auto pointId = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
    return std::uint64_t((x + 1) + px * ((y + 1) + py * (z + 1)));
  };
  const std::uint64_t numPoints = std::uint64_t(px * py * pz);

  using Index = typename TriangleMesh<Scalar>::Index;
  std::vector<Scalar> verts;
  std::vector<Index> tris;
  std::unordered_map<std::uint64_t, Index> edgeVertex;

  // Six tetrahedra of the cube, corner c = dx + 2 dy + 4 dz: paths 0 -> 7 along the 3! axis orders.
  static const int tets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

  struct Corner {
    std::int64_t x, y, z;
    double v;
    std::uint64_t id;
  };
  auto vertexOn = [&](const Corner& a, const Corner& b) -> Index {
    const std::uint64_t lo = std::min(a.id, b.id), hi = std::max(a.id, b.id);
    const std::uint64_t key = lo * numPoints + hi;
    auto it = edgeVertex.find(key);
    if (it != edgeVertex.end()) return it->second;
    // Interpolate from the lower id so both tetrahedra sharing the edge compute the same point.
    const Corner& p = a.id == lo ? a : b;
    const Corner& q = a.id == lo ? b : a;
    const double t = (level - p.v) / (q.v - p.v);
    const Index idx = Index(verts.size() / 3);
    verts.push_back(Scalar(origin(0) + spacing(0) * (double(p.x) + t * double(q.x - p.x))));
    verts.push_back(Scalar(origin(1) + spacing(1) * (double(p.y) + t * double(q.y - p.y))));
    verts.push_back(Scalar(origin(2) + spacing(2) * (double(p.z) + t * double(q.z - p.z))));
    edgeVertex.emplace(key, idx);
    return idx;
  };
  auto position = [&](const Corner& c) {
    return Eigen::Vector3d(double(c.x) * spacing(0), double(c.y) * spacing(1), double(c.z) * spacing(2));
  };
  auto emit = [&](Index a, Index b, Index c, const Eigen::Vector3d& outDir) {
    auto at = [&](Index i) {
      const std::size_t o = 3 * std::size_t(i);
      return Eigen::Vector3d(double(verts[o]), double(verts[o + 1]), double(verts[o + 2]));
    };
    const Eigen::Vector3d pa = at(a), pb = at(b), pc = at(c);
    // The piece is planar and separates the inside from the outside corners, so the direction
    // from the inside to the outside corners fixes the orientation.
    if ((pb - pa).cross(pc - pa).dot(outDir) < 0) std::swap(b, c);
    tris.push_back(a);
    tris.push_back(b);
    tris.push_back(c);
  };

  for (std::int64_t z = -1; z < std::int64_t(nz); ++z)
    for (std::int64_t y = -1; y < std::int64_t(ny); ++y)
      for (std::int64_t x = -1; x < std::int64_t(nx); ++x) {
        Corner c[8];
        int nIn = 0;
        for (int k = 0; k < 8; ++k) {
          const std::int64_t cx = x + (k & 1), cy = y + ((k >> 1) & 1), cz = z + ((k >> 2) & 1);
          c[k] = {cx, cy, cz, sample(cx, cy, cz), pointId(cx, cy, cz)};
          nIn += c[k].v >= level;
        }
        if (nIn == 0 || nIn == 8) continue;
        for (const auto& t : tets) {
          std::array<int, 4> in{}, out{};
          int ni = 0, no = 0;
          for (int k = 0; k < 4; ++k) (c[t[k]].v >= level ? in[std::size_t(ni++)] : out[std::size_t(no++)]) = t[k];
          if (ni == 0 || no == 0) continue;
          Eigen::Vector3d ci = Eigen::Vector3d::Zero(), co = Eigen::Vector3d::Zero();
          for (int k = 0; k < ni; ++k) ci += position(c[in[std::size_t(k)]]) / ni;
          for (int k = 0; k < no; ++k) co += position(c[out[std::size_t(k)]]) / no;
          const Eigen::Vector3d outDir = co - ci;
          if (ni == 1 || no == 1) {
            const int lone = ni == 1 ? in[0] : out[0];
            const std::array<int, 4>& others = ni == 1 ? out : in;
            emit(vertexOn(c[lone], c[others[0]]), vertexOn(c[lone], c[others[1]]), vertexOn(c[lone], c[others[2]]), outDir);
          } else {
            // Quad on edges i0-o0, i0-o1, i1-o1, i1-o0 (in this cyclic order).
            const Index a = vertexOn(c[in[0]], c[out[0]]), b = vertexOn(c[in[0]], c[out[1]]);
            const Index d = vertexOn(c[in[1]], c[out[1]]), e = vertexOn(c[in[1]], c[out[0]]);
            emit(a, b, d, outDir);
            emit(a, d, e, outDir);
          }
        }
      }

  TriangleMesh<Scalar> mesh;
  mesh.vertices = Eigen::Map<const typename TriangleMesh<Scalar>::Points>(verts.data(), Eigen::Index(verts.size() / 3), 3);
  mesh.faces = Eigen::Map<const typename TriangleMesh<Scalar>::Triangles>(tris.data(), Eigen::Index(tris.size() / 3), 3);
  return mesh;
}

}  // namespace morphage
