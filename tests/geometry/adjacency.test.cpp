// Edges, vertex and vertex-face adjacency: Euler's formula on closed surfaces and equality with
// brute-force sets on an irregular mesh (holes, a non-manifold fin, an isolated vertex).
#include <morphage/geometry/adjacency.hpp>
#include <morphage/geometry/boundary.hpp>

#include <algorithm>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include "geometry/shapes.hpp"
#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("meshEdges and vertexAdjacency on closed surfaces follow Euler's formula", "[geometry][adjacency]") {
  const auto t = morphage_test::torus<double>(20, 12);
  const auto E = meshEdges(t);
  CHECK(E.numEdges() == Eigen::Index(3 * t.numFaces() / 2));
  CHECK(Eigen::Index(t.numVertices()) - E.numEdges() + Eigen::Index(t.numFaces()) == 0);  // genus 1
  CHECK((E.faceCount.array() == 2).all());
  for (Eigen::Index f = 0; f < t.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int e = E.faceEdges(f, k);
      REQUIRE(e >= 0);
      const int a = t.faces(f, k), b = t.faces(f, (k + 1) % 3);
      REQUIRE(E.edges(e, 0) == std::min(a, b));
      REQUIRE(E.edges(e, 1) == std::max(a, b));
      REQUIRE((E.edgeFaces(e, 0) == f || E.edgeFaces(e, 1) == f));
    }
  const auto A = vertexAdjacency(t);
  REQUIRE(A.rows() == Eigen::Index(t.numVertices()));
  for (Eigen::Index i = 0; i < A.rows(); ++i) CHECK(A.size(i) == 6);  // regular torus grid
  CHECK(A.entries.size() == 2 * E.numEdges());

  const auto s = morphage_test::uvSphere<double>(10, 16);
  const auto Es = meshEdges(s);
  CHECK(Eigen::Index(s.numVertices()) - Es.numEdges() + Eigen::Index(s.numFaces()) == 2);
  CHECK(boundaryEdges(s).rows() == 0);
  CHECK(boundaryLoops(s).empty());
  CHECK(!boundaryVertices(s).any());
}

TEST_CASE("Adjacency structures equal brute-force sets", "[geometry][adjacency]") {
  auto m = morphage_test::grid<double>(7, 5);
  // Make it irregular: drop some faces, add a non-manifold fin and an isolated vertex.
  TriangleMesh<double> g;
  g.vertices.resize(m.vertices.rows() + 2, 3);
  g.vertices << m.vertices, 3.5, 2.5, 1.0, 9, 9, 9;
  std::vector<Eigen::RowVector3i> faces;
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f)
    if (f % 7 != 3) faces.push_back(m.faces.row(f));
  faces.push_back(Eigen::RowVector3i(0, 1, int(m.vertices.rows())));  // fin on edge (0,1)
  g.faces.resize(Eigen::Index(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i) g.faces.row(Eigen::Index(i)) = faces[i];

  std::set<std::pair<int, int>> vv;
  std::map<std::pair<int, int>, std::vector<int>> ef;
  std::vector<std::set<int>> vf(g.vertices.rows());
  for (Eigen::Index f = 0; f < g.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = g.faces(f, k), b = g.faces(f, (k + 1) % 3);
      vv.insert({a, b});
      vv.insert({b, a});
      ef[{std::min(a, b), std::max(a, b)}].push_back(int(f));
      vf[std::size_t(a)].insert(int(f));
    }
  const auto A = vertexAdjacency(g);
  std::set<std::pair<int, int>> got;
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    const auto row = A.row(i);
    for (Eigen::Index k = 0; k < row.size(); ++k) {
      got.insert({int(i), row(k)});
      if (k > 0) REQUIRE(row(k - 1) < row(k));
    }
  }
  CHECK(got == vv);
  CHECK(A.size(g.vertices.rows() - 1) == 0);

  const auto E = meshEdges(g);
  REQUIRE(E.numEdges() == Eigen::Index(ef.size()));
  Eigen::Index e = 0;
  for (const auto& [key, fs] : ef) {  // std::map iterates in lexicographic order, as documented
    CHECK(E.edges(e, 0) == key.first);
    CHECK(E.edges(e, 1) == key.second);
    CHECK(E.faceCount(e) == int(fs.size()));
    CHECK(E.edgeFaces(e, 0) == fs[0]);
    CHECK(E.edgeFaces(e, 1) == (fs.size() > 1 ? fs[1] : -1));
    ++e;
  }
  const auto VF = vertexFaceAdjacency(g);
  for (Eigen::Index i = 0; i < VF.rows(); ++i) {
    const auto row = VF.row(i);
    CHECK(std::set<int>(row.data(), row.data() + row.size()) == vf[std::size_t(i)]);
    CHECK(std::size_t(row.size()) == vf[std::size_t(i)].size());
  }
}
