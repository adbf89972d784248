/// \file mesh_arrays.hpp
/// Internal: copies an adapted mesh into validated Eigen arrays once at an entry point, so the
/// algorithms behind it index plain row-major matrices (and stay few instantiations).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "morphage/core/error.hpp"
#include "morphage/traits/mesh_traits.hpp"

namespace morphage {

/// #V by 3 row-major positions in scalar S.
template <class S>
using PointMatrix = Eigen::Matrix<S, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// #F by 3 row-major triangle vertex indices.
using TriangleMatrix = Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// Column vector of int32 indices (CSR offsets and entries, face ids).
using IndexVector = Eigen::Matrix<std::int32_t, Eigen::Dynamic, 1>;

namespace detail {

/// Vertices of `mesh`, rejecting NaN/Inf with the name `what` in the message.
template <class M>
PointMatrix<mesh_scalar_t<M>> validatedVertices(const M& mesh, const std::string& what) {
  check_mesh<M>();
  using tr = mesh_traits<M>;
  const std::size_t n = tr::num_vertices(mesh);
  if (n > std::size_t(std::numeric_limits<std::int32_t>::max()))
    throw InvalidArgument(what + ": " + std::to_string(n) + " vertices exceed the int32 index range");
  PointMatrix<mesh_scalar_t<M>> V(Eigen::Index(n), 3);
  for (std::size_t i = 0; i < n; ++i) V.row(Eigen::Index(i)) = tr::vertex(mesh, i).transpose();
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(static_cast<double>(V(i, k))))
        throw InvalidArgument(what + ": vertex " + std::to_string(i) + " has a non-finite coordinate");
  return V;
}

/// Triangles of `mesh`, each index checked against [0, numVertices).
template <class M>
TriangleMatrix validatedFaces(const M& mesh, std::size_t numVertices, const std::string& what) {
  check_mesh<M>();
  using tr = mesh_traits<M>;
  const std::size_t n = tr::num_faces(mesh);
  if (n > std::size_t(std::numeric_limits<std::int32_t>::max()))
    throw InvalidArgument(what + ": " + std::to_string(n) + " faces exceed the int32 index range");
  TriangleMatrix F(Eigen::Index(n), 3);
  for (std::size_t f = 0; f < n; ++f) {
    const auto t = tr::face(mesh, f);
    for (int k = 0; k < 3; ++k) {
      const long long idx = static_cast<long long>(t[std::size_t(k)]);
      if (idx < 0 || idx >= static_cast<long long>(numVertices))
        throw InvalidArgument(what + ": face " + std::to_string(f) + " corner " + std::to_string(k) +
                              " references vertex " + std::to_string(idx) + ", expected 0.." +
                              std::to_string(static_cast<long long>(numVertices) - 1));
      F(Eigen::Index(f), k) = static_cast<std::int32_t>(idx);
    }
  }
  return F;
}

/// Faces only, validated against the mesh's own vertex count (no vertex copy).
template <class M>
TriangleMatrix validatedFaces(const M& mesh, const std::string& what) {
  return validatedFaces(mesh, mesh_traits<M>::num_vertices(mesh), what);
}

}  // namespace detail
}  // namespace morphage
