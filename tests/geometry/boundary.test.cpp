// Normals, bounding boxes, areas, adjacency, boundary, surface sampling and the point-triangle
// closest point, checked against analytic values and brute force.
#include <morphage/adaptors/eigen_mesh.hpp>
#include <morphage/adaptors/vector_mesh.hpp>
#include <morphage/core/random.hpp>
#include <morphage/geometry/adjacency.hpp>
#include <morphage/geometry/boundary.hpp>
#include <morphage/geometry/bounding_box.hpp>
#include <morphage/geometry/normals.hpp>
#include <morphage/geometry/point_triangle.hpp>
#include <morphage/geometry/surface_sampling.hpp>
#include <morphage/geometry/triangle_areas.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <sstream>

#include "geometry/shapes.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using morphage_test::kPi;

namespace {

template <class S>
using V3 = Eigen::Matrix<S, 3, 1>;

/// Independent reference: project onto the plane; inside -> that point; else the best of the
/// three segments (each by clamped projection).
template <class S>
double referenceDistance2(const V3<S>& p, const V3<S>& a, const V3<S>& b, const V3<S>& c) {
  const Eigen::Vector3d P = p.template cast<double>(), A = a.template cast<double>(), B = b.template cast<double>(),
                        C = c.template cast<double>();
  const auto seg = [&](const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
    const Eigen::Vector3d d = y - x;
    const double l2 = d.squaredNorm();
    const double t = l2 > 0 ? std::clamp((P - x).dot(d) / l2, 0.0, 1.0) : 0.0;
    return (P - (x + t * d)).squaredNorm();
  };
  double best = std::min({seg(A, B), seg(B, C), seg(C, A)});
  const Eigen::Vector3d n = (B - A).cross(C - A);
  if (n.squaredNorm() > 1e-24) {
    const Eigen::Vector3d q = P - n * ((P - A).dot(n) / n.squaredNorm());
    const double s0 = (B - A).cross(q - A).dot(n), s1 = (C - B).cross(q - B).dot(n), s2 = (A - C).cross(q - C).dot(n);
    if (s0 >= 0 && s1 >= 0 && s2 >= 0) best = std::min(best, (P - q).squaredNorm());
  }
  return best;
}

template <class S>
V3<S> randomPoint(Random& r, double s = 1.0) {
  return V3<S>(S(r.uniform(-s, s)), S(r.uniform(-s, s)), S(r.uniform(-s, s)));
}

/// Unit cube [0,1]^3 with each square split along a diagonal, outward orientation.
TriangleMesh<double> cube() {
  TriangleMesh<double> m;
  m.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.vertices.row(i) << (i & 1), (i >> 1) & 1, (i >> 2) & 1;
  m.faces.resize(12, 3);
  m.faces << 0, 2, 3, 0, 3, 1,  // z = 0 (normal -z)
      4, 5, 7, 4, 7, 6,         // z = 1
      0, 1, 5, 0, 5, 4,         // y = 0
      2, 6, 7, 2, 7, 3,         // y = 1
      0, 4, 6, 0, 6, 2,         // x = 0
      1, 3, 7, 1, 7, 5;         // x = 1
  return m;
}

}  // namespace

TEMPLATE_TEST_CASE("closestPointOnTriangle matches an independent reference", "[geometry][point_triangle]", float,
                   double) {
  using S = TestType;
  Random rng(7);
  const double tol = std::is_same<S, float>::value ? 2e-5 : 1e-12;
  int regions[7] = {0, 0, 0, 0, 0, 0, 0};
  for (int it = 0; it < 4000; ++it) {
    const V3<S> a = randomPoint<S>(rng), b = randomPoint<S>(rng), c = randomPoint<S>(rng), p = randomPoint<S>(rng, 2.0);
    const auto r = closestPointOnTriangle(p, a, b, c);
    ++regions[int(r.region)];
    const double ref = referenceDistance2(p, a, b, c);
    REQUIRE(double(r.squaredDistance) == Approx(ref).margin(tol).epsilon(tol));
    // The point is the barycentric combination, the weights a partition of unity.
    REQUIRE(r.barycentric.minCoeff() >= S(0));
    REQUIRE(double(r.barycentric.sum()) == Approx(1.0).margin(tol));
    const V3<S> q = r.barycentric(0) * a + r.barycentric(1) * b + r.barycentric(2) * c;
    REQUIRE((q - r.point).norm() <= S(10 * tol + 1e-6));
    REQUIRE(double((p - r.point).squaredNorm()) == Approx(double(r.squaredDistance)).margin(tol));
  }
  // Random configurations reach every Voronoi region.
  for (int k = 0; k < 7; ++k) CHECK(regions[k] > 0);
}

