/// \file adjacency.hpp
/// Mesh connectivity in compressed (CSR) form: vertex-vertex neighbours, the edge list with the
/// faces on each edge, and the faces around each vertex. Built once in O(#F log #F); queries are
/// array lookups.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "morphage/geometry/mesh_arrays.hpp"

namespace morphage {

/// Compressed rows: entries of row i are `entries(offsets(i)) .. entries(offsets(i+1) - 1)`.
struct CompressedAdjacency {
  IndexVector offsets;  ///< #rows + 1, non-decreasing, offsets(0) = 0
  IndexVector entries;  ///< offsets(#rows) entries, ascending within each row

  /// Number of rows (vertices).
  Eigen::Index rows() const noexcept { return offsets.size() > 0 ? offsets.size() - 1 : 0; }
  /// Entries of row i (a view into `entries`).
  auto row(Eigen::Index i) const { return entries.segment(offsets(i), offsets(i + 1) - offsets(i)); }
  /// Number of entries of row i (for vertex-vertex: the valence).
  std::int32_t size(Eigen::Index i) const { return offsets(i + 1) - offsets(i); }
};

/// Undirected edges of a triangle mesh and the faces that share them.
struct MeshEdges {
  /// #E by 2 vertex indices with edges(e,0) < edges(e,1), sorted lexicographically.
  Eigen::Matrix<std::int32_t, Eigen::Dynamic, 2, Eigen::RowMajor> edges;
  /// #E by 2: the first two incident faces in face order; -1 where there are fewer (a boundary
  /// edge has edgeFaces(e,1) = -1).
  Eigen::Matrix<std::int32_t, Eigen::Dynamic, 2, Eigen::RowMajor> edgeFaces;
  /// #E: number of incident faces (1 boundary, 2 interior manifold, more: non-manifold).
  IndexVector faceCount;
  /// #F by 3: index of the edge from corner k to corner (k+1) % 3, or -1 when the two corners
  /// are the same vertex (a degenerate face).
  Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor> faceEdges;

  Eigen::Index numEdges() const noexcept { return edges.rows(); }
  bool isBoundary(Eigen::Index e) const { return faceCount(e) == 1; }
  bool isManifold(Eigen::Index e) const { return faceCount(e) <= 2; }
};

namespace detail {
/// Builds the edge structure from validated faces.
inline MeshEdges meshEdgesOf(const TriangleMatrix& F) {
  struct HalfEdge {
    std::int32_t lo, hi, face;
    std::int8_t corner;
  };
  std::vector<HalfEdge> he;
  he.reserve(std::size_t(F.rows()) * 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const std::int32_t a = F(f, k), b = F(f, (k + 1) % 3);
      if (a == b) continue;
      he.push_back({std::min(a, b), std::max(a, b), std::int32_t(f), std::int8_t(k)});
    }
  std::sort(he.begin(), he.end(), [](const HalfEdge& x, const HalfEdge& y) {
    if (x.lo != y.lo) return x.lo < y.lo;
    if (x.hi != y.hi) return x.hi < y.hi;
    if (x.face != y.face) return x.face < y.face;
    return x.corner < y.corner;
  });
  std::size_t ne = 0;
  for (std::size_t i = 0; i < he.size(); ++i)
    if (i == 0 || he[i].lo != he[i - 1].lo || he[i].hi != he[i - 1].hi) ++ne;
  MeshEdges E;
  E.edges.resize(Eigen::Index(ne), 2);
  E.edgeFaces.setConstant(Eigen::Index(ne), 2, -1);
  E.faceCount.setZero(Eigen::Index(ne));
  E.faceEdges.setConstant(F.rows(), 3, -1);
  Eigen::Index e = -1;
  for (std::size_t i = 0; i < he.size(); ++i) {
    if (i == 0 || he[i].lo != he[i - 1].lo || he[i].hi != he[i - 1].hi) {
      ++e;
      E.edges(e, 0) = he[i].lo;
      E.edges(e, 1) = he[i].hi;
    }
    const std::int32_t c = E.faceCount(e)++;
    if (c < 2) E.edgeFaces(e, c) = he[i].face;
    E.faceEdges(he[i].face, he[i].corner) = std::int32_t(e);
  }
  return E;
}

/// CSR from (row, entry) pairs, sorted and de-duplicated.
inline CompressedAdjacency compressPairs(std::vector<std::pair<std::int32_t, std::int32_t>>& pairs,
                                         Eigen::Index rows) {
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  CompressedAdjacency A;
  A.offsets.setZero(rows + 1);
  A.entries.resize(Eigen::Index(pairs.size()));
  for (const auto& p : pairs) ++A.offsets(p.first + 1);
  for (Eigen::Index i = 0; i < rows; ++i) A.offsets(i + 1) += A.offsets(i);
  for (std::size_t k = 0; k < pairs.size(); ++k) A.entries(Eigen::Index(k)) = pairs[k].second;
  return A;
}

inline CompressedAdjacency vertexAdjacencyOf(const TriangleMatrix& F, Eigen::Index numVertices) {
  std::vector<std::pair<std::int32_t, std::int32_t>> pairs;
  pairs.reserve(std::size_t(F.rows()) * 6);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const std::int32_t a = F(f, k), b = F(f, (k + 1) % 3);
      if (a == b) continue;
      pairs.emplace_back(a, b);
      pairs.emplace_back(b, a);
    }
  return compressPairs(pairs, numVertices);
}

inline CompressedAdjacency vertexFaceAdjacencyOf(const TriangleMatrix& F, Eigen::Index numVertices) {
  std::vector<std::pair<std::int32_t, std::int32_t>> pairs;
  pairs.reserve(std::size_t(F.rows()) * 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) pairs.emplace_back(F(f, k), std::int32_t(f));
  return compressPairs(pairs, numVertices);
}
}  // namespace detail

