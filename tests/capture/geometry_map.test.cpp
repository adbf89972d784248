// Geometry maps: positions and normals at texel centres against closed forms (affine height
// fields are reproduced exactly by linear interpolation), exactly-once coverage of a tiled UV
// square, the finite-difference normal map (eq. 5.16) against analytic normals, displacements
// (5.5.2) recovered from a known offset, and the NaN check.
#include <catch2/catch.hpp>

#include <morphage/capture/geometry_map.hpp>
#include <morphage/core/random.hpp>

#include <cmath>

namespace {

// n x n grid over [0, 1]^2 with per-vertex UV = (x, y), z = height(x, y); triangles CCW in UV.
template <class H>
morphage::TriangleMesh<double> geomMapTestGrid(int n, H height, double jitter = 0, std::uint64_t seed = 1) {
  morphage::Random rng(seed);
  morphage::TriangleMesh<double> m;
  m.vertices.resize((n + 1) * (n + 1), 3);
  m.uvs.resize((n + 1) * (n + 1), 2);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      double x = double(i) / n, y = double(j) / n;
      if (i > 0 && i < n) x += rng.uniform(-jitter, jitter) / n;
      if (j > 0 && j < n) y += rng.uniform(-jitter, jitter) / n;
      m.vertices.row(j * (n + 1) + i) << x, y, height(x, y);
      m.uvs.row(j * (n + 1) + i) << x, y;
    }
  m.faces.resize(2 * n * n, 3);
  int r = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      m.faces.row(r++) << a, b, c;
      m.faces.row(r++) << a, c, d;
    }
  return m;
}

}  // namespace

TEST_CASE("geometry map of an affine height field is exact at texel centres", "[capture][geometry_map]") {
  const auto plane = [](double x, double y) { return 0.3 * x - 0.7 * y + 0.2; };
  const auto mesh = geomMapTestGrid(7, plane, 0.3);
  morphage::GeometryMapOptions opt;
  opt.barycentrics = true;
  const int W = 50, H = 40;
  const auto g = morphage::computeGeometryMap<double>(mesh, W, H, opt);
  REQUIRE(g.width() == W);
  REQUIRE(g.height() == H);
  CHECK(g.coveredTexels == std::size_t(W * H));  // the UV square is tiled: every texel once
  CHECK(g.overlappingTexels == 0);
  const Eigen::Vector3d nPlane = Eigen::Vector3d(-0.3, 0.7, 1).normalized();
  double worstP = 0, worstN = 0, worstB = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      REQUIRE(g.covered(x, y));
      const double u = (x + 0.5) / W, v = 1 - (y + 0.5) / H;  // row 0 at v = 1
      worstP = std::max(worstP, (g.position(x, y) - Eigen::Vector3d(u, v, plane(u, v))).norm());
      worstN = std::max(worstN, (g.normal(x, y) - nPlane).norm());
      const int f = g.triangleIds(x, y);
      REQUIRE(f >= 0);
      Eigen::Vector2d uv = Eigen::Vector2d::Zero();
      for (int k = 0; k < 3; ++k) uv += double(g.barycentrics(x, y, k)) * mesh.uvs.row(mesh.faces(f, k)).transpose();
      worstB = std::max(worstB, (uv - Eigen::Vector2d(u, v)).norm());
    }
  CHECK(worstP < 1e-12);
  CHECK(worstN < 1e-12);
  CHECK(worstB < 1e-12);
  CHECK(g.position(0, 0).y() > 0.98);  // row 0 is the top of the UV square
}