TEST_CASE("closestPointOnTriangle: regions, exact cases and degenerate triangles", "[geometry][point_triangle]") {
  using V = Eigen::Vector3d;
  const V a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  auto r = closestPointOnTriangle(V(0.25, 0.25, 2.0), a, b, c);
  CHECK(r.region == TriangleRegion::Face);
  CHECK(r.squaredDistance == Approx(4.0));
  CHECK(r.barycentric.isApprox(V(0.5, 0.25, 0.25)));
  r = closestPointOnTriangle(V(-1, -1, 0), a, b, c);
  CHECK(r.region == TriangleRegion::VertexA);
  CHECK(r.squaredDistance == Approx(2.0));
  r = closestPointOnTriangle(V(2, -1, 0), a, b, c);
  CHECK(r.region == TriangleRegion::VertexB);
  r = closestPointOnTriangle(V(-0.5, 3, 1), a, b, c);
  CHECK(r.region == TriangleRegion::VertexC);
  r = closestPointOnTriangle(V(0.5, -2, 0), a, b, c);
  CHECK(r.region == TriangleRegion::EdgeAB);
  CHECK(r.point.isApprox(V(0.5, 0, 0)));
  r = closestPointOnTriangle(V(-3, 0.5, 0), a, b, c);
  CHECK(r.region == TriangleRegion::EdgeCA);
  CHECK(r.barycentric.isApprox(V(0.5, 0, 0.5)));
  r = closestPointOnTriangle(V(1, 1, 0), a, b, c);
  CHECK(r.region == TriangleRegion::EdgeBC);
  CHECK(r.squaredDistance == Approx(0.5));

  // Eigen expressions (rows of a vertex matrix) go through the MatrixBase overload.
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> P(4, 3);
  P << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0.25, 0.25, 2.0;
  const auto rx = closestPointOnTriangle(P.row(3).transpose(), P.row(0).transpose(), P.row(1).transpose(),
                                         P.row(2).transpose());
  CHECK(rx.squaredDistance == Approx(4.0));
  CHECK(rx.region == TriangleRegion::Face);

  // Degenerate: collinear and coincident corners give finite, exact segment/point distances.
  const auto d = closestPointOnTriangle(V(0.5, 1, 0), V(0, 0, 0), V(1, 0, 0), V(2, 0, 0));
  CHECK(std::isfinite(d.squaredDistance));
  CHECK(d.squaredDistance == Approx(1.0));
  CHECK(d.barycentric.allFinite());
  CHECK(d.point.isApprox(V(0.5, 0, 0)));
  const auto e = closestPointOnTriangle(V(1, 2, 2), V(1, 1, 1), V(1, 1, 1), V(1, 1, 1));
  CHECK(e.squaredDistance == Approx(2.0));
  CHECK(e.point.isApprox(V(1, 1, 1)));
  CHECK(e.barycentric.sum() == Approx(1.0));
}

TEST_CASE("faceNormals and vertexNormals on a sphere point outwards", "[geometry][normals]") {
  const auto m = morphage_test::uvSphere<double>(24, 48);
  const auto FN = faceNormals(m);
  REQUIRE(FN.rows() == Eigen::Index(m.numFaces()));
  for (Eigen::Index f = 0; f < FN.rows(); ++f) {
    const Eigen::Vector3d c =
        (m.vertices.row(m.faces(f, 0)) + m.vertices.row(m.faces(f, 1)) + m.vertices.row(m.faces(f, 2))).transpose() / 3;
    REQUIRE(FN.row(f).norm() == Approx(1.0));
    REQUIRE(FN.row(f).dot(c.normalized()) > 0.99);
  }
  for (auto w : {NormalWeighting::Uniform, NormalWeighting::Area, NormalWeighting::Angle}) {
    std::vector<std::int32_t> none;
    const auto N = vertexNormals(m, w, &none);
    CHECK(none.empty());
    double worst = 1;
    for (Eigen::Index i = 0; i < N.rows(); ++i) worst = std::min(worst, N.row(i).dot(m.vertices.row(i).normalized()));
    CHECK(worst > 0.999);
  }
}

