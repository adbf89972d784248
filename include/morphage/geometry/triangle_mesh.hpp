/// \file triangle_mesh.hpp
/// The library's own mesh: positions, triangles and optional per-vertex attributes. Algorithms
/// take any adapted mesh (traits/mesh_traits.hpp); this type is what readers return.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>

#include "morphage/core/error.hpp"
#include "morphage/traits/mesh_traits.hpp"

namespace morphage {

/// Triangle mesh with optional texture coordinates, normals and colors.
///
/// UVs come in two layouts, as in libigl (TC/FTC): per vertex (`uvs` has #V rows and `uvFaces`
/// is empty) or per corner (`uvFaces` is #F by 3 indexing rows of `uvs`, for meshes with seams).
template <class Scalar_>
struct TriangleMesh {
  using Scalar = Scalar_;
  using Index = std::int32_t;
  using Points = Eigen::Matrix<Scalar, Eigen::Dynamic, 3, Eigen::RowMajor>;
  using Triangles = Eigen::Matrix<Index, Eigen::Dynamic, 3, Eigen::RowMajor>;
  using UVs = Eigen::Matrix<Scalar, Eigen::Dynamic, 2, Eigen::RowMajor>;

  Points vertices;     ///< #V by 3 positions
  Triangles faces;     ///< #F by 3 vertex indices, counter-clockwise seen from outside
  UVs uvs;             ///< #V by 2 (per vertex) or #T by 2 (with uvFaces); empty if none
  Triangles uvFaces;   ///< #F by 3 indices into uvs, or empty for per-vertex UVs
  Points normals;      ///< #V by 3 unit normals, or empty
  Points colors;       ///< #V by 3 RGB in [0, 1], or empty
  std::string textureFile;  ///< texture image named by the file (OBJ map_Kd), or empty

  std::size_t numVertices() const noexcept { return std::size_t(vertices.rows()); }
  std::size_t numFaces() const noexcept { return std::size_t(faces.rows()); }
  bool hasUVs() const noexcept { return uvs.rows() > 0; }
  bool hasPerVertexUVs() const noexcept { return hasUVs() && uvFaces.rows() == 0 && uvs.rows() == vertices.rows(); }
  bool hasNormals() const noexcept { return normals.rows() == vertices.rows() && normals.rows() > 0; }
  bool hasColors() const noexcept { return colors.rows() == vertices.rows() && colors.rows() > 0; }

  /// Throws InvalidArgument when an index is out of range, an attribute has the wrong row count
  /// or a coordinate is not finite. Readers call it; so should code that builds meshes by hand.
  void validate(const std::string& what = "TriangleMesh") const {
    morphage::requireFinite(vertices, what + " vertices");
    const Index nv = Index(vertices.rows());
    requireIndicesInRange(faces, nv, what);
    if (uvFaces.rows() > 0) {
      if (uvFaces.rows() != faces.rows())
        throw InvalidArgument(what + ": uvFaces has " + std::to_string(uvFaces.rows()) + " rows, expected " +
                              std::to_string(faces.rows()));
      requireIndicesInRange(uvFaces, uvs.rows(), what, "uv face", "uv", "uvs");
    } else if (uvs.rows() > 0 && uvs.rows() != vertices.rows()) {
      throw InvalidArgument(what + ": " + std::to_string(uvs.rows()) + " per-vertex UVs for " +
                            std::to_string(vertices.rows()) + " vertices");
    }
    if (normals.rows() > 0 && normals.rows() != vertices.rows())
      throw InvalidArgument(what + ": " + std::to_string(normals.rows()) + " normals for " +
                            std::to_string(vertices.rows()) + " vertices");
    if (colors.rows() > 0 && colors.rows() != vertices.rows())
      throw InvalidArgument(what + ": " + std::to_string(colors.rows()) + " colors for " +
                            std::to_string(vertices.rows()) + " vertices");
  }

  /// Same mesh in another scalar type.
  template <class S>
  TriangleMesh<S> cast() const {
    TriangleMesh<S> m;
    m.vertices = vertices.template cast<S>();
    m.faces = faces;
    m.uvs = uvs.template cast<S>();
    m.uvFaces = uvFaces;
    m.normals = normals.template cast<S>();
    m.colors = colors.template cast<S>();
    m.textureFile = textureFile;
    return m;
  }
};

template <class S>
struct mesh_traits<TriangleMesh<S>> {
  using scalar = S;
  using index = typename TriangleMesh<S>::Index;
  static std::size_t num_vertices(const TriangleMesh<S>& m) { return m.numVertices(); }
  static std::size_t num_faces(const TriangleMesh<S>& m) { return m.numFaces(); }
  static Eigen::Matrix<S, 3, 1> vertex(const TriangleMesh<S>& m, std::size_t i) {
    return m.vertices.row(Eigen::Index(i)).transpose();
  }
  static std::array<index, 3> face(const TriangleMesh<S>& m, std::size_t f) {
    const auto r = m.faces.row(Eigen::Index(f));
    return {r(0), r(1), r(2)};
  }
  static void set_vertex(TriangleMesh<S>& m, std::size_t i, const Eigen::Matrix<S, 3, 1>& p) {
    m.vertices.row(Eigen::Index(i)) = p.transpose();
  }
};

}  // namespace morphage
