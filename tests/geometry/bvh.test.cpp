// BVH ray casting against brute force and analytic surfaces.
#include <morphage/core/random.hpp>
#include <morphage/geometry/bvh.hpp>
#include <morphage/geometry/bounding_box.hpp>
#include <morphage/geometry/normals.hpp>

#include <cmath>

#include "geometry/geometry_support.hpp"
#include "geometry/shapes.hpp"
#include "support/test_support.hpp"

using namespace morphage;

namespace {

template <class S>
Eigen::Matrix<S, 3, 1> randomUnit(Random& r) {
  Eigen::Vector3d d;
  do d = Eigen::Vector3d(r.normal(), r.normal(), r.normal());
  while (d.norm() < 1e-6);
  return d.normalized().cast<S>();
}

/// Rays from random points in a box around the mesh towards random points near its centre
/// (most hit, some miss), plus fully random directions.
template <class S>
std::vector<Ray<S>> randomRays(const Eigen::AlignedBox<S, 3>& box, std::size_t n, std::uint64_t seed) {
  Random r(seed);
  std::vector<Ray<S>> rays(n);
  const Eigen::Matrix<S, 3, 1> c = box.center(), d = box.diagonal();
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Matrix<S, 3, 1> o, t;
    for (int k = 0; k < 3; ++k) {
      o(k) = c(k) + S(r.uniform(-1.0, 1.0)) * d(k);
      t(k) = c(k) + S(r.uniform(-0.4, 0.4)) * d(k);
    }
    rays[i].origin = o;
    rays[i].direction = (i % 5 == 4) ? randomUnit<S>(r) : Eigen::Matrix<S, 3, 1>((t - o).normalized());
  }
  return rays;
}

/// One ray through every query path against brute force: the wide float-box traversal with its
/// float triangle prefilter (intersect, occluded) and the binary S-precision traversal. Returns
/// the brute-force hit.
template <class S>
RayHit<S> checkAllPaths(const BVH<S>& bvh, const Ray<S>& ray) {
  const auto b = bvh.intersectBruteForce(ray);
  const auto a = bvh.intersect(ray);
  REQUIRE(a.face == b.face);
  REQUIRE(bvh.intersectBinary(ray).face == b.face);
  if (b.hit()) {
    REQUIRE(a.t == b.t);
    REQUIRE(a.u == b.u);
    REQUIRE(a.v == b.v);
  }
  REQUIRE(bvh.occluded(ray) == b.hit());
  REQUIRE(bvh.occludedBinary(ray) == b.hit());
  return b;
}

template <class S, class M>
void compareWithBruteForce(const M& mesh, std::size_t nrays, std::uint64_t seed, std::size_t* hits = nullptr) {
  const BVH<S> bvh(mesh);
  REQUIRE(bvh.numTriangles() == mesh.numFaces());
  const auto rays = randomRays<S>(boundingBox(mesh), nrays, seed);
  std::size_t nh = 0;
  for (const auto& ray : rays) {
    const auto b = checkAllPaths(bvh, ray);
    nh += b.hit() ? 1 : 0;
    // Any-hit respects tMax: shorten the ray to just before the closest hit.
    if (b.hit() && b.t > S(1e-3)) {
      Ray<S> shorter = ray;
      shorter.tMax = b.t * S(0.999);
      REQUIRE(bvh.occluded(shorter) == bvh.intersectBruteForce(shorter).hit());
      REQUIRE(bvh.intersect(shorter).face == bvh.intersectBruteForce(shorter).face);
    }
  }
  if (hits) *hits = nh;
}

}  // namespace

TEMPLATE_TEST_CASE("BVH closest and any hit equal brute force on a sphere and a torus", "[geometry][bvh]", float,
                   double) {
  using S = TestType;
  std::size_t hits = 0;
  compareWithBruteForce<S>(morphage_test::uvSphere<S>(40, 80), 3000, 11, &hits);
  CHECK(hits > 1500);  // the workload exercises hits, not just misses
  compareWithBruteForce<S>(morphage_test::torus<S>(60, 30), 3000, 12, &hits);
  CHECK(hits > 1000);
}