/// Vertex-vertex adjacency: row i lists the distinct vertices sharing an edge with vertex i,
/// ascending. Isolated vertices have empty rows. O(#F log #F).
template <class M>
CompressedAdjacency vertexAdjacency(const M& mesh) {
  const auto F = validatedFaces(mesh, "vertexAdjacency");
  return detail::vertexAdjacencyOf(F, Eigen::Index(mesh_traits<M>::num_vertices(mesh)));
}

/// Vertex-face adjacency: row i lists the faces that have vertex i as a corner, ascending, each
/// once. O(#F log #F).
template <class M>
CompressedAdjacency vertexFaceAdjacency(const M& mesh) {
  const auto F = validatedFaces(mesh, "vertexFaceAdjacency");
  return detail::vertexFaceAdjacencyOf(F, Eigen::Index(mesh_traits<M>::num_vertices(mesh)));
}

/// Edge list with face incidence and the face-to-edge map. O(#F log #F).
template <class M, std::enable_if_t<!is_eigen_dense_v<M>, int> = 0>
MeshEdges meshEdges(const M& mesh) {
  return detail::meshEdgesOf(validatedFaces(mesh, "meshEdges"));
}

/// vertexAdjacency() of the triangles F (#F by 3) over numVertices vertices, libigl style.
template <class DF>
CompressedAdjacency vertexAdjacency(const Eigen::MatrixBase<DF>& F, Eigen::Index numVertices) {
  return detail::vertexAdjacencyOf(validatedTriangles(F, numVertices, "vertexAdjacency"), numVertices);
}

/// vertexFaceAdjacency() of the triangles F (#F by 3) over numVertices vertices.
template <class DF>
CompressedAdjacency vertexFaceAdjacency(const Eigen::MatrixBase<DF>& F, Eigen::Index numVertices) {
  return detail::vertexFaceAdjacencyOf(validatedTriangles(F, numVertices, "vertexFaceAdjacency"), numVertices);
}

/// meshEdges() of the triangles F (#F by 3); indices must be >= 0 (the vertex count is not needed).
template <class DF>
MeshEdges meshEdges(const Eigen::MatrixBase<DF>& F) {
  const long long maxIndex = F.size() > 0 ? static_cast<long long>(F.maxCoeff()) : -1;
  return detail::meshEdgesOf(validatedTriangles(F, Eigen::Index(maxIndex + 1), "meshEdges"));
}

}  // namespace morphage
