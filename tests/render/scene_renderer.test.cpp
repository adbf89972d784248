// SceneRenderer against closed forms: a sphere under a directional light (Lambert, Blinn-Phong,
// Torrance-Sparrow, per pixel from the analytic ray-sphere hit computed here from the issue's
// pixel convention), per-channel normal maps against single-map renders, ambient, point-light
// falloff, spot cones, supersampling, environment irradiance, bad input.
#include <morphage/render/scene_renderer.hpp>

#include <cmath>
#include <map>
#include <random>

#include "support/icosphere.hpp"
#include "support/test_support.hpp"

namespace {

using SceneSphereMesh = morphage_test::Icosphere;
SceneSphereMesh sceneIcosphere(int levels) { return morphage_test::icosphere(levels); }

// The look_at pixel convention, written out independently of Camera: eye on +z looking
// at the origin, up +y, so right = +x.
struct SceneAnalyticView {
  double eyeZ = 4.0, fovY = 30.0;
  int W = 160, H = 120;
  // Ray through pixel (i, j); returns false when it misses the unit sphere.
  bool hit(int i, int j, Eigen::Vector3d& q, Eigen::Vector3d& v) const {
    const double tn = std::tan(0.5 * fovY * morphage::kPi / 180.0);
    const double x = (2.0 * (i + 0.5) / W - 1.0) * tn * double(W) / H, y = (1.0 - 2.0 * (j + 0.5) / H) * tn;
    const Eigen::Vector3d o(0, 0, eyeZ), d = Eigen::Vector3d(x, y, -1.0).normalized();
    const double b = o.dot(d), c = o.squaredNorm() - 1.0, disc = b * b - c;
    if (disc <= 0) return false;
    const double tHit = -b - std::sqrt(disc);
    q = o + tHit * d;
    v = -d;
    return true;
  }
  morphage::Camera camera() const {
    return morphage::Camera::lookAt({0, 0, eyeZ}, {0, 0, 0}, {0, 1, 0}, fovY, W, H);
  }
};

double sceneExpected(const morphage::Material& mat, double albedo, double E, double ambient, const Eigen::Vector3d& n,
                     const Eigen::Vector3d& l, const Eigen::Vector3d& v) {
  // Closed forms written out here (not through brdf.hpp).
  const double nl = n.dot(l);
  double S = 0;
  if (nl > 0) {
    const Eigen::Vector3d h = (l + v).normalized();
    const double nh = n.dot(h), nv = n.dot(v), vh = v.dot(h);
    if (mat.brdf == morphage::BRDF::Phong) S = mat.specular * std::pow(std::max(0.0, nh), double(mat.shininess));
    if (mat.brdf == morphage::BRDF::TorranceSparrow) {
      const double m = mat.roughness, ta = std::tan(std::acos(nh));
      const double D = std::exp(-(ta * ta) / (m * m)) / (morphage::kPi * m * m * std::pow(nh, 4));
      const double f0 = std::pow((mat.ior - 1.0) / (mat.ior + 1.0), 2);
      const double F = f0 + (1 - f0) * std::pow(1 - vh, 5);
      const double G = std::min({1.0, 2 * nh * nv / vh, 2 * nh * nl / vh});
      S = mat.specular * D * F * G / (4 * nv);
    }
  }
  return E * (albedo * std::max(0.0, nl) + S) + albedo * ambient;
}

morphage::SceneRenderResult sceneRenderSphere(const SceneSphereMesh& m, const morphage::Material& mat,
                                              const Eigen::Vector3d& l, float E, float ambient,
                                              const SceneAnalyticView& view, int supersample = 1,
                                              bool exactNormals = false) {
  morphage::RenderScene scene;
  scene.material = mat;
  scene.lights.push_back(morphage::Light::directional(l, E));
  scene.ambient = Eigen::Vector3f::Constant(ambient);
  morphage::SceneRenderOptions opt;
  opt.supersample = supersample;
  morphage::RenderSurface surface;
  if (exactNormals) surface.normals = m.V;  // the unit sphere's own normals (as an OBJ's vn would give)
  morphage::SceneRenderer r(m.V, m.F, surface, scene, opt);
  return r.render(view.camera());
}

}  // namespace

