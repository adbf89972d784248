// Helpers for the registration tests: the canonical face, subdivision, smooth warps, rigid
// motions, flip checks.
#pragma once

#include <morphage/geometry/subdivide.hpp>
#include <morphage/geometry/triangle_mesh.hpp>
#include <morphage/io/mesh_io.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "support/test_support.hpp"

namespace regtest {

using Mesh = morphage::TriangleMesh<double>;

/// The committed MediaPipe canonical face mesh (468 vertices, 898 triangles, UVs).
inline Mesh loadFace() { return morphage::readMesh<double>(morphage_test::dataPath("canonical_face.obj")); }

/// Midpoint (1-to-4) subdivision; per-vertex UVs are interpolated too.
inline Mesh subdivideMidpoint(const Mesh& m) { return morphage::subdivideMidpoint(m); }

/// 1-to-3 split of every face at its centroid: the same surface, a different triangulation
/// whose new vertices never coincide with edge midpoints.
inline Mesh splitCentroids(const Mesh& m) {
  Mesh out;
  const Eigen::Index nv = m.vertices.rows(), nf = m.faces.rows();
  out.vertices.resize(nv + nf, 3);
  out.vertices.topRows(nv) = m.vertices;
  out.faces.resize(3 * nf, 3);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const int a = m.faces(f, 0), b = m.faces(f, 1), c = m.faces(f, 2), o = int(nv + f);
    out.vertices.row(nv + f) = (m.vertices.row(a) + m.vertices.row(b) + m.vertices.row(c)) / 3.0;
    out.faces.row(3 * f) << a, b, o;
    out.faces.row(3 * f + 1) << b, c, o;
    out.faces.row(3 * f + 2) << c, a, o;
  }
  return out;
}

/// A smooth non-rigid warp (two Gaussian bulges, a bend and an anisotropic scale) of size
/// `amp` relative to the extent `size`, followed by a rigid motion.
struct Warp {
  Eigen::Vector3d c;  // centre of the shape
  double size = 1, amp = 0.05;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator()(const Eigen::Vector3d& x) const {
    const Eigen::Vector3d p = (x - c) / size;
    Eigen::Vector3d d;
    const double g1 = std::exp(-((p - Eigen::Vector3d(0.2, 0.15, 0.3)).squaredNorm()) / 0.04);
    const double g2 = std::exp(-((p - Eigen::Vector3d(-0.25, -0.2, 0.2)).squaredNorm()) / 0.06);
    d.x() = 0.6 * std::sin(2.0 * p.y()) + 0.5 * g2;
    d.y() = 0.4 * p.x() * p.x() - 0.3 * g1;
    d.z() = 0.8 * g1 - 0.6 * g2 + 0.5 * p.x() * p.y();
    const Eigen::Vector3d warped = x + amp * size * d + Eigen::Vector3d(0.08 * (x - c).x(), -0.05 * (x - c).y(), 0.0);
    return R * warped + t;
  }
  Mesh apply(const Mesh& m) const {
    Mesh out = m;
    for (Eigen::Index i = 0; i < m.vertices.rows(); ++i) out.vertices.row(i) = (*this)(m.vertices.row(i).transpose()).transpose();
    return out;
  }
};

inline double bboxDiagonal(const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& V) {
  return (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
}

/// Number of faces whose normal in `a` points against the same face's normal in `b`.
inline int flippedTriangles(const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& a,
                            const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& b,
                            const Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>& F) {
  int flipped = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    auto n = [&](const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>& V) {
      const Eigen::Vector3d p = V.row(F(f, 0)).transpose(), q = V.row(F(f, 1)).transpose(), r = V.row(F(f, 2)).transpose();
      return Eigen::Vector3d((q - p).cross(r - p));
    };
    if (n(a).dot(n(b)) <= 0) ++flipped;
  }
  return flipped;
}

}  // namespace regtest