TEST_CASE("geometry map: per-corner UVs, partial coverage, overlaps, errors", "[capture][geometry_map]") {
  auto mesh = geomMapTestGrid(4, [](double x, double) { return x * x; });
  // Per-corner layout with the same values gives the same map.
  auto corner = mesh;
  corner.uvs.resize(3 * mesh.faces.rows(), 2);
  corner.uvFaces.resize(mesh.faces.rows(), 3);
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      corner.uvs.row(3 * f + k) = mesh.uvs.row(mesh.faces(f, k));
      corner.uvFaces(f, k) = std::int32_t(3 * f + k);
    }
  const auto g1 = morphage::computeGeometryMap(mesh, 16, 16);
  const auto g2 = morphage::computeGeometryMap(corner, 16, 16);
  CHECK(g1.positions.pixels() == g2.positions.pixels());
  CHECK(g1.triangleIds.pixels() == g2.triangleIds.pixels());
  // Shrink the layout into the lower-left quarter: only those texels are covered, the rest are
  // zero with id -1 and mask 0.
  auto small = mesh;
  small.uvs *= 0.5;
  const auto g3 = morphage::computeGeometryMap(small, 16, 16);
  CHECK(g3.coveredTexels == 64);
  CHECK(!g3.covered(0, 0));  // top-left texel: v near 1
  CHECK(g3.covered(0, 15));
  CHECK(g3.triangleIds(0, 0) == -1);
  CHECK(g3.positions(0, 0, 2) == 0);
  CHECK(g3.mask(0, 0) == 0);
  CHECK(g3.mask(0, 15) == 255);
  // Two triangles stacked in UV: the lower id wins, the overlap is counted.
  morphage::TriangleMesh<double> st;
  st.vertices.resize(6, 3);
  st.vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 5, 1, 0, 5, 0, 1, 5;
  st.faces.resize(2, 3);
  st.faces << 0, 1, 2, 3, 4, 5;
  st.uvs.resize(6, 2);
  st.uvs << 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1;
  const auto g4 = morphage::computeGeometryMap(st, 8, 8);
  CHECK(g4.overlappingTexels == g4.coveredTexels);
  CHECK(g4.coveredTexels > 0);
  CHECK(g4.positions(0, 7, 2) == 0);
  CHECK(g4.triangleIds(0, 7) == 0);
  // Errors.
  auto noUV = mesh;
  noUV.uvs.resize(0, 2);
  CHECK_THROWS_WITH(morphage::computeGeometryMap(noUV, 8, 8), Catch::Contains("no texture coordinates"));
  CHECK_THROWS_WITH(morphage::computeGeometryMap(mesh, 0, 8), Catch::Contains("size"));
  morphage::GeometryMapOptions cancel;
  cancel.progress = [](const morphage::Progress& p) { return p.done == 0; };
  CHECK_THROWS_AS(morphage::computeGeometryMap(mesh, 128, 128, cancel), morphage::Cancelled);
}

TEST_CASE("normal map by finite differences (eq. 5.16) matches analytic normals", "[capture][geometry_map]") {
  // Analytic geometry map of a sphere patch: P(u, v) on the unit sphere, outward normal P itself.
  const int N = 128;
  morphage::Image<double> pos(N, N, 3);
  auto P = [](double u, double v) {
    const double th = 0.4 + 1.2 * u, ph = -0.6 + 1.2 * v;  // longitude, latitude
    return Eigen::Vector3d(std::cos(ph) * std::cos(th), std::cos(ph) * std::sin(th), std::sin(ph));
  };
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x) {
      const Eigen::Vector3d p = P((x + 0.5) / N, 1 - (y + 0.5) / N);
      for (int c = 0; c < 3; ++c) pos(x, y, c) = p(c);
    }
  const auto nm = morphage::normalMapFromGeometry(pos);
  double worst = 0, worstBorder = 0;
  int defined = 0;
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x) {
      if (!nm.mask(x, y)) continue;
      ++defined;
      const Eigen::Vector3d n(nm.values(x, y, 0), nm.values(x, y, 1), nm.values(x, y, 2));
      const Eigen::Vector3d truth = P((x + 0.5) / N, 1 - (y + 0.5) / N);
      // dP/du x dP/dv = dP/dlongitude x dP/dlatitude points outwards (along P).
      const double err = std::acos(std::min(1.0, std::abs(n.dot(truth))));
      if (x == 0 || y == 0 || x == N - 1 || y == N - 1)
        worstBorder = std::max(worstBorder, err);
      else
        worst = std::max(worst, err);
      CHECK(n.dot(truth) > 0);
    }
  CHECK(defined == N * N);
  INFO("worst angle inside " << worst << ", on the border " << worstBorder);
  CHECK(worst < 1e-4);         // central differences: O(h^2), h = 1.2 / 128
  CHECK(worstBorder < 1e-2);   // one-sided on the border: O(h)
  // With a mask: texels next to a hole use one-sided differences; isolated texels are undefined.
  morphage::Image<std::uint8_t> mask(N, N, 1, 255);
  mask(10, 10) = 0;
  mask(20, 20) = 0;
  mask(21, 20) = 0;
  mask(19, 20) = 0;  // (20, 21)/(20,19) keep only the vertical neighbours
  for (int x = 0; x < N; ++x) mask(x, 60) = 0, mask(x, 62) = 0;  // row 61: no vertical neighbour
  const auto nm2 = morphage::normalMapFromGeometry(pos, mask);
  CHECK(nm2.mask(10, 10) == 0);
  CHECK(nm2.mask(11, 10) == 255);
  CHECK(nm2.mask(5, 61) == 0);
  CHECK(nm2.values(5, 61, 0) == 0);
  const Eigen::Vector3d n11(nm2.values(11, 10, 0), nm2.values(11, 10, 1), nm2.values(11, 10, 2));
  CHECK(std::acos(std::min(1.0, n11.dot(P(11.5 / N, 1 - 10.5 / N)))) < 1e-2);
  // Outward for a height field laid out counter-clockwise.
  morphage::Image<float> hf(16, 16, 3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      hf(x, y, 0) = float((x + 0.5) / 16);
      hf(x, y, 1) = float(1 - (y + 0.5) / 16);
      hf(x, y, 2) = 0.1f * hf(x, y, 0);
    }
  const auto nh = morphage::normalMapFromGeometry(hf);
  CHECK(nh.values(8, 8, 2) > 0.99f);
  CHECK(nh.values(8, 8, 0) == Approx(-0.1 / std::sqrt(1.01)).epsilon(1e-5));
}