TEST_CASE("SceneRenderer: Lambertian sphere matches the closed form to 0.5/255 RMS", "[render][scene]") {
  const SceneSphereMesh m = sceneIcosphere(5);
  SceneAnalyticView view;
  morphage::Material mat;
  mat.brdf = morphage::BRDF::Lambert;
  mat.albedo = Eigen::Vector3f(0.7f, 0.5f, 0.3f);
  const Eigen::Vector3d l = Eigen::Vector3d(-0.4, 0.5, 0.8).normalized();
  const auto res = sceneRenderSphere(m, mat, l, 1.2f, 0.1f, view);
  double se = 0;
  std::size_t n = 0, bg = 0;
  for (int j = 0; j < view.H; ++j)
    for (int i = 0; i < view.W; ++i) {
      Eigen::Vector3d q, v;
      const bool hit = view.hit(i, j, q, v);
      if (!hit) {
        bg += res.coverage(std::size_t(i), std::size_t(j)) == 0 ? 1 : 0;
        continue;
      }
      if (res.coverage(std::size_t(i), std::size_t(j)) == 0) continue;  // between polygon and sphere outline
      for (int c = 0; c < 3; ++c) {
        const double e = sceneExpected(mat, mat.albedo(c), 1.2, 0.1, q, l, v);
        const double d = res.color(std::size_t(i), std::size_t(j), std::size_t(c)) - e;
        se += d * d;
        ++n;
      }
    }
  REQUIRE(n > 3 * 4000);
  const double rms = std::sqrt(se / double(n));
  INFO("RMS " << rms * 255 << " / 255 over " << n / 3 << " pixels");
  CHECK(rms < 0.5 / 255.0);
  CHECK(bg > 0);
  // A coarse sphere is visibly off: the check can fail.
  const SceneSphereMesh coarse = sceneIcosphere(1);
  const auto rc = sceneRenderSphere(coarse, mat, l, 1.2f, 0.1f, view);
  double se2 = 0;
  std::size_t n2 = 0;
  for (int j = 0; j < view.H; ++j)
    for (int i = 0; i < view.W; ++i) {
      Eigen::Vector3d q, v;
      if (!view.hit(i, j, q, v) || rc.coverage(std::size_t(i), std::size_t(j)) == 0) continue;
      const double d = rc.color(std::size_t(i), std::size_t(j), 0) - sceneExpected(mat, mat.albedo(0), 1.2, 0.1, q, l, v);
      se2 += d * d;
      ++n2;
    }
  CHECK(std::sqrt(se2 / double(n2)) > 2.0 / 255.0);
}

TEST_CASE("SceneRenderer: Blinn-Phong and Torrance-Sparrow spheres match to 1e-4 relative", "[render][scene][slow]") {
  const SceneSphereMesh m = sceneIcosphere(7);
  SceneAnalyticView view;
  view.W = 96;
  view.H = 96;
  const Eigen::Vector3d l = Eigen::Vector3d(0.3, 0.4, 1.0).normalized();
  for (const auto brdf : {morphage::BRDF::Phong, morphage::BRDF::TorranceSparrow}) {
    morphage::Material mat;
    mat.brdf = brdf;
    mat.albedo = Eigen::Vector3f(0.6f, 0.45f, 0.35f);
    mat.specular = brdf == morphage::BRDF::Phong ? 0.5f : 1.0f;
    mat.shininess = 12.0f;
    mat.roughness = 0.3f;
    mat.ior = 1.5f;
    const auto res = sceneRenderSphere(m, mat, l, 1.0f, 0.05f, view, 1, true);
    double worst = 0, maxSpec = 0;
    int sampled = 0;
    for (int j = 2; j < view.H; j += 5)
      for (int i = 3; i < view.W; i += 5) {
        Eigen::Vector3d q, v;
        if (!view.hit(i, j, q, v) || q.dot(v) < 0.5 || res.coverage(std::size_t(i), std::size_t(j)) == 0) continue;
        for (int c = 0; c < 3; ++c) {
          const double e = sceneExpected(mat, mat.albedo(c), 1.0, 0.05, q, l, v);
          const double got = res.color(std::size_t(i), std::size_t(j), std::size_t(c));
          worst = std::max(worst, std::abs(got - e) / e);
        }
        maxSpec = std::max(maxSpec, sceneExpected(mat, 0.0, 1.0, 0.0, q, l, v));
        ++sampled;
      }
    INFO(morphage::brdfName(brdf) << ": worst relative error " << worst << " over " << sampled << " pixels");
    CHECK(sampled > 100);
    CHECK(maxSpec > (brdf == morphage::BRDF::Phong ? 0.2 : 0.02));  // the highlight is in the sample
    CHECK(worst < 1e-4);
  }
}

