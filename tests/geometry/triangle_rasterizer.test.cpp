// Triangle scan conversion: brute-force point-in-triangle comparison, exactly-once coverage of
// triangulations (also with vertices on pixel centres, where the top-left rule decides), and
// barycentrics that reproduce the pixel centre.
#include <catch2/catch.hpp>

#include <morphage/core/random.hpp>
#include <morphage/geometry/triangle_rasterizer.hpp>

#include <set>
#include <utility>
#include <vector>

namespace {

using RasterTestPixels = std::set<std::pair<int, int>>;

RasterTestPixels rasterTestVisit(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, int w,
                                 int h, double* worstBary = nullptr) {
  RasterTestPixels s;
  morphage::rasterizeTriangle(a, b, c, w, h, [&](int x, int y, double b0, double b1, double b2) {
    s.insert({x, y});
    if (worstBary) {
      const Eigen::Vector2d p = b0 * a + b1 * b + b2 * c;
      *worstBary = std::max(*worstBary, (p - Eigen::Vector2d(x, y)).norm());
      *worstBary = std::max(*worstBary, std::abs(b0 + b1 + b2 - 1));
      if (b0 < 0 || b1 < 0 || b2 < 0) *worstBary = 1e9;
    }
  });
  return s;
}

// Grid of (n+1)^2 vertices covering [-2, w + 2] x [-2, h + 2], each quad split in two.
void rasterTestCoverage(int w, int h, int n, double jitter, bool integerVertices, morphage::Random& rng) {
  std::vector<Eigen::Vector2d> P;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      double x = -2 + (w + 4.0) * i / n, y = -2 + (h + 4.0) * j / n;
      if (i > 0 && i < n) x += rng.uniform(-jitter, jitter);
      if (j > 0 && j < n) y += rng.uniform(-jitter, jitter);
      if (integerVertices) {
        x = std::round(x);
        y = std::round(y);
      }
      P.emplace_back(x, y);
    }
  std::vector<int> count(std::size_t(w * h), 0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      const bool flipDiag = (i + j) % 2 == 0;
      const int t[2][3] = {{a, b, flipDiag ? c : d}, {flipDiag ? a : b, c, d}};
      for (const auto& tri : t) {
        // Alternate orientations: the rule must not depend on the corner order.
        const bool cw = ((i * 7 + j * 3) % 3) == 0;
        morphage::rasterizeTriangle(P[std::size_t(tri[0])], P[std::size_t(cw ? tri[2] : tri[1])],
                                    P[std::size_t(cw ? tri[1] : tri[2])], w, h,
                                    [&](int x, int y, double, double, double) { ++count[std::size_t(y * w + x)]; });
      }
    }
  int wrong = 0;
  for (int v : count) wrong += v != 1 ? 1 : 0;
  CHECK(wrong == 0);
}

}  // namespace

TEST_CASE("rasterizeTriangle agrees with a brute-force inside test", "[geometry][rasterizer]") {
  morphage::Random rng(11);
  const int w = 40, h = 30;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector2d a(rng.uniform(-5, 45), rng.uniform(-5, 35)), b(rng.uniform(-5, 45), rng.uniform(-5, 35)),
        c(rng.uniform(-5, 45), rng.uniform(-5, 35));
    double worst = 0;
    const RasterTestPixels got = rasterTestVisit(a, b, c, w, h, &worst);
    CHECK(worst < 1e-9);
    CHECK(got == rasterTestVisit(a, c, b, w, h));  // orientation independent
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const Eigen::Vector2d p(x, y);
        auto cr = [&](const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
          return ((v - u).x() * (p - u).y() - (v - u).y() * (p - u).x()) * (area > 0 ? 1 : -1);
        };
        const double e0 = cr(b, c), e1 = cr(c, a), e2 = cr(a, b);
        const double tol = 1e-9 * std::abs(area);
        const bool clearlyIn = e0 > tol && e1 > tol && e2 > tol;
        const bool clearlyOut = e0 < -tol || e1 < -tol || e2 < -tol;
        if (clearlyIn) CHECK(got.count({x, y}) == 1);
        if (clearlyOut) CHECK(got.count({x, y}) == 0);
      }
  }
}

TEST_CASE("rasterizeTriangle covers a triangulation exactly once (top-left rule)", "[geometry][rasterizer]") {
  morphage::Random rng(12);
  rasterTestCoverage(37, 23, 9, 1.5, false, rng);
  rasterTestCoverage(32, 32, 8, 0.0, true, rng);   // every vertex and many edges through pixel centres
  rasterTestCoverage(40, 40, 20, 0.4, true, rng);  // jittered, still on integers
}

TEST_CASE("rasterizeTriangle: degenerate input, row bands, UV mapping", "[geometry][rasterizer]") {
  const int w = 20, h = 20;
  CHECK(rasterTestVisit({1, 1}, {5, 5}, {9, 9}, w, h).empty());  // collinear
  CHECK(rasterTestVisit({1, 1}, {std::nan(""), 5}, {9, 2}, w, h).empty());
  CHECK(rasterTestVisit({-10, -10}, {-5, -10}, {-5, -5}, w, h).empty());  // off the grid
  // A single pixel centre inside a tiny triangle.
  CHECK(rasterTestVisit({2.9, 2.9}, {3.2, 2.9}, {2.9, 3.2}, w, h) == RasterTestPixels{{3, 3}});
  // Row bands give the same pixels as the whole grid.
  const Eigen::Vector2d a(-3, 1.3), b(22, 7.7), c(4.4, 19.9);
  const RasterTestPixels all = rasterTestVisit(a, b, c, w, h);
  RasterTestPixels banded;
  for (int r0 = 0; r0 < h; r0 += 7)
    morphage::rasterizeTriangle(a, b, c, w, r0, std::min(h, r0 + 7), [&](int x, int y, double, double, double) {
      CHECK(y >= r0);
      CHECK(y < r0 + 7);
      banded.insert({x, y});
    });
  CHECK(banded == all);
  // Texel centres map to integer raster coordinates; row 0 is v = 1.
  const Eigen::Vector2d uv = morphage::texelCenterUV(3, 0, 8, 4);
  CHECK(uv.x() == Approx(3.5 / 8));
  CHECK(uv.y() == Approx(1 - 0.5 / 4));
  const Eigen::Vector2d p = morphage::uvToRaster(uv.x(), uv.y(), 8, 4);
  CHECK(p.x() == Approx(3.0));
  CHECK(p.y() == Approx(0.0).margin(1e-12));
}
