// Shadows through SceneRenderer: a disk above a plane casts a shadow of the analytic area
// (directional and point lights, shadow maps and ray casting), the penumbra widens with the
// light size, and a lit plane shows no acne at grazing angles.
#include <morphage/render/scene_renderer.hpp>

#include <cmath>

#include "support/test_support.hpp"

namespace {

struct ShadowTestScene {
  morphage::PointMatrix<double> V;
  morphage::TriangleMatrix F;
};

// Plane z = 0 over [x0, x1] x [y0, y1] as an n x n grid, plus (when diskRadius > 0) a horizontal
// disk (polygon of `segments` sides) of radius diskRadius at height h centred over the origin.
ShadowTestScene shadowPlaneAndDisk(double x0, double x1, double y0, double y1, int n, double diskRadius, double h,
                                   int segments = 128) {
  std::vector<Eigen::Vector3d> v;
  std::vector<Eigen::Vector3i> f;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) v.emplace_back(x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * j / n, 0.0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      f.emplace_back(a, a + 1, a + n + 2);
      f.emplace_back(a, a + n + 2, a + n + 1);
    }
  if (diskRadius > 0) {
    const int c = int(v.size());
    v.emplace_back(0, 0, h);
    for (int k = 0; k < segments; ++k) {
      const double t = 2 * morphage::kPi * k / segments;
      v.emplace_back(diskRadius * std::cos(t), diskRadius * std::sin(t), h);
    }
    for (int k = 0; k < segments; ++k) f.emplace_back(c, c + 1 + k, c + 1 + (k + 1) % segments);
  }
  ShadowTestScene s;
  s.V.resize(Eigen::Index(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) s.V.row(Eigen::Index(i)) = v[i].transpose();
  s.F.resize(Eigen::Index(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) s.F.row(Eigen::Index(i)) = f[i].transpose();
  return s;
}

double shadowPolygonArea(double r, int segments) { return 0.5 * segments * r * r * std::sin(2 * morphage::kPi / segments); }

// Top view (orthographic, straight down) of [cx - half, cx + half]^2; Lambert albedo 1, no ambient.
morphage::SceneRenderResult shadowTopView(const ShadowTestScene& s, const morphage::Light& light,
                                          morphage::ShadowMode mode, double cx, double half, int px) {
  morphage::RenderScene scene;
  scene.material.brdf = morphage::BRDF::Lambert;
  scene.material.albedo = Eigen::Vector3f::Ones();
  scene.lights = {light};
  morphage::SceneRenderOptions opt;
  opt.shadows = mode;
  opt.raySamples = 64;
  morphage::SceneRenderer r(s.V, s.F, {}, scene, opt);
  morphage::Camera cam = morphage::Camera::orthographic({cx, 0, 5}, {cx, 0, 0}, {0, 1, 0}, 2 * half, px, px);
  return r.render(cam);
}

// Shadowed area (fractional: 1 - value / lit value) of pixels whose x < xMax.
double shadowArea(const morphage::SceneRenderResult& r, double lit, double cx, double half, double xMax) {
  const std::size_t n = r.color.width();
  const double pix = 2 * half / double(n);
  double a = 0;
  for (std::size_t y = 0; y < n; ++y)
    for (std::size_t x = 0; x < n; ++x) {
      const double wx = cx - half + (double(x) + 0.5) * pix;
      if (wx >= xMax) continue;
      a += std::max(0.0, 1.0 - r.color(x, y, 0) / lit) * pix * pix;
    }
  return a;
}

// Pixels strictly between 10% and 90% of the lit value (the penumbra), x < xMax.
int shadowPenumbraPixels(const morphage::SceneRenderResult& r, double lit, double cx, double half, double xMax) {
  const std::size_t n = r.color.width();
  const double pix = 2 * half / double(n);
  int k = 0;
  for (std::size_t y = 0; y < n; ++y)
    for (std::size_t x = 0; x < n; ++x) {
      if (cx - half + (double(x) + 0.5) * pix >= xMax) continue;
      const double t = r.color(x, y, 0) / lit;
      k += (t > 0.1 && t < 0.9) ? 1 : 0;
    }
  return k;
}

}  // namespace

TEST_CASE("Shadows: a disk above a plane casts the analytic shadow area", "[render][shadow]") {
  const double R = 0.25, h = 0.6;
  const ShadowTestScene s = shadowPlaneAndDisk(-1.6, 1.0, -1.0, 1.0, 8, R, h);
  const double area = shadowPolygonArea(R, 128);
  // Directional light 45 degrees from the zenith towards +x: the shadow is the disk moved by
  // h tan(45) = 0.6 towards -x (a horizontal disk's parallel projection keeps its area).
  const morphage::Light dir = morphage::Light::directional({1, 0, 1}, 1.0f);
  const double lit = std::sqrt(0.5);
  for (const auto mode : {morphage::ShadowMode::ShadowMap, morphage::ShadowMode::RayCast}) {
    const auto r = shadowTopView(s, dir, mode, -0.6, 0.4, 400);
    const double a = shadowArea(r, lit, -0.6, 0.4, -0.3);
    INFO("mode " << int(mode) << ": shadow area " << a << ", analytic " << area);
    CHECK(std::abs(a - area) / area < 0.02);
    // Centre of the shadow is dark, the far corner lit.
    CHECK(r.color(200, 200, 0) < 0.01f);
    CHECK(r.color(2, 2, 0) == Approx(lit).epsilon(1e-4));
  }
  const auto none = shadowTopView(s, dir, morphage::ShadowMode::None, -0.6, 0.4, 400);
  CHECK(shadowArea(none, lit, -0.6, 0.4, -0.3) < 1e-6);  // the measurement sees shadows only when there are some
  // Point light at (1.2, 0, 1.2): the shadow is the disk scaled by H / (H - h) = 2 about the
  // light's foot, centred at (-1.2, 0, 0) with radius 0.5 (cube shadow map).
  morphage::Light pt = morphage::Light::point({1.2, 0, 1.2}, 1.0f);
  const ShadowTestScene s2 = shadowPlaneAndDisk(-2.0, 1.5, -1.2, 1.2, 8, R, h);
  for (const auto mode : {morphage::ShadowMode::ShadowMap, morphage::ShadowMode::RayCast}) {
    const auto r = shadowTopView(s2, pt, mode, -1.2, 0.6, 480);
    // Lit value varies over the plane (n.l): compare with the unshadowed render pixel by pixel.
    const auto ref = shadowTopView(s2, pt, morphage::ShadowMode::None, -1.2, 0.6, 480);
    double a = 0;
    const double pix = 1.2 / 480;
    for (std::size_t y = 0; y < 480; ++y)
      for (std::size_t x = 0; x < 480; ++x)
        a += std::max(0.0, 1.0 - double(r.color(x, y, 0)) / double(ref.color(x, y, 0))) * pix * pix;
    const double want = 4 * area;
    INFO("point light, mode " << int(mode) << ": shadow area " << a << ", analytic " << want);
    CHECK(std::abs(a - want) / want < 0.02);
  }
}

TEST_CASE("Shadows: the penumbra widens with the light size", "[render][shadow]") {
  const double R = 0.25, h = 0.6;
  const ShadowTestScene s = shadowPlaneAndDisk(-1.6, 1.0, -1.0, 1.0, 8, R, h);
  const double lit = std::sqrt(0.5);
  std::vector<int> pen;
  for (const double size : {0.0, 3.0, 8.0}) {
    morphage::Light l = morphage::Light::directional({1, 0, 1}, 1.0f);
    l.size = size;
    const auto r = shadowTopView(s, l, morphage::ShadowMode::ShadowMap, -0.6, 0.4, 400);
    pen.push_back(shadowPenumbraPixels(r, lit, -0.6, 0.4, -0.3));
    // The penumbra's area is about perimeter * width, width = (distance along the light ray) *
    // angular size / cos(45): compare the soft shadow-map result with ray casting.
    if (size > 0) {
      const auto rr = shadowTopView(s, l, morphage::ShadowMode::RayCast, -0.6, 0.4, 400);
      const int prr = shadowPenumbraPixels(rr, lit, -0.6, 0.4, -0.3);
      INFO("size " << size << ": penumbra pixels shadow map " << pen.back() << ", ray cast " << prr);
      CHECK(std::abs(pen.back() - prr) < 0.35 * prr);
      // Total shadow stays about the disk's (it spreads, it does not grow).
      const double a = shadowArea(r, lit, -0.6, 0.4, -0.3);
      CHECK(std::abs(a - shadowPolygonArea(R, 128)) / shadowPolygonArea(R, 128) < 0.05);
    }
  }
  INFO("penumbra pixels " << pen[0] << " " << pen[1] << " " << pen[2]);
  CHECK(pen[1] > 2 * pen[0]);
  CHECK(pen[2] > 1.5 * pen[1]);
}

TEST_CASE("Shadows: no acne on a lit plane at grazing angles", "[render][shadow]") {
  const ShadowTestScene s = shadowPlaneAndDisk(-1.0, 1.0, -1.0, 1.0, 30, 0, 0);
  for (const double deg : {60.0, 75.0, 82.0, 87.0})
    for (const double size : {0.0, 4.0}) {
      const double a = deg * morphage::kPi / 180;
      morphage::Light l = morphage::Light::directional({std::sin(a), 0.3 * std::sin(a), std::cos(a)}, 1.0f);
      l.size = size;
      const double lit = l.direction.normalized().z();
      const auto r = shadowTopView(s, l, morphage::ShadowMode::ShadowMap, 0.0, 0.95, 300);
      int dark = 0, n = 0;
      for (std::size_t y = 0; y < 300; ++y)
        for (std::size_t x = 0; x < 300; ++x) {
          ++n;
          dark += r.color(x, y, 0) < 0.999 * lit ? 1 : 0;
        }
      INFO(deg << " degrees, size " << size << ": " << dark << " darkened of " << n);
      CHECK(dark < n / 1000);
    }
  // Without bias the same plane is riddled with acne: the check can fail.
  morphage::RenderScene scene;
  scene.material.brdf = morphage::BRDF::Lambert;
  scene.lights = {morphage::Light::directional({std::sin(1.4), 0, std::cos(1.4)}, 1.0f)};
  morphage::SceneRenderOptions opt;
  opt.shadows = morphage::ShadowMode::ShadowMap;
  opt.shadowMap.constantBias = 0;
  opt.shadowMap.slopeBias = 0;
  const auto r = morphage::SceneRenderer(s.V, s.F, {}, scene, opt)
                     .render(morphage::Camera::orthographic({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 1.9, 200, 200));
  int dark = 0;
  for (std::size_t y = 0; y < 200; ++y)
    for (std::size_t x = 0; x < 200; ++x) dark += r.color(x, y, 0) < 0.999f * float(0.8 * std::cos(1.4)) ? 1 : 0;
  CHECK(dark > 400);
}