TEST_CASE("SceneRenderer: ambient only, point falloff, spot cone, background", "[render][scene]") {
  const SceneSphereMesh m = sceneIcosphere(4);
  SceneAnalyticView view;
  morphage::RenderScene scene;
  scene.material.brdf = morphage::BRDF::Lambert;
  scene.material.albedo = Eigen::Vector3f(0.5f, 0.25f, 1.0f);
  scene.ambient = Eigen::Vector3f(0.2f, 0.4f, 0.1f);
  scene.background = Eigen::Vector3f(0.3f, 0.6f, 0.9f);
  {
    morphage::SceneRenderer r(m.V, m.F, {}, scene);
    const auto res = r.render(view.camera());
    CHECK(res.color(80, 60, 0) == Approx(0.1).margin(1e-6));
    CHECK(res.color(80, 60, 1) == Approx(0.1).margin(1e-6));
    CHECK(res.color(80, 60, 2) == Approx(0.1).margin(1e-6));
    CHECK(res.color(0, 0, 2) == Approx(0.9));
  }
  scene.ambient.setZero();
  // Point light on the view axis at distance 3 from the front point (0, 0, 1).
  morphage::Light p = morphage::Light::point({0, 0, 4}, 2.0f);
  scene.lights = {p};
  {
    morphage::SceneRenderer r(m.V, m.F, {}, scene);
    const auto res = r.render(view.camera());
    CHECK(res.color(80, 60, 0) == Approx(0.5 * 2.0).epsilon(1e-3));  // no falloff by default
  }
  p.falloff = true;
  scene.lights = {p};
  {
    morphage::SceneRenderer r(m.V, m.F, {}, scene);
    const auto res = r.render(view.camera());
    CHECK(res.color(80, 60, 0) == Approx(0.5 * 2.0 / 9.0).epsilon(2e-3));
  }
  // Spot along -z with a 5 degree cone: the centre is lit, a point 0.5 off axis is not.
  scene.lights = {morphage::Light::spot({0, 0, 4}, {0, 0, -1}, 5.0, 1.0f)};
  {
    morphage::SceneRenderer r(m.V, m.F, {}, scene);
    const auto res = r.render(view.camera());
    CHECK(res.color(80, 60, 0) > 0.45);
    CHECK(res.color(80, 60 - 25, 0) == 0.0f);
  }
}

