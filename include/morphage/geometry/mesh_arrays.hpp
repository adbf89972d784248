/// \file mesh_arrays.hpp
/// The array layer every module works on: #V by 3 positions (PointMatrix) and #F by 3 triangle
/// indices (TriangleMatrix), libigl's V/F convention. Mesh-level entry points copy an adapted mesh
/// into validated arrays once (validatedVertices / validatedFaces), so the algorithms behind them
/// index plain row-major matrices (and stay few instantiations); array-level overloads take any
/// Eigen V and F and validate them with validatedPoints / validatedTriangles.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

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

/// True for Eigen dense matrices and arrays: the array-level overloads (V, F) take these, the
/// mesh-level ones take adapted meshes.
template <class T>
inline constexpr bool is_eigen_dense_v = std::is_base_of<Eigen::DenseBase<T>, T>::value;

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
  requireFinite(V, what + " vertices");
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
    Eigen::Matrix<long long, 1, 3> row;
    for (int k = 0; k < 3; ++k) {
      row(k) = static_cast<long long>(t[std::size_t(k)]);
      requireIndexInRange(row(k), static_cast<long long>(numVertices),
                          what + ": face " + std::to_string(f) + " corner " + std::to_string(k));
    }
    F.row(Eigen::Index(f)) = row.cast<std::int32_t>();
  }
  return F;
}

/// Faces only, validated against the mesh's own vertex count (no vertex copy).
template <class M>
TriangleMatrix validatedFaces(const M& mesh, const std::string& what) {
  return validatedFaces(mesh, mesh_traits<M>::num_vertices(mesh), what);
}

/// V (#V by 3, any Eigen type) as a PointMatrix, rejecting other column counts and NaN/Inf.
template <class DV>
PointMatrix<typename DV::Scalar> validatedPoints(const Eigen::MatrixBase<DV>& V, const std::string& what) {
  if (V.cols() != 3) throw InvalidArgument(what + ": V must be #V by 3, got " + std::to_string(V.cols()) + " columns");
  if (V.rows() > Eigen::Index(std::numeric_limits<std::int32_t>::max()))
    throw InvalidArgument(what + ": " + std::to_string(V.rows()) + " vertices exceed the int32 index range");
  requireFinite(V, what + " V");
  return PointMatrix<typename DV::Scalar>(V);
}

/// F (#F by 3 vertex indices, any integer Eigen type) as a TriangleMatrix, each index checked
/// against [0, numVertices).
template <class DF>
TriangleMatrix validatedTriangles(const Eigen::MatrixBase<DF>& F, Eigen::Index numVertices, const std::string& what) {
  static_assert(std::is_integral<typename DF::Scalar>::value, "F must hold integer vertex indices");
  if (F.cols() != 3) throw InvalidArgument(what + ": F must be #F by 3, got " + std::to_string(F.cols()) + " columns");
  requireIndicesInRange(F, numVertices, what);
  return F.template cast<std::int32_t>();
}

}  // namespace morphage
