/// \file morphable_model.hpp
/// MorphableModel: a shape PCA model and an optional color PCA model over one mesh topology
/// (triangles, optional per-vertex UVs), converting to and from TriangleMesh (thesis chapter 3,
/// data vectors of eq. 2.11-2.12).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/geometry/triangle_mesh.hpp"
#include "morphage/model/pca_model.hpp"
#include "morphage/traits/mesh_traits.hpp"

namespace morphage {

template <class Scalar_>
class MorphableModel {
public:
  using Scalar = Scalar_;
  using Index = Eigen::Index;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Mesh = TriangleMesh<Scalar>;
  using Triangles = typename Mesh::Triangles;
  using UVs = typename Mesh::UVs;
  using RowMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  MorphableModel() = default;

  /// shape: 3 * #V dimensional; color: empty or 3 * #V (RGB per vertex, eq. 2.12); triangles:
  /// #F x 3; uvs: empty or #V x 2.
  MorphableModel(PCAModel<Scalar> shape, PCAModel<Scalar> color, Triangles triangles, UVs uvs = UVs())
      : shape_(std::move(shape)), color_(std::move(color)), triangles_(std::move(triangles)), uvs_(std::move(uvs)) {
    if (shape_.dimension() == 0 || shape_.dimension() % 3 != 0)
      throw InvalidArgument("MorphableModel: shape model dimension " + std::to_string(shape_.dimension()) +
                            " is not 3 * #vertices");
    const Index nv = shape_.dimension() / 3;
    if (color_.dimension() != 0 && color_.dimension() != 3 * nv)
      throw InvalidArgument("MorphableModel: color model dimension " + std::to_string(color_.dimension()) +
                            ", expected " + std::to_string(3 * nv));
    if (uvs_.rows() != 0 && uvs_.rows() != nv)
      throw InvalidArgument("MorphableModel: " + std::to_string(uvs_.rows()) + " UVs for " + std::to_string(nv) + " vertices");
    requireIndicesInRange(triangles_, nv, "MorphableModel", "triangle");
  }

  /// Builds shape (and color, when every mesh has per-vertex colors) models from meshes in
  /// dense correspondence (same vertex count; triangles and UVs taken from the first).
  static MorphableModel build(const std::vector<Mesh>& meshes, const PCABuildOptions& options = {}) {
    if (meshes.size() < 2) throw InvalidArgument("MorphableModel::build: need at least 2 meshes");
    const Index nv = Index(meshes[0].numVertices());
    bool colors = true;
    for (std::size_t i = 0; i < meshes.size(); ++i) {
      if (Index(meshes[i].numVertices()) != nv)
        throw InvalidArgument("MorphableModel::build: mesh " + std::to_string(i) + " has " +
                              std::to_string(meshes[i].numVertices()) + " vertices, mesh 0 has " + std::to_string(nv) +
                              " (meshes must be in correspondence)");
      colors = colors && meshes[i].hasColors();
    }
    RowMatrix S(Index(meshes.size()), 3 * nv), C;
    if (colors) C.resize(Index(meshes.size()), 3 * nv);
    for (std::size_t i = 0; i < meshes.size(); ++i) {
      S.row(Index(i)) = shapeVector(meshes[i]).transpose();
      if (colors) C.row(Index(i)) = colorVector(meshes[i]).transpose();
    }
    PCAModel<Scalar> shape = PCAModel<Scalar>::buildInPlace(S, options), color;
    if (colors) color = PCAModel<Scalar>::buildInPlace(C, options);
    UVs uvs = meshes[0].hasPerVertexUVs() ? meshes[0].uvs : UVs();
    return MorphableModel(std::move(shape), std::move(color), meshes[0].faces, std::move(uvs));
  }

  /// Shape vector (x1, y1, z1, ..., eq. 2.11) of any adapted mesh.
  template <class M>
  static Vector shapeVector(const M& mesh) {
    check_mesh<M>();
    using T = mesh_traits<M>;
    const std::size_t nv = T::num_vertices(mesh);
    Vector s(Index(3 * nv));
    for (std::size_t v = 0; v < nv; ++v) s.segment(Index(3 * v), 3) = T::vertex(mesh, v).template cast<Scalar>();
    return s;
  }
  /// Color vector (r1, g1, b1, ..., eq. 2.12) of a mesh with per-vertex colors.
  static Vector colorVector(const Mesh& mesh) {
    if (!mesh.hasColors()) throw InvalidArgument("MorphableModel::colorVector: mesh has no per-vertex colors");
    Vector c(Index(3 * mesh.numVertices()));
    for (Index v = 0; v < Index(mesh.numVertices()); ++v) c.segment(3 * v, 3) = mesh.colors.row(v).transpose();
    return c;
  }

  const PCAModel<Scalar>& shape() const noexcept { return shape_; }
  const PCAModel<Scalar>& color() const noexcept { return color_; }
  bool hasColor() const noexcept { return color_.dimension() > 0; }
  const Triangles& triangles() const noexcept { return triangles_; }
  const UVs& uvs() const noexcept { return uvs_; }
  Index numVertices() const noexcept { return shape_.dimension() / 3; }

  /// Mesh of shape coefficients alpha and color coefficients beta (empty beta: mean color).
  /// Colors are not clamped (a model can leave [0, 1] far from the mean).
  template <class DA, class DB>
  Mesh instance(const Eigen::MatrixBase<DA>& alpha, const Eigen::MatrixBase<DB>& beta) const {
    Mesh m = topology();
    const Vector s = shape_.instance(alpha);
    m.vertices = Eigen::Map<const typename Mesh::Points>(s.data(), numVertices(), 3);
    if (hasColor()) {
      const Vector c = beta.size() == 0 ? color_.mean() : color_.instance(beta);
      m.colors = Eigen::Map<const typename Mesh::Points>(c.data(), numVertices(), 3);
    }
    return m;
  }
  /// Mesh of shape coefficients with the mean color.
  template <class DA>
  Mesh instance(const Eigen::MatrixBase<DA>& alpha) const { return instance(alpha, Vector()); }
  /// The mean face.
  Mesh mean() const { return instance(Vector::Zero(shape_.numComponents()), Vector()); }

  /// Shape coefficients (eq. 3.12) of any adapted mesh with #V vertices.
  template <class M>
  Vector shapeCoefficients(const M& mesh) const {
    const Vector s = shapeVector(mesh);
    if (s.size() != shape_.dimension())
      throw InvalidArgument("MorphableModel::shapeCoefficients: mesh has " + std::to_string(s.size() / 3) +
                            " vertices, the model " + std::to_string(numVertices()));
    return shape_.coefficients(s);
  }
  /// Color coefficients of a mesh with per-vertex colors.
  Vector colorCoefficients(const Mesh& mesh) const {
    if (!hasColor()) throw InvalidArgument("MorphableModel::colorCoefficients: the model has no color model");
    return color_.coefficients(colorVector(mesh));
  }

private:
  Mesh topology() const {
    Mesh m;
    m.faces = triangles_;
    if (uvs_.rows() > 0) m.uvs = uvs_;
    return m;
  }

  PCAModel<Scalar> shape_, color_;
  Triangles triangles_;
  UVs uvs_;
};

}  // namespace morphage
