// Bounding boxes and triangle areas against analytic values, and the input validation the
// per-mesh measures (normals, areas, boxes, edges, sampling) share.
#include <morphage/adaptors/vector_mesh.hpp>
#include <morphage/geometry/adjacency.hpp>
#include <morphage/geometry/bounding_box.hpp>
#include <morphage/geometry/normals.hpp>
#include <morphage/geometry/surface_sampling.hpp>
#include <morphage/geometry/triangle_areas.hpp>

#include <cmath>
#include <limits>

#include "geometry/shapes.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using morphage_test::cube;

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
