/// \file boundary.hpp
/// Boundary of a triangle mesh: edges used by exactly one face, the vertices on them, and the
/// closed loops they form (e.g. the outline and the eye and mouth holes of a face mask).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "morphage/geometry/adjacency.hpp"

namespace morphage {

namespace detail {
/// Boundary half-edges oriented as in their face, in edge-list order.
inline Eigen::Matrix<std::int32_t, Eigen::Dynamic, 2, Eigen::RowMajor> boundaryEdgesOf(const TriangleMatrix& F,
                                                                                      const MeshEdges& E) {
  Eigen::Index n = 0;
  for (Eigen::Index e = 0; e < E.numEdges(); ++e) n += E.isBoundary(e) ? 1 : 0;
  Eigen::Matrix<std::int32_t, Eigen::Dynamic, 2, Eigen::RowMajor> B(n, 2);
  Eigen::Index r = 0;
  for (Eigen::Index e = 0; e < E.numEdges(); ++e) {
    if (!E.isBoundary(e)) continue;
    const std::int32_t f = E.edgeFaces(e, 0);
    for (int k = 0; k < 3; ++k)
      if (E.faceEdges(f, k) == e) {
        B(r, 0) = F(f, k);
        B(r, 1) = F(f, (k + 1) % 3);
        break;
      }
    ++r;
  }
  return B;
}
}  // namespace detail

/// Boundary edges, #B by 2, each oriented as in its only face (so for a consistently oriented
/// mesh they run head to tail around each hole). Ordered as in meshEdges(). O(#F log #F).
template <class M>
Eigen::Matrix<std::int32_t, Eigen::Dynamic, 2, Eigen::RowMajor> boundaryEdges(const M& mesh) {
  const auto F = validatedFaces(mesh, "boundaryEdges");
  return detail::boundaryEdgesOf(F, detail::meshEdgesOf(F));
}

/// Flag per vertex (#V): true when the vertex lies on a boundary edge.
template <class M>
Eigen::Array<bool, Eigen::Dynamic, 1> boundaryVertices(const M& mesh) {
  const auto F = validatedFaces(mesh, "boundaryVertices");
  const auto B = detail::boundaryEdgesOf(F, detail::meshEdgesOf(F));
  Eigen::Array<bool, Eigen::Dynamic, 1> flag =
      Eigen::Array<bool, Eigen::Dynamic, 1>::Constant(Eigen::Index(mesh_traits<M>::num_vertices(mesh)), false);
  for (Eigen::Index r = 0; r < B.rows(); ++r) flag(B(r, 0)) = flag(B(r, 1)) = true;
  return flag;
}

/// Ordered boundary loops: each loop lists vertex indices in the direction of the boundary
/// half-edges (the last vertex connects back to the first). Loops are sorted longest first
/// (ties: smaller first vertex first), each starting at the loop's first boundary edge in edge
/// order. At a vertex where several loops touch, the walk takes the lowest-numbered unused
/// outgoing edge, so every boundary edge appears in exactly one loop. Inconsistent orientations
/// can leave an open chain; it is returned as a loop that does not close. O(#F log #F).
template <class M>
std::vector<std::vector<std::int32_t>> boundaryLoops(const M& mesh) {
  const auto F = validatedFaces(mesh, "boundaryLoops");
  const auto B = detail::boundaryEdgesOf(F, detail::meshEdgesOf(F));
  const Eigen::Index nv = Eigen::Index(mesh_traits<M>::num_vertices(mesh));
  // Outgoing boundary half-edges per start vertex (CSR).
  std::vector<std::int32_t> offset(std::size_t(nv) + 1, 0), out(std::size_t(B.rows()));
  for (Eigen::Index r = 0; r < B.rows(); ++r) ++offset[std::size_t(B(r, 0)) + 1];
  for (Eigen::Index i = 0; i < nv; ++i) offset[std::size_t(i) + 1] += offset[std::size_t(i)];
  {
    std::vector<std::int32_t> fill(offset.begin(), offset.end() - 1);
    for (Eigen::Index r = 0; r < B.rows(); ++r) out[std::size_t(fill[std::size_t(B(r, 0))]++)] = std::int32_t(r);
  }
  std::vector<char> used(std::size_t(B.rows()), 0);
  std::vector<std::vector<std::int32_t>> loops;
  for (Eigen::Index start = 0; start < B.rows(); ++start) {
    if (used[std::size_t(start)]) continue;
    std::vector<std::int32_t> loop;
    const std::int32_t first = B(start, 0);
    Eigen::Index e = start;
    while (true) {
      used[std::size_t(e)] = 1;
      loop.push_back(B(e, 0));
      const std::int32_t v = B(e, 1);
      if (v == first) break;
      Eigen::Index next = -1;
      for (std::int32_t k = offset[std::size_t(v)]; k < offset[std::size_t(v) + 1]; ++k)
        if (!used[std::size_t(out[std::size_t(k)])]) {
          next = out[std::size_t(k)];
          break;
        }
      if (next < 0) {  // open chain: keep its end vertex too
        loop.push_back(v);
        break;
      }
      e = next;
    }
    loops.push_back(std::move(loop));
  }
  std::stable_sort(loops.begin(), loops.end(), [](const auto& a, const auto& b) {
    if (a.size() != b.size()) return a.size() > b.size();
    return a.front() < b.front();
  });
  return loops;
}

}  // namespace morphage
