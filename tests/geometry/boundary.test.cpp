// Boundary edges, vertices and loops: one ordered loop on an open grid, holes longest first, and
// the canonical face mesh (Euler characteristic, a single 36-edge loop).
#include <morphage/adaptors/vector_mesh.hpp>
#include <morphage/geometry/adjacency.hpp>
#include <morphage/geometry/boundary.hpp>

#include <array>
#include <numeric>
#include <set>
#include <utility>
#include <vector>

#include "geometry/geometry_support.hpp"
#include "geometry/shapes.hpp"
#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("Boundary of an open grid is one ordered loop", "[geometry][boundary]") {
  const int nx = 6, ny = 4;
  const auto g = morphage_test::grid<float>(nx, ny);
  const auto B = boundaryEdges(g);
  CHECK(B.rows() == 2 * (nx + ny));
  const auto flag = boundaryVertices(g);
  int count = 0;
  for (Eigen::Index i = 0; i < flag.size(); ++i) {
    const float x = g.vertices(i, 0), y = g.vertices(i, 1);
    const bool onBorder = x == 0 || y == 0 || x == nx || y == ny;
    CHECK(flag(i) == onBorder);
    count += flag(i) ? 1 : 0;
  }
  CHECK(count == 2 * (nx + ny));
  const auto loops = boundaryLoops(g);
  REQUIRE(loops.size() == 1);
  const auto& L = loops[0];
  REQUIRE(L.size() == std::size_t(2 * (nx + ny)));
  // Consecutive vertices are joined by a boundary edge in its face's orientation: the loop
  // runs counter-clockwise (positive signed area) for an upward-facing grid.
  std::set<std::pair<int, int>> directed;
  for (Eigen::Index r = 0; r < B.rows(); ++r) directed.insert({B(r, 0), B(r, 1)});
  double area2 = 0;
  for (std::size_t i = 0; i < L.size(); ++i) {
    const int a = L[i], b = L[(i + 1) % L.size()];
    CHECK(directed.count({a, b}) == 1);
    area2 += double(g.vertices(a, 0)) * g.vertices(b, 1) - double(g.vertices(b, 0)) * g.vertices(a, 1);
  }
  CHECK(area2 / 2 == Approx(nx * ny));
}

TEST_CASE("Boundary loops of a grid with holes, longest first", "[geometry][boundary]") {
  // 9x9 grid; remove the two triangles of cells (2,2) and (6,5) and (6,6): two holes of
  // perimeter 4 and 6.
  const auto g = morphage_test::grid<double>(9, 9);
  TriangleMesh<double> h;
  h.vertices = g.vertices;
  std::vector<Eigen::RowVector3i> keep;
  for (Eigen::Index f = 0; f < g.faces.rows(); ++f) {
    const int cell = int(f / 2), ci = cell % 9, cj = cell / 9;
    if ((ci == 2 && cj == 2) || (ci == 6 && (cj == 5 || cj == 6))) continue;
    keep.push_back(g.faces.row(f));
  }
  h.faces.resize(Eigen::Index(keep.size()), 3);
  for (std::size_t i = 0; i < keep.size(); ++i) h.faces.row(Eigen::Index(i)) = keep[i];
  const auto loops = boundaryLoops(h);
  REQUIRE(loops.size() == 3);
  CHECK(loops[0].size() == 36);
  CHECK(loops[1].size() == 6);
  CHECK(loops[2].size() == 4);
  std::size_t total = 0;
  for (const auto& l : loops) total += l.size();
  CHECK(Eigen::Index(total) == boundaryEdges(h).rows());
}

TEST_CASE("Boundary of the canonical face mesh", "[geometry][boundary][data]") {
  const std::string path = morphage_test::dataPath("canonical_face.obj");
  if (!morphage_test::fileExists(path)) {
    WARN("tests/data/canonical_face.obj missing; skipped");
    return;
  }
  // Minimal OBJ reading (v and f only) keeps geometry tests independent of io/.
  std::vector<std::array<double, 3>> pts;
  std::vector<std::array<std::int32_t, 3>> tris;
  REQUIRE(morphage_test::readObjTriangles(path, pts, tris));
  VectorMesh<double, std::int32_t> m{pts, tris};
  REQUIRE(pts.size() == 468);
  REQUIRE(tris.size() == 898);
  const auto E = meshEdges(m);
  CHECK((E.faceCount.array() <= 2).all());  // a manifold mask
  const auto loops = boundaryLoops(m);
  REQUIRE(!loops.empty());
  std::size_t total = 0;
  for (const auto& l : loops) {
    total += l.size();
    CHECK(l.size() >= 3);
  }
  CHECK(Eigen::Index(total) == boundaryEdges(m).rows());
  // Euler characteristic of c connected orientable genus-0 pieces with b boundary loops:
  // chi = V - E + F = 2c - b.
  std::vector<int> parent(pts.size());
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](int x) {
    while (parent[std::size_t(x)] != x) x = parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])];
    return x;
  };
  for (const auto& t : tris)
    for (int k = 0; k < 3; ++k) parent[std::size_t(find(t[std::size_t(k)]))] = find(t[std::size_t((k + 1) % 3)]);
  long components = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) components += find(int(i)) == int(i) ? 1 : 0;
  const long chi = long(pts.size()) - long(E.numEdges()) + long(tris.size());
  CHECK(chi == 2 * components - long(loops.size()));
  // The MediaPipe mask is one disc (eyes and mouth are closed): a single loop of 36 edges
  // (counted independently with a short Python script over the OBJ).
  CHECK(components == 1);
  CHECK(loops.size() == 1);
  CHECK(loops[0].size() == 36);
}