TEST_CASE("BVH hit points agree with the analytic sphere", "[geometry][bvh]") {
  const int rings = 64, segs = 128;
  const auto s = morphage_test::uvSphere<double>(rings, segs);
  const BVH<double> bvh(s);
  // Inscribed polyhedron: its surface lies between radius cos(pi/rings)-ish and 1.
  const double sag = 1.0 - std::cos(kPi / rings) * std::cos(kPi / segs);
  Random r(5);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d o = 3.0 * randomUnit<double>(r);
    const Eigen::Vector3d target = 0.5 * randomUnit<double>(r);
    Ray<double> ray;
    ray.origin = o;
    ray.direction = (target - o).normalized();
    const auto h = bvh.intersect(ray);
    REQUIRE(h.hit());
    const Eigen::Vector3d p = o + h.t * ray.direction;
    // Analytic first intersection with the unit sphere.
    const double b = o.dot(ray.direction), c = o.squaredNorm() - 1.0;
    const double tSphere = -b - std::sqrt(b * b - c);
    CHECK(p.norm() <= 1.0 + 1e-9);
    CHECK(p.norm() >= 1.0 - 2 * sag);
    CHECK(h.t >= tSphere - 1e-9);
    // The hit point is on the reported triangle at the reported barycentrics.
    const auto w = h.barycentric();
    Eigen::Vector3d q = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) q += w(k) * s.vertices.row(s.faces(h.face, k)).transpose();
    CHECK((q - p).norm() < 1e-9);
    // The far side is occluded from the near side: a shadow ray from the hit towards the origin
    // of the sphere and beyond hits the surface again.
    Ray<double> through;
    through.origin = p;
    through.direction = ray.direction;
    through.tMin = 1e-6;
    CHECK(bvh.occluded(through));
  }
}

TEST_CASE("BVH is watertight enough on shared edges and vertices of a grid", "[geometry][bvh]") {
  const auto g = morphage_test::grid<double>(16, 16, 1.0 / 16);
  const BVH<double> bvh(g);
  int misses = 0;
  // Rays straight down through every vertex, every edge midpoint and cell centres; and
  // axis-aligned rays (zero direction components) on the grid's own lines.
  for (int j = 0; j <= 32; ++j)
    for (int i = 0; i <= 32; ++i) {
      Ray<double> ray;
      ray.origin = Eigen::Vector3d(i / 32.0, j / 32.0, 1.0);
      ray.direction = Eigen::Vector3d(0, 0, -1);
      const auto h = bvh.intersect(ray);
      misses += h.hit() ? 0 : 1;
      if (h.hit()) CHECK(h.t == Approx(1.0));
    }
  CHECK(misses == 0);
  // Outside the grid misses.
  Ray<double> out;
  out.origin = Eigen::Vector3d(1.01, 0.5, 1.0);
  out.direction = Eigen::Vector3d(0, 0, -1);
  CHECK(!bvh.intersect(out).hit());
  // Parallel to the plane: no hit (det = 0), no NaN.
  Ray<double> grazing;
  grazing.origin = Eigen::Vector3d(-1, 0.5, 0.0);
  grazing.direction = Eigen::Vector3d(1, 0, 0);
  const auto gh = bvh.intersect(grazing);
  CHECK(!gh.hit());
  CHECK(std::isinf(gh.t));
}

