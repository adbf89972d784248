/// \file normals.hpp
/// Face and vertex normals of any adapted mesh. Zero-area triangles contribute nothing; a vertex
/// that no non-degenerate triangle touches gets the zero vector (never NaN) and is reported.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "morphage/geometry/mesh_arrays.hpp"

namespace morphage {

/// How the face normals around a vertex are averaged.
enum class NormalWeighting {
  Uniform,  ///< every incident face counts once
  Area,     ///< by triangle area (the unnormalised cross product); cheap, biased by tessellation
  Angle     ///< by the corner angle at the vertex (Thürmer and Wüthrich); tessellation-independent
};

namespace detail {
/// Unnormalised cross product (b - a) x (c - a) for face f, in double for float meshes too.
template <class S>
Eigen::Matrix<S, 3, 1> faceCross(const PointMatrix<S>& V, const TriangleMatrix& F, Eigen::Index f) {
  const Eigen::Matrix<S, 3, 1> a = V.row(F(f, 0)).transpose(), b = V.row(F(f, 1)).transpose(),
                               c = V.row(F(f, 2)).transpose();
  return (b - a).cross(c - a);
}

/// Unit face normals from validated arrays; zero rows for zero-area (or non-finite) triangles.
template <class S>
PointMatrix<S> faceNormalsOf(const PointMatrix<S>& V, const TriangleMatrix& F) {
  PointMatrix<S> N(F.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Matrix<S, 3, 1> n = faceCross(V, F, f);
    const S len = n.norm();
    // A tiny but positive length still normalises to a unit vector; only exact zeros (and
    // underflow to subnormal ranges that would overflow on division) are treated as degenerate.
    if (len > std::numeric_limits<S>::min() && std::isfinite(len))
      N.row(f) = (n / len).transpose();
    else
      N.row(f).setZero();
  }
  return N;
}

/// Vertex normals from validated arrays; `isolated` (optional) receives vertices left zero.
template <class S>
PointMatrix<S> vertexNormalsOf(const PointMatrix<S>& V, const TriangleMatrix& F, NormalWeighting weighting,
                               std::vector<std::int32_t>* isolated) {
  using V3 = Eigen::Matrix<S, 3, 1>;
  const PointMatrix<S> FN = faceNormalsOf(V, F);
  // Accumulate in double: many small contributions of mixed sign cancel badly in float.
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> acc = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>::Zero(V.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const V3 n = FN.row(f).transpose();
    if (n.squaredNorm() == S(0)) continue;  // degenerate: no direction to contribute
    for (int k = 0; k < 3; ++k) {
      double w = 1.0;
      if (weighting == NormalWeighting::Area) {
        w = 0.5 * static_cast<double>(faceCross(V, F, f).norm());
      } else if (weighting == NormalWeighting::Angle) {
        const V3 p = V.row(F(f, k)).transpose();
        const V3 e1 = V.row(F(f, (k + 1) % 3)).transpose() - p;
        const V3 e2 = V.row(F(f, (k + 2) % 3)).transpose() - p;
        // atan2(|e1 x e2|, e1 . e2) stays accurate for angles near 0 and pi, unlike acos.
        w = std::atan2(static_cast<double>(e1.cross(e2).norm()), static_cast<double>(e1.dot(e2)));
      }
      acc.row(F(f, k)) += w * n.template cast<double>().transpose();
    }
  }
  PointMatrix<S> N(V.rows(), 3);
  if (isolated) isolated->clear();
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const double len = acc.row(i).norm();
    if (len > 1e-300) {
      N.row(i) = (acc.row(i) / len).template cast<S>();
    } else {
      // Isolated, only touched by degenerate faces, or opposite normals cancelling exactly.
      N.row(i).setZero();
      if (isolated) isolated->push_back(std::int32_t(i));
    }
  }
  return N;
}
}  // namespace detail

/// Unit normal of every triangle, #F by 3, oriented by the right-hand rule on the corner order
/// (counter-clockwise seen from outside points outwards). Zero-area triangles get (0, 0, 0).
/// O(#F). Throws InvalidArgument for out-of-range indices or non-finite vertices.
template <class M>
PointMatrix<mesh_scalar_t<M>> faceNormals(const M& mesh) {
  const auto V = validatedVertices(mesh, "faceNormals");
  const auto F = validatedFaces(mesh, std::size_t(V.rows()), "faceNormals");
  return detail::faceNormalsOf(V, F);
}

/// Unit normal of every vertex, #V by 3: the weighted mean of the incident non-degenerate face
/// normals (default: angle-weighted). A vertex without any such face, or whose contributions
/// cancel, gets (0, 0, 0); its index is appended to `verticesWithoutNormal` when given (the list
/// is cleared first). O(#V + #F).
template <class M>
PointMatrix<mesh_scalar_t<M>> vertexNormals(const M& mesh, NormalWeighting weighting = NormalWeighting::Angle,
                                            std::vector<std::int32_t>* verticesWithoutNormal = nullptr) {
  const auto V = validatedVertices(mesh, "vertexNormals");
  const auto F = validatedFaces(mesh, std::size_t(V.rows()), "vertexNormals");
  return detail::vertexNormalsOf(V, F, weighting, verticesWithoutNormal);
}

/// faceNormals() of the arrays V (#V by 3) and F (#F by 3), libigl style.
template <class DV, class DF>
PointMatrix<typename DV::Scalar> faceNormals(const Eigen::MatrixBase<DV>& V, const Eigen::MatrixBase<DF>& F) {
  const auto P = validatedPoints(V, "faceNormals");
  return detail::faceNormalsOf(P, validatedTriangles(F, P.rows(), "faceNormals"));
}

/// vertexNormals() of the arrays V (#V by 3) and F (#F by 3), libigl style.
template <class DV, class DF>
PointMatrix<typename DV::Scalar> vertexNormals(const Eigen::MatrixBase<DV>& V, const Eigen::MatrixBase<DF>& F,
                                               NormalWeighting weighting = NormalWeighting::Angle,
                                               std::vector<std::int32_t>* verticesWithoutNormal = nullptr) {
  const auto P = validatedPoints(V, "vertexNormals");
  return detail::vertexNormalsOf(P, validatedTriangles(F, P.rows(), "vertexNormals"), weighting, verticesWithoutNormal);
}

}  // namespace morphage
