/// \file vector_mesh.hpp
/// Ready adaptor for the plainest mesh: a std::vector of points and a std::vector of index
/// triples, e.g. what a hand-written loader or another library hands over.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "morphage/traits/mesh_traits.hpp"

namespace morphage {

/// Points as std::array<Scalar,3>, triangles as std::array<Index,3>.
template <class Scalar, class Index = std::uint32_t>
struct VectorMesh {
  std::vector<std::array<Scalar, 3>> points;
  std::vector<std::array<Index, 3>> triangles;
};

template <class S, class I>
struct mesh_traits<VectorMesh<S, I>> {
  using scalar = S;
  using index = I;
  static std::size_t num_vertices(const VectorMesh<S, I>& m) { return m.points.size(); }
  static std::size_t num_faces(const VectorMesh<S, I>& m) { return m.triangles.size(); }
  static Eigen::Matrix<S, 3, 1> vertex(const VectorMesh<S, I>& m, std::size_t i) {
    const auto& p = m.points[i];
    return {p[0], p[1], p[2]};
  }
  static std::array<I, 3> face(const VectorMesh<S, I>& m, std::size_t f) { return m.triangles[f]; }
  static void set_vertex(VectorMesh<S, I>& m, std::size_t i, const Eigen::Matrix<S, 3, 1>& p) {
    m.points[i] = {p[0], p[1], p[2]};
  }
};

}  // namespace morphage