TEST_CASE("BVH batch queries equal single queries; empty and invalid input", "[geometry][bvh]") {
  const auto t = morphage_test::torus<float>(40, 20);
  const BVH<float> bvh(t);
  const auto rays = randomRays<float>(boundingBox(t), 5000, 77);
  const auto batch = bvh.intersect(rays);
  const auto occ = bvh.occluded(rays);
  REQUIRE(batch.size() == rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const auto s = bvh.intersect(rays[i]);
    REQUIRE(batch[i].face == s.face);
    REQUIRE(bool(occ[i]) == s.hit());
  }
  CHECK(bvh.depth() > 1);
  CHECK(bvh.numNodes() < 2 * bvh.numTriangles());
  // Every triangle appears exactly once in the BVH order.
  auto order = bvh.triangleOrder();
  std::sort(order.begin(), order.end());
  for (std::size_t i = 0; i < order.size(); ++i) REQUIRE(order[i] == std::int32_t(i));

  const BVH<double> empty;
  Ray<double> r;
  CHECK(!empty.intersect(r).hit());
  CHECK(!empty.occluded(r));
  CHECK(BVH<double>(TriangleMesh<double>()).numNodes() == 0);
  Ray<float> bad;
  bad.direction.setZero();
  CHECK_THROWS_AS(bvh.intersect(bad), InvalidArgument);
  bad.direction = Eigen::Vector3f(std::nanf(""), 0, 1);
  CHECK_THROWS_AS(bvh.occluded(bad), InvalidArgument);
  TriangleMesh<double> broken = morphage_test::grid<double>(2, 2);
  broken.faces(1, 2) = 100;
  CHECK_THROWS_WITH(BVH<double>(broken), Catch::Contains("references vertex 100"));
  CHECK_THROWS_AS(BVH<double>(morphage_test::grid<double>(2, 2), BVHOptions{0, 16}), InvalidArgument);
}

TEST_CASE("BVH on a mesh with many coincident triangles still terminates and matches", "[geometry][bvh]") {
  // 200 copies of the same triangle (identical centroids: SAH cannot split) plus a grid.
  auto g = morphage_test::grid<double>(8, 8, 0.125);
  const Eigen::Index nf = g.faces.rows();
  g.faces.conservativeResize(nf + 200, 3);
  for (int i = 0; i < 200; ++i) g.faces.row(nf + i) << 0, 1, 10;
  // Two unreferenced vertices give the bounding box (and so the random rays) some height.
  const Eigen::Index nv = g.vertices.rows();
  g.vertices.conservativeResize(nv + 2, 3);
  g.vertices.row(nv) << 0.5, 0.5, 0.5;
  g.vertices.row(nv + 1) << 0.5, 0.5, -0.5;
  std::size_t hits = 0;
  compareWithBruteForce<double>(g, 2000, 9, &hits);
  CHECK(hits > 100);
}

TEST_CASE("BVH on the canonical face mesh equals brute force", "[geometry][bvh][data]") {
  const std::string path = morphage_test::dataPath("canonical_face.obj");
  if (!morphage_test::fileExists(path)) {
    WARN("tests/data/canonical_face.obj missing; skipped");
    return;
  }
  const TriangleMesh<double> m = morphage_test::readObjTriangleMesh(path);
  REQUIRE(m.numFaces() == 898);
  std::size_t hits = 0;
  compareWithBruteForce<double>(m, 4000, 21, &hits);
  CHECK(hits > 500);
  compareWithBruteForce<float>(m.cast<float>(), 2000, 22, &hits);
}

namespace {

template <class S>
std::size_t compareAllPaths(const BVH<S>& bvh, const std::vector<Ray<S>>& rays) {
  std::size_t nh = 0;
  for (const auto& ray : rays) nh += checkAllPaths(bvh, ray).hit() ? 1 : 0;
  return nh;
}

}  // namespace