TEST_CASE("Angle weighting is tessellation-independent at a cube corner, area weighting is not",
          "[geometry][normals]") {
  const auto m = cube();
  const Eigen::Vector3d diag = Eigen::Vector3d::Ones().normalized();
  const auto NA = vertexNormals(m, NormalWeighting::Angle);
  const auto NR = vertexNormals(m, NormalWeighting::Area);
  // Vertex 7 = (1,1,1): each incident square meets it with a total angle of 90 degrees, but
  // the number of triangles (and their area) per square differs with the diagonal.
  CHECK((NA.row(7).transpose() - diag).norm() < 1e-12);
  CHECK((NA.row(0).transpose() + diag).norm() < 1e-12);
  int biased = 0;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d expect = (m.vertices.row(i).transpose() - Eigen::Vector3d::Constant(0.5)).normalized();
    CHECK((NA.row(i).transpose() - expect).norm() < 1e-12);
    biased += (NR.row(i).transpose() - expect).norm() > 1e-3 ? 1 : 0;
  }
  CHECK(biased > 0);
}

TEMPLATE_TEST_CASE("Normals never produce NaN: degenerate faces skipped, isolated vertices reported",
                   "[geometry][normals]", float, double) {
  using S = TestType;
  VectorMesh<S> m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}, {1e-30f, 0, 0}};
  m.triangles = {{0, 1, 2}, {4, 5, 6}, {0, 1, 1}, {0, 7, 2}};  // a good face, collinear, repeated, tiny
  const auto FN = faceNormals(m);
  REQUIRE(FN.allFinite());
  CHECK((FN.row(0).transpose() - V3<S>(0, 0, 1)).norm() < 1e-6);
  CHECK(FN.row(1).isZero());
  CHECK(FN.row(2).isZero());
  for (auto w : {NormalWeighting::Uniform, NormalWeighting::Area, NormalWeighting::Angle}) {
    std::vector<std::int32_t> isolated;
    const auto N = vertexNormals(m, w, &isolated);
    REQUIRE(N.allFinite());
    // 3 is unreferenced; 4, 5, 6 only touch a collinear face.
    std::vector<std::int32_t> expect = {3, 4, 5, 6};
    if (FN.row(3).isZero()) expect.push_back(7);  // in float the tiny face underflows
    CHECK(isolated == expect);
    for (int i : {0, 1, 2}) CHECK((N.row(i).transpose() - V3<S>(0, 0, 1)).norm() < 1e-5);
    for (int i : isolated) CHECK(N.row(i).isZero());
  }
}

TEST_CASE("Normals, areas and boxes reject bad input", "[geometry][validation]") {
  VectorMesh<double> m;
  m.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 3}};
  CHECK_THROWS_AS(faceNormals(m), InvalidArgument);
  CHECK_THROWS_WITH(vertexNormals(m), Catch::Contains("references vertex 3"));
  CHECK_THROWS_AS(triangleAreas(m), InvalidArgument);
  CHECK_THROWS_AS(meshEdges(m), InvalidArgument);
  m.triangles = {{0, 1, 2}};
  m.points[1][0] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(faceNormals(m), Catch::Contains("non-finite"));
  CHECK_THROWS_AS(boundingBox(m), InvalidArgument);
  CHECK_THROWS_AS(sampleSurface(m, 10, std::uint64_t(1)), InvalidArgument);
}

TEMPLATE_TEST_CASE("boundingBox and triangleAreas: analytic values", "[geometry][bbox][areas]", float, double) {
  using S = TestType;
  const auto sphere = morphage_test::uvSphere<S>(64, 128, 2.0);
  const auto box = boundingBox(sphere);
  CHECK(double(box.min().z()) == Approx(-2.0));
  CHECK(double(box.max().z()) == Approx(2.0));
  CHECK(double(box.max().x()) == Approx(2.0).epsilon(1e-3));
  // Brute-force min/max of the vertex matrix.
  CHECK((box.min().transpose() - sphere.vertices.colwise().minCoeff()).norm() == 0);
  CHECK((box.max().transpose() - sphere.vertices.colwise().maxCoeff()).norm() == 0);
  const auto c = cube().cast<S>();
  CHECK(double(boundingBoxDiagonal(c)) == Approx(std::sqrt(3.0)));
  CHECK(boundingBox(TriangleMesh<S>()).isEmpty());
  CHECK(boundingBoxDiagonal(TriangleMesh<S>()) == S(0));

  const auto A = triangleAreas(c);
  for (Eigen::Index f = 0; f < A.size(); ++f) CHECK(double(A(f)) == Approx(0.5));
  CHECK(double(surfaceArea(c)) == Approx(6.0));
  // Inscribed polyhedron converges to 4 pi r^2 from below.
  const double area = double(surfaceArea(sphere));
  CHECK(area < 4 * kPi * 4);
  CHECK(area == Approx(4 * kPi * 4).epsilon(2e-3));
}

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
  // Minimal OBJ reading here (v and f only) keeps geometry tests independent of io/.
  std::ifstream in(path);
  std::vector<std::array<double, 3>> pts;
  std::vector<std::array<std::int32_t, 3>> tris;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string tag;
    ss >> tag;
    if (tag == "v") {
      std::array<double, 3> p{};
      ss >> p[0] >> p[1] >> p[2];
      pts.push_back(p);
    } else if (tag == "f") {
      std::array<std::int32_t, 3> t{};
      for (int k = 0; k < 3; ++k) {
        std::string tok;
        ss >> tok;
        t[std::size_t(k)] = std::stoi(tok.substr(0, tok.find('/'))) - 1;
      }
      tris.push_back(t);
    }
  }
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

