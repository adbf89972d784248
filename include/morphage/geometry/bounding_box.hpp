/// \file bounding_box.hpp
/// Axis-aligned bounding box of an adapted mesh's vertices.
#pragma once

#include <Eigen/Geometry>

#include "morphage/geometry/mesh_arrays.hpp"

namespace morphage {

/// Axis-aligned box of all vertices (faces are not consulted, so unreferenced vertices count).
/// An empty mesh gives an empty box (`box.isEmpty()`). O(#V). Throws InvalidArgument for
/// non-finite vertices.
template <class M>
Eigen::AlignedBox<mesh_scalar_t<M>, 3> boundingBox(const M& mesh) {
  check_mesh<M>();
  using S = mesh_scalar_t<M>;
  using tr = mesh_traits<M>;
  Eigen::AlignedBox<S, 3> box;  // default-constructed box is empty
  const std::size_t n = tr::num_vertices(mesh);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Matrix<S, 3, 1> p = tr::vertex(mesh, i);
    if (!p.allFinite())
      throw InvalidArgument("boundingBox: vertex " + std::to_string(i) + " has a non-finite coordinate");
    box.extend(p);
  }
  return box;
}

/// Length of the bounding box diagonal (a scale for tolerances), 0 for an empty mesh.
template <class M>
mesh_scalar_t<M> boundingBoxDiagonal(const M& mesh) {
  const auto box = boundingBox(mesh);
  return box.isEmpty() ? mesh_scalar_t<M>(0) : box.diagonal().norm();
}

}  // namespace morphage