TEST_CASE("SceneRenderer: per-channel normal maps shade channel c with map c", "[render][scene][normalmap]") {
  // A textured grid in the z = 0 plane, uv = (x, y) in [0, 1]^2.
  const int n = 40;
  morphage::PointMatrix<double> V((n + 1) * (n + 1), 3);
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv((n + 1) * (n + 1), 2);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      V.row(j * (n + 1) + i) << double(i) / n, double(j) / n, 0.0;
      uv.row(j * (n + 1) + i) << double(i) / n, double(j) / n;
    }
  morphage::TriangleMatrix F(2 * n * n, 3);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      F.row(2 * (j * n + i)) << a, a + 1, a + n + 2;
      F.row(2 * (j * n + i) + 1) << a, a + n + 2, a + n + 1;
    }
  // Three different smooth normal fields, 64 x 64.
  const int T = 64;
  std::vector<std::vector<float>> maps(3, std::vector<float>(T * T * 3));
  for (int c = 0; c < 3; ++c)
    for (int y = 0; y < T; ++y)
      for (int x = 0; x < T; ++x) {
        const double a = 0.5 * std::sin(0.2 * (c + 1) * x + 0.1 * y), b = 0.4 * std::cos(0.15 * y * (3 - c));
        const Eigen::Vector3d nn = Eigen::Vector3d(a, b, 1.0).normalized();
        for (int k = 0; k < 3; ++k) maps[std::size_t(c)][std::size_t((y * T + x) * 3 + k)] = float(nn(k));
      }
  std::vector<morphage::TextureSampler> samplers;
  for (int c = 0; c < 3; ++c) samplers.emplace_back(maps[std::size_t(c)].data(), T, T, 3);
  morphage::RenderScene scene;
  scene.material.brdf = morphage::BRDF::TorranceSparrow;
  scene.material.albedo = Eigen::Vector3f(0.8f, 0.6f, 0.5f);
  scene.lights = {morphage::Light::directional({0.3, 0.5, 1.0}, 1.0f), morphage::Light::point({0.2, 0.8, 1.5}, 0.5f)};
  scene.ambient = Eigen::Vector3f::Constant(0.05f);
  scene.environment = std::make_shared<morphage::EnvironmentLight>(morphage::EnvironmentLight::constant({0.1f, 0.2f, 0.3f}));
  const morphage::Camera cam = morphage::Camera::lookAt({0.5, 0.4, 2.0}, {0.5, 0.5, 0.0}, {0, 1, 0}, 35.0, 96, 96);
  morphage::RenderSurface s;
  s.uvs = uv;
  s.normalMaps = {&samplers[0], &samplers[1], &samplers[2]};
  const auto all = morphage::SceneRenderer(V, F, s, scene).render(cam);
  std::vector<morphage::SceneRenderResult> single;
  for (int c = 0; c < 3; ++c) {
    morphage::RenderSurface sc = s;
    sc.normalMaps = {&samplers[std::size_t(c)]};
    single.push_back(morphage::SceneRenderer(V, F, sc, scene).render(cam));
  }
  double maxDiff = 0, maxBetween = 0;
  for (std::size_t y = 0; y < 96; ++y)
    for (std::size_t x = 0; x < 96; ++x)
      for (std::size_t c = 0; c < 3; ++c) {
        maxDiff = std::max(maxDiff, double(std::abs(all.color(x, y, c) - single[c].color(x, y, c))));
        maxBetween = std::max(maxBetween, double(std::abs(single[0].color(x, y, c) - single[2].color(x, y, c))));
      }
  CHECK(maxDiff < 1e-6);
  CHECK(maxBetween > 0.05);  // the maps really differ in the picture
}

TEST_CASE("SceneRenderer::setAlbedo switches texture and material without rebuilding", "[render][scene][albedo]") {
  const SceneSphereMesh m = sceneIcosphere(3);
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv(m.V.rows(), 2);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) uv.row(i) << 0.5 + 0.5 * m.V(i, 0), 0.5 + 0.5 * m.V(i, 1);
  std::vector<float> grey(16 * 16 * 3, 0.3f);
  const morphage::TextureSampler tex(grey.data(), 16, 16, 3);
  morphage::RenderScene scene;
  scene.lights = {morphage::Light::directional({0.3, 0.5, 1.0}, 1.0f)};
  morphage::SceneRenderOptions opt;
  opt.shadows = morphage::ShadowMode::ShadowMap;
  const morphage::Camera cam = morphage::Camera::lookAt({0, 0, 4}, {0, 0, 0}, {0, 1, 0}, 35.0, 64, 64);
  morphage::RenderSurface s;
  s.uvs = uv;
  s.texture = &tex;
  morphage::SceneRenderer r(m.V, m.F, s, scene, opt);
  const auto textured = r.render(cam);
  // Untextured with albedo 0.6: a fresh renderer is the reference.
  morphage::Material mat = scene.material;
  mat.albedo = Eigen::Vector3f::Constant(0.6f);
  morphage::RenderScene scene2 = scene;
  scene2.material = mat;
  morphage::RenderSurface plain = s;
  plain.texture = nullptr;
  const auto reference = morphage::SceneRenderer(m.V, m.F, plain, scene2, opt).render(cam);
  r.setAlbedo(nullptr, mat);
  const auto switched = r.render(cam);
  r.setAlbedo(&tex, scene.material);
  const auto back = r.render(cam);
  double dRef = 0, dBack = 0, dDiffer = 0;
  for (std::size_t k = 0; k < switched.color.size(); ++k) {
    dRef = std::max(dRef, double(std::abs(switched.color.data()[k] - reference.color.data()[k])));
    dBack = std::max(dBack, double(std::abs(back.color.data()[k] - textured.color.data()[k])));
    dDiffer = std::max(dDiffer, double(std::abs(switched.color.data()[k] - textured.color.data()[k])));
  }
  CHECK(dRef == 0.0);
  CHECK(dBack == 0.0);
  CHECK(dDiffer > 0.05);
  morphage::Material bad = mat;
  bad.albedo.x() = -1;
  CHECK_THROWS_AS(r.setAlbedo(nullptr, bad), morphage::InvalidArgument);
  morphage::RenderSurface noUV;
  morphage::SceneRenderer r2(m.V, m.F, noUV, scene);
  CHECK_THROWS_WITH(r2.setAlbedo(&tex, mat), Catch::Contains("texture coordinates"));
}