TEST_CASE("BVH wide traversal is exact over origins, scales and directions a user may pass", "[geometry][bvh]") {
  // The float boxes and the float triangle prefilter carry margins scaled by the scene's and the
  // origin's magnitude; sweep what stresses them: a scene far from the origin (float spacing
  // comparable to the triangles), tiny and huge scenes, eyes a million radii away, directions with
  // zero, subnormal-small and huge components, tMin cuts, shadow rays leaving the surface; scenes
  // of 1e-12 (no float triangle prefilter) and 1e-25 (the binary path).
  struct Case {
    double radius, offset, originScale;
  };
  const Case cases[] = {{1, 0, 2},   {1, 3e5, 2},  {1e-3, 1e3, 3}, {1e-6, 0, 2},   {1e6, -2e6, 2},
                        {1, 0, 1e6}, {10, 50, 1e3}, {1e-12, 0, 2}, {1e-25, 0, 2}};
  std::uint64_t seed = 100;
  for (const Case& cs : cases) {
    auto mesh = morphage_test::torus<double>(48, 24);
    for (Eigen::Index i = 0; i < mesh.vertices.rows(); ++i)
      mesh.vertices.row(i) = (mesh.vertices.row(i) * cs.radius).array() + Eigen::RowVector3d(cs.offset, -0.5 * cs.offset, 0.25 * cs.offset).array();
    const BVH<double> bvh(mesh);
    REQUIRE(bvh.numWideNodes() > 1);
    Random r(++seed);
    const Eigen::Vector3d c = Eigen::Vector3d(cs.offset, -0.5 * cs.offset, 0.25 * cs.offset);
    std::vector<Ray<double>> rays;
    for (int i = 0; i < 3000; ++i) {
      Ray<double> ray;
      const Eigen::Vector3d o = c + cs.originScale * cs.radius * Eigen::Vector3d(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1));
      const Eigen::Vector3d t = c + 0.9 * cs.radius * Eigen::Vector3d(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-0.3, 0.3));
      Eigen::Vector3d d = t - o;
      switch (i % 6) {
        case 1: d = randomUnit<double>(r); break;
        case 2: d.setZero(); d(i % 3) = (i & 8) ? -1.0 : 1.0; break;          // axis-parallel (zero components)
        case 3: d(i % 3) *= 1e-33; break;                                       // one component far below float range
        case 4: d *= 1e-25; break;                                              // tiny direction (t in other units)
        case 5: d *= 1e25; break;                                               // huge direction
        default: {
          // Every other one aims exactly at a vertex or an edge midpoint: hits on shared
          // boundaries, where the float prefilter's and the boxes' margins matter.
          if ((i / 6) % 2) break;
          const Eigen::Index f = Eigen::Index(r.uniformInt(std::uint64_t(mesh.faces.rows())));
          const Eigen::Vector3d a = mesh.vertices.row(mesh.faces(f, 0)).transpose(), b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
          d = ((i / 12) % 2 ? a : 0.5 * (a + b)) - o;
          break;
        }
      }
      ray.origin = o;
      ray.direction = d;
      if (i % 7 == 0) ray.tMin = 0.3 * (t - o).norm() / d.norm();
      rays.push_back(ray);
    }
    // Shadow rays from the surface, as the renderer casts them.
    const auto FN = faceNormals(mesh.vertices, mesh.faces);
    for (int i = 0; i < 1000; ++i) {
      const Eigen::Index f = Eigen::Index(r.uniformInt(std::uint64_t(mesh.faces.rows())));
      const Eigen::Vector3d p = (mesh.vertices.row(mesh.faces(f, 0)) + mesh.vertices.row(mesh.faces(f, 1)) +
                                 mesh.vertices.row(mesh.faces(f, 2))).transpose() / 3.0;
      const Eigen::Vector3d l = randomUnit<double>(r);
      const Eigen::Vector3d n = FN.row(f).transpose();
      Ray<double> ray;
      ray.origin = p + (n.dot(l) >= 0 ? 1.0 : -1.0) * 1e-6 * cs.radius * n;
      ray.direction = l;
      ray.tMin = 1e-7 * cs.radius;
      rays.push_back(ray);
    }
    INFO("radius " << cs.radius << ", offset " << cs.offset << ", origins within " << cs.originScale << " radii");
    const std::size_t hits = compareAllPaths(bvh, rays);
    CHECK(hits > 400);
  }
  // Coordinates beyond single precision take the binary S-precision path, still exact.
  auto big = morphage_test::uvSphere<double>(20, 40);
  big.vertices *= 1e36;
  const BVH<double> bvhBig(big);
  CHECK(compareAllPaths(bvhBig, randomRays<double>(boundingBox(big), 500, 31)) > 100);
  // Float meshes too.
  const auto tf = morphage_test::torus<float>(40, 20);
  auto shifted = tf;
  shifted.vertices.col(0).array() += 300.0f;
  CHECK(compareAllPaths(BVH<float>(shifted), randomRays<float>(boundingBox(shifted), 3000, 32)) > 500);
}