TEST_CASE("displacement between refined and smoothed geometry maps (5.5.2)", "[capture][geometry_map]") {
  const int W = 20, H = 12, C = 3;
  morphage::Random rng(4);
  morphage::Image<double> smooth(W, H, 3), normals(W, H, 3), refined(W, H, 3 * C);
  morphage::Image<double> truth(W, H, C);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const Eigen::Vector3d p(rng.normal(), rng.normal(), rng.normal());
      const Eigen::Vector3d n = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
      const Eigen::Vector3d t = n.unitOrthogonal();
      for (int k = 0; k < 3; ++k) {
        smooth(x, y, k) = p(k);
        normals(x, y, k) = n(k);
      }
      for (int c = 0; c < C; ++c) {
        truth(x, y, c) = rng.uniform(-0.1, 0.1);
        // Tangential offsets do not count (projection onto the normal).
        const Eigen::Vector3d q = p + truth(x, y, c) * n + rng.uniform(-1, 1) * t;
        for (int k = 0; k < 3; ++k) refined(x, y, 3 * c + k) = q(k);
      }
    }
  morphage::Image<std::uint8_t> mask(W, H, 1, 255);
  mask(3, 4) = 0;
  const auto d = morphage::displacementMap(refined, smooth, normals, mask);
  REQUIRE(d.values.channels() == std::size_t(C));
  double worst = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (int c = 0; c < C; ++c)
        if (d.mask(x, y)) worst = std::max(worst, std::abs(d.values(x, y, c) - truth(x, y, c)));
  CHECK(worst < 1e-12);
  CHECK(d.mask(3, 4) == 0);
  CHECK(d.values(3, 4, 0) == 0);
  morphage::Image<double> wrong(W + 1, H, 3);
  CHECK_THROWS_WITH(morphage::displacementMap(refined, wrong, normals), Catch::Contains("smoothed"));
}

TEST_CASE("validateGeometryMap rejects NaN naming the texel", "[capture][geometry_map]") {
  morphage::Image<float> p(4, 3, 3, 0.f);
  CHECK_NOTHROW(morphage::validateGeometryMap(p, "positions.npy"));
  p(2, 1, 1) = std::nanf("");
  CHECK_THROWS_WITH(morphage::validateGeometryMap(p, "positions.npy"),
                    Catch::Contains("positions.npy") && Catch::Contains("texel (x 2, y 1) channel 1"));
  morphage::Image<float> two(4, 3, 2);
  CHECK_THROWS_WITH(morphage::validateGeometryMap(two, "p"), Catch::Contains("3 values"));
  p(2, 1, 1) = 0;
  morphage::Image<std::uint8_t> m(5, 3, 1);
  CHECK_THROWS_WITH(morphage::validateGeometryMap(p, "p", &m), Catch::Contains("mask"));
}