TEST_CASE("SceneRenderer: the shading image equals a render with the uniform albedo", "[render][scene][albedo]") {
  const SceneSphereMesh m = sceneIcosphere(3);
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv(m.V.rows(), 2);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) uv.row(i) << 0.5 + 0.5 * m.V(i, 0), 0.5 + 0.5 * m.V(i, 1);
  const int T = 32;
  std::vector<float> stripes(T * T * 3), normals(T * T * 3);
  for (int y = 0; y < T; ++y)
    for (int x = 0; x < T; ++x)
      for (int c = 0; c < 3; ++c) {
        stripes[std::size_t((y * T + x) * 3 + c)] = ((x / 4 + y / 8 + c) % 2) ? 0.8f : 0.2f;
        const Eigen::Vector3d n = Eigen::Vector3d(0.3 * std::sin(0.4 * x), 0.2 * std::cos(0.3 * y), 1.0).normalized();
        normals[std::size_t((y * T + x) * 3 + c)] = float(n(c));
      }
  const morphage::TextureSampler tex(stripes.data(), T, T, 3), nmap(normals.data(), T, T, 3);
  morphage::RenderScene scene;
  scene.material.brdf = morphage::BRDF::TorranceSparrow;
  scene.material.specular = 0.3f;
  scene.lights = {morphage::Light::directional({0.3, 0.5, 1.0}, 1.0f), morphage::Light::point({-1.0, 0.8, 2.5}, 0.6f)};
  scene.lights[0].size = 4.0;
  scene.ambient = Eigen::Vector3f(0.05f, 0.06f, 0.07f);
  scene.background = Eigen::Vector3f(0.1f, 0.2f, 0.3f);
  scene.environment = std::make_shared<morphage::EnvironmentLight>(morphage::EnvironmentLight::constant({0.1f, 0.15f, 0.2f}));
  morphage::SceneRenderOptions opt;
  opt.shadows = morphage::ShadowMode::ShadowMap;
  opt.supersample = 2;
  const morphage::Camera cam = morphage::Camera::lookAt({0.3, 0.2, 4}, {0, 0, 0}, {0, 1, 0}, 35.0, 72, 64);
  for (int perChannel = 0; perChannel < 2; ++perChannel) {
    morphage::RenderSurface s;
    s.uvs = uv;
    s.texture = &tex;
    s.normalMaps = perChannel ? std::vector<const morphage::TextureSampler*>{&nmap, &nmap, &nmap}
                              : std::vector<const morphage::TextureSampler*>{&nmap};
    const auto plainColour = morphage::SceneRenderer(m.V, m.F, s, scene, opt).render(cam);
    morphage::SceneRenderOptions both = opt;
    both.shadingImage = true;
    both.shadingAlbedo = Eigen::Vector3f(0.5f, 0.6f, 0.7f);
    const auto twoInOne = morphage::SceneRenderer(m.V, m.F, s, scene, both).render(cam);
    morphage::RenderSurface untextured = s;
    untextured.texture = nullptr;
    morphage::RenderScene grey = scene;
    grey.material.albedo = both.shadingAlbedo;
    const auto reference = morphage::SceneRenderer(m.V, m.F, untextured, grey, opt).render(cam);
    REQUIRE(twoInOne.shading.width() == 72);
    double dColour = 0, dShading = 0, dDiffer = 0;
    for (std::size_t k = 0; k < reference.color.size(); ++k) {
      dColour = std::max(dColour, double(std::abs(twoInOne.color.data()[k] - plainColour.color.data()[k])));
      dShading = std::max(dShading, double(std::abs(twoInOne.shading.data()[k] - reference.color.data()[k])));
      dDiffer = std::max(dDiffer, double(std::abs(twoInOne.shading.data()[k] - twoInOne.color.data()[k])));
    }
    CHECK(dColour == 0.0);
    CHECK(dShading < 1e-6);
    CHECK(dDiffer > 0.05);
  }
  morphage::SceneRenderOptions bad = opt;
  bad.shadingAlbedo.y() = std::nanf("");
  CHECK_THROWS_WITH(morphage::SceneRenderer(m.V, m.F, {}, scene, bad), Catch::Contains("shadingAlbedo"));
}