TEMPLATE_TEST_CASE("sampleSurface: deterministic, area-proportional, uniform inside faces", "[geometry][sampling]",
                   float, double) {
  using S = TestType;
  // Two triangles with areas 1 and 3 plus a zero-area one that must never be picked.
  VectorMesh<S> m;
  m.points = {{0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {0, 0, 1}, {3, 0, 1}, {0, 2, 1}, {5, 5, 5}, {6, 6, 6}, {7, 7, 7}};
  m.triangles = {{0, 1, 2}, {6, 7, 8}, {3, 4, 5}};
  const std::size_t n = 40000;
  const auto s1 = sampleSurface(m, n, std::uint64_t(99));
  const auto s2 = sampleSurface(m, n, std::uint64_t(99));
  const auto s3 = sampleSurface(m, n, std::uint64_t(100));
  CHECK(s1.points == s2.points);
  CHECK(s1.faces == s2.faces);
  CHECK(!(s1.faces == s3.faces));
  std::size_t big = 0;
  Eigen::Vector3d meanBig = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const int f = s1.faces(Eigen::Index(i));
    REQUIRE(f != 1);
    const auto w = s1.barycentric.row(Eigen::Index(i));
    REQUIRE(w.minCoeff() >= S(0));
    REQUIRE(double(w.sum()) == Approx(1.0).margin(1e-6));
    V3<S> p = V3<S>::Zero();
    for (int k = 0; k < 3; ++k) {
      const auto& q = m.points[std::size_t(m.triangles[std::size_t(f)][std::size_t(k)])];
      p += w(k) * V3<S>(q[0], q[1], q[2]);
    }
    REQUIRE((p - s1.points.row(Eigen::Index(i)).transpose()).norm() < 1e-5);
    if (f == 2) {
      ++big;
      meanBig += s1.points.row(Eigen::Index(i)).transpose().template cast<double>();
    }
  }
  // Binomial: p = 3/4, sd = sqrt(p(1-p)/n) = 0.0022; allow 5 sd.
  CHECK(double(big) / n == Approx(0.75).margin(0.011));
  // Uniform density inside a triangle has the centroid as its mean (sd of a coordinate / sqrt(n)).
  meanBig /= double(big);
  CHECK((meanBig - Eigen::Vector3d(1.0, 2.0 / 3.0, 1.0)).norm() < 0.02);
  CHECK_THROWS_AS(sampleSurface(VectorMesh<S>{{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}, {{0, 1, 2}}}, 5, std::uint64_t(1)),
                  InvalidArgument);
  CHECK(sampleSurface(VectorMesh<S>{{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}, {{0, 1, 2}}}, 0, std::uint64_t(1)).points.rows() == 0);
}

TEST_CASE("sampleSurface on a sphere is uniform by area (hemisphere and band fractions)", "[geometry][sampling]") {
  const auto s = morphage_test::uvSphere<double>(32, 64);
  Eigen::MatrixXd V = s.vertices;
  Eigen::MatrixXi F = s.faces.cast<int>();
  const auto view = makeEigenMeshView(V, F);
  Random rng(3);
  const auto samples = sampleSurface(view, 50000, rng);
  // On a sphere, z is uniform in [-1, 1] (Archimedes): check the 4 quartile bands.
  int bands[4] = {0, 0, 0, 0};
  for (Eigen::Index i = 0; i < samples.points.rows(); ++i) {
    const double z = samples.points(i, 2) / samples.points.row(i).norm();
    bands[std::min(3, int((z + 1) * 2))]++;
  }
  for (int b : bands) CHECK(b / 50000.0 == Approx(0.25).margin(0.01));
}
