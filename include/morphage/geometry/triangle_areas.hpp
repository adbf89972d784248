/// \file triangle_areas.hpp
/// Per-triangle areas and total surface area of an adapted mesh.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "morphage/geometry/mesh_arrays.hpp"

namespace morphage {

/// Area of every triangle, #F by 1, in squared mesh units (half the cross-product norm; zero for
/// degenerate triangles). O(#F). Throws InvalidArgument for bad indices or non-finite vertices.
template <class M>
Eigen::Matrix<mesh_scalar_t<M>, Eigen::Dynamic, 1> triangleAreas(const M& mesh) {
  using S = mesh_scalar_t<M>;
  const auto V = validatedVertices(mesh, "triangleAreas");
  const auto F = validatedFaces(mesh, std::size_t(V.rows()), "triangleAreas");
  Eigen::Matrix<S, Eigen::Dynamic, 1> A(F.rows());
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Matrix<S, 3, 1> a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(),
                                 c = V.row(F(f, 2)).transpose();
    A(f) = S(0.5) * (b - a).cross(c - a).norm();
  }
  return A;
}

/// Total surface area (sum accumulated in double). O(#F).
template <class M>
mesh_scalar_t<M> surfaceArea(const M& mesh) {
  const auto A = triangleAreas(mesh);
  double s = 0.0;
  for (Eigen::Index f = 0; f < A.size(); ++f) s += static_cast<double>(A(f));
  return static_cast<mesh_scalar_t<M>>(s);
}

}  // namespace morphage