TEST_CASE("SceneRenderer: edges-only supersampling matches full supersampling", "[render][scene]") {
  // Two spheres with different vertex colours, the small one in front of the large one: pixels
  // on the silhouettes and on the occlusion boundary must be supersampled, smooth interiors
  // shaded once agree with the average of their samples to second order.
  const SceneSphereMesh a = sceneIcosphere(4);
  morphage::PointMatrix<double> V(2 * a.V.rows(), 3);
  morphage::TriangleMatrix F(2 * a.F.rows(), 3);
  Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> colours(V.rows(), 3);
  for (Eigen::Index i = 0; i < a.V.rows(); ++i) {
    V.row(i) = a.V.row(i);
    V.row(a.V.rows() + i) = 0.45 * a.V.row(i) + Eigen::RowVector3d(0.55, 0.25, 1.3);
    colours.row(i) << 0.8f, 0.3f, 0.2f;
    colours.row(a.V.rows() + i) << 0.1f, 0.5f, 0.9f;
  }
  F.topRows(a.F.rows()) = a.F;
  F.bottomRows(a.F.rows()) = a.F.array() + int(a.V.rows());
  morphage::RenderSurface s;
  s.vertexColors = colours;
  morphage::RenderScene scene;
  scene.material.brdf = morphage::BRDF::Phong;
  scene.material.specular = 0.2f;
  scene.material.shininess = 20.0f;
  scene.lights = {morphage::Light::directional({0.4, 0.6, 1.0}, 1.0f)};
  scene.ambient = Eigen::Vector3f::Constant(0.05f);
  scene.background = Eigen::Vector3f(0.9f, 0.9f, 0.2f);  // far from both spheres' colours
  const morphage::Camera cam = morphage::Camera::lookAt({0, 0, 5}, {0, 0, 0}, {0, 1, 0}, 40.0, 120, 100);
  for (int k : {2, 3, 4}) {
    morphage::SceneRenderOptions full;
    full.supersample = k;
    full.buffers = true;
    morphage::SceneRenderOptions edges = full;
    edges.supersampleEdgesOnly = true;
    const auto ref = morphage::SceneRenderer(V, F, s, scene, full).render(cam);
    const auto got = morphage::SceneRenderer(V, F, s, scene, edges).render(cam);
    const auto aliased = morphage::SceneRenderer(V, F, s, scene, morphage::SceneRenderOptions{}).render(cam);
    // Edge pixels (where the aliased render is off by more than 0.05: silhouettes and the
    // occlusion boundary) must be supersampled exactly as the full path does; elsewhere the
    // centre sample differs from the sample mean only by the curvature of the shading (largest
    // at the light's terminator, where max(0, n.l) has a kink).
    double maxEdge = 0, maxInterior = 0, sumInterior = 0, maxAliased = 0;
    int edgePixels = 0, interiorPixels = 0;
    for (std::size_t y = 0; y < 100; ++y)
      for (std::size_t x = 0; x < 120; ++x) {
        double e = 0, d = 0;
        for (std::size_t c = 0; c < 3; ++c) {
          e = std::max(e, std::abs(double(aliased.color(x, y, c)) - double(ref.color(x, y, c))));
          d = std::max(d, std::abs(double(got.color(x, y, c)) - double(ref.color(x, y, c))));
        }
        maxAliased = std::max(maxAliased, e);
        if (e > 0.05) {
          ++edgePixels;
          maxEdge = std::max(maxEdge, d);
        } else {
          ++interiorPixels;
          maxInterior = std::max(maxInterior, d);
          sumInterior += d;
        }
      }
    INFO("supersample " << k << ": " << edgePixels << " edge pixels, worst " << maxEdge << "; interior worst "
                        << maxInterior << ", mean " << sumInterior / interiorPixels);
    CHECK(edgePixels > 50);   // the reference really anti-aliases edges
    CHECK(maxAliased > 0.2);
    CHECK(maxEdge < 1e-6);    // edges: the same k x k samples
    CHECK(maxInterior < 0.02);
    CHECK(sumInterior / interiorPixels < 2e-4);
    CHECK(std::equal(got.coverage.data(), got.coverage.data() + got.coverage.size(), ref.coverage.data()));
  }
}

TEST_CASE("SceneRenderer: supersampling averages, constant environment gives pi L albedo", "[render][scene][env]") {
  const SceneSphereMesh m = sceneIcosphere(4);
  SceneAnalyticView view;
  morphage::RenderScene scene;
  scene.material.brdf = morphage::BRDF::Lambert;
  scene.material.albedo = Eigen::Vector3f(0.5f, 0.3f, 0.2f);
  scene.environment = std::make_shared<morphage::EnvironmentLight>(morphage::EnvironmentLight::constant({0.2f, 0.4f, 0.6f}));
  morphage::SceneRenderOptions opt;
  opt.supersample = 3;
  const auto res = morphage::SceneRenderer(m.V, m.F, {}, scene, opt).render(view.camera());
  for (const auto& px : {std::make_pair(80, 60), std::make_pair(70, 40), std::make_pair(95, 75)})
    for (int c = 0; c < 3; ++c)
      CHECK(res.color(std::size_t(px.first), std::size_t(px.second), std::size_t(c)) ==
            Approx(morphage::kPi * scene.material.albedo(c) * (0.2 + 0.2 * c)).epsilon(1e-5));
  // Edge pixels mix surface and (black) background.
  int partial = 0;
  for (std::size_t y = 0; y < 120; ++y)
    for (std::size_t x = 0; x < 160; ++x) {
      const float v = res.color(x, y, 0);
      partial += (v > 0.01f && v < 0.99f * float(morphage::kPi * 0.1)) ? 1 : 0;
    }
  CHECK(partial > 20);
}

TEST_CASE("SceneRenderer: bad input is refused with a clear message", "[render][scene][errors]") {
  const SceneSphereMesh m = sceneIcosphere(1);
  morphage::RenderScene scene;
  morphage::PointMatrix<double> bad = m.V;
  bad(3, 1) = std::nan("");
  CHECK_THROWS_WITH(morphage::SceneRenderer(bad, m.F, {}, scene), Catch::Contains("vertices"));
  std::vector<float> a(16 * 16 * 3, 0.0f), b(8 * 8 * 3, 0.0f);
  morphage::TextureSampler ta(a.data(), 16, 16, 3), tb(b.data(), 8, 8, 3);
  morphage::RenderSurface s;
  s.normalMaps = {&ta};
  CHECK_THROWS_WITH(morphage::SceneRenderer(m.V, m.F, s, scene), Catch::Contains("texture coordinates"));
  s.uvs = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>::Zero(m.V.rows(), 2);
  s.normalMaps = {&ta, &tb, &ta};
  CHECK_THROWS_WITH(morphage::SceneRenderer(m.V, m.F, s, scene), Catch::Contains("8x8"));
  s.normalMaps = {&ta, &ta};
  CHECK_THROWS_WITH(morphage::SceneRenderer(m.V, m.F, s, scene), Catch::Contains("0, 1 or 3"));
  scene.material.roughness = 0;
  CHECK_THROWS_WITH(morphage::SceneRenderer(m.V, m.F, {}, scene), Catch::Contains("roughness"));
  CHECK_THROWS_WITH(morphage::parseBRDF("cook"), Catch::Contains("lambert, phong or torrance-sparrow"));
}
