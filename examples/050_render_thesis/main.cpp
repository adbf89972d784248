// 050_render_thesis: the thesis renderer's comparisons (docs/render.md, thesis 5.7) on the Cyberware
// head 'josie' (tests/data/cyberware), its 40 x 40
// scan grid resampled to 230 x 230 with regular grid texture coordinates (s, t); the texture is
// resampled into that domain (512^2); three displacement maps (synthetic forehead wrinkles and
// pores, blurred more for red than for blue, as subsurface scattering softens red light) are
// applied along the smooth normals of the geometry map and turned into three object-space
// normal maps by finite differences (thesis eq. 5.16).
//
//   example_050_render_thesis [OUT_DIR=out]     (run from the repository root)
//
// writes render_{normal_maps,brdf,light_directions,shadows,environment}.png into OUT_DIR.
#include <morphage/io/image_io.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/png_encoder.hpp>
#include <morphage/render/io/scene_json.hpp>
#include <morphage/render/scene_renderer.hpp>

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

using namespace morphage;

namespace {

const int G = 40, N = 230, T = 512, P = 360;  // scan grid, mesh grid, map size, panel size

struct Head {
  PointMatrix<double> V;
  TriangleMatrix F;
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv;
  std::vector<float> tex;                      // T x T x 3 linear
  std::vector<std::vector<float>> normalMaps;  // smooth, then r, g, b
};

template <class Get>
std::decay_t<decltype(std::declval<Get>()(0, 0))> bilinearGrid(double s, double t, const Get& get) {
  const double x = s * (G - 1), y = t * (G - 1);
  const int x0 = std::min(int(x), G - 2), y0 = std::min(int(y), G - 2);
  const double ax = x - x0, ay = y - y0;
  return (1 - ax) * (1 - ay) * get(x0, y0) + ax * (1 - ay) * get(x0 + 1, y0) + (1 - ax) * ay * get(x0, y0 + 1) +
         ax * ay * get(x0 + 1, y0 + 1);
}

void blur(std::vector<double>& a, int n, double sigma) {
  if (sigma <= 0) return;
  const int r = int(std::ceil(3 * sigma));
  std::vector<double> k(2 * r + 1);
  double ks = 0;
  for (int i = -r; i <= r; ++i) ks += k[i + r] = std::exp(-0.5 * i * i / (sigma * sigma));
  for (auto& v : k) v /= ks;
  std::vector<double> b(a.size());
  for (int pass = 0; pass < 2; ++pass) {
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        double s = 0;
        for (int i = -r; i <= r; ++i) {
          const int xx = std::min(std::max(pass == 0 ? x + i : x, 0), n - 1), yy = std::min(std::max(pass == 1 ? y + i : y, 0), n - 1);
          s += k[i + r] * a[std::size_t(yy * n + xx)];
        }
        b[std::size_t(y * n + x)] = s;
      }
    a.swap(b);
  }
}

Head makeHead() {
  const std::string dir = "tests/data/cyberware/";
  const auto m = readMesh<double>(dir + "josie.obj");
  const auto img = readImage(dir + "josie.png", 3);
  const auto texS = TextureSampler::fromImage(img.view(), true, false);
  const auto vtx = [&](int i, int j) -> Eigen::Vector3d { return m.vertices.row(j * G + i).transpose(); };
  const auto uvx = [&](int i, int j) -> Eigen::Vector2d { return m.uvs.row(j * G + i).transpose(); };
  Head h;
  h.V.resize(N * N, 3);
  h.uv.resize(N * N, 2);
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      const double s = double(i) / (N - 1), t = double(j) / (N - 1);
      h.V.row(j * N + i) = bilinearGrid(s, t, vtx).transpose();
      h.uv.row(j * N + i) << s, 1.0 - t;  // texture row 0 (v = 1) at grid row 0
    }
  h.F.resize(2 * (N - 1) * (N - 1), 3);
  int r = 0;
  for (int j = 0; j + 1 < N; ++j)
    for (int i = 0; i + 1 < N; ++i) {
      const int a = j * N + i;
      h.F.row(r++) << a, a + N + 1, a + 1;
      h.F.row(r++) << a, a + N, a + N + 1;
    }
  // Texture and geometry map in the (s, t) domain, texel (x, y) at s = (x + .5) / T, t = (y + .5) / T.
  h.tex.resize(std::size_t(T) * T * 3);
  std::vector<Eigen::Vector3d> Mg(std::size_t(T) * T);
  for (int y = 0; y < T; ++y)
    for (int x = 0; x < T; ++x) {
      const double s = (x + 0.5) / T, t = (y + 0.5) / T;
      const Eigen::Vector2d uv = bilinearGrid(s, t, uvx);
      float c[3];
      texS.sampleLevel(0, float(uv.x()), float(uv.y()), c);
      for (int k = 0; k < 3; ++k) h.tex[(std::size_t(y) * T + std::size_t(x)) * 3 + std::size_t(k)] = c[k];
      Mg[std::size_t(y) * T + std::size_t(x)] = bilinearGrid(s, t, vtx);
    }
  // Smooth normals: the scan's vertex normals interpolated over the grid (finite differences of
  // a bilinear geometry map would show its facets).
  const PointMatrix<double> VN = vertexNormals(m.vertices, m.faces, NormalWeighting::Angle);
  const auto vnx = [&](int i, int j) -> Eigen::Vector3d { return VN.row(j * G + i).transpose(); };
  std::vector<Eigen::Vector3d> Ns(Mg.size());
  {
    std::vector<float> n0(std::size_t(T) * T * 3);
    for (int y = 0; y < T; ++y)
      for (int x = 0; x < T; ++x) {
        const Eigen::Vector3d n = bilinearGrid((x + 0.5) / T, (y + 0.5) / T, vnx).normalized();
        Ns[std::size_t(y) * T + std::size_t(x)] = n;
        for (int k = 0; k < 3; ++k) n0[(std::size_t(y) * T + std::size_t(x)) * 3 + std::size_t(k)] = float(n(k));
      }
    h.normalMaps.push_back(n0);
  }
  // Displaced normals (eq. 5.16 to first order in d, Blinn's bump mapping): n - grad_s d, the
  // surface gradient from finite differences of d and of the geometry map.
  const auto normalsOf = [&](const std::vector<double>& d) {
    std::vector<float> out(std::size_t(T) * T * 3);
    const auto cl = [](int a) { return std::min(std::max(a, 0), T - 1); };
    for (int y = 0; y < T; ++y)
      for (int x = 0; x < T; ++x) {
        const auto I = [&](int a, int b) { return std::size_t(cl(b)) * T + std::size_t(cl(a)); };
        const Eigen::Vector3d Mu = Mg[I(x + 1, y)] - Mg[I(x - 1, y)], Mv = Mg[I(x, y + 1)] - Mg[I(x, y - 1)];
        const double du = d[I(x + 1, y)] - d[I(x - 1, y)], dv = d[I(x, y + 1)] - d[I(x, y - 1)];
        const Eigen::Vector3d n = Ns[I(x, y)];
        Eigen::Vector3d g = Eigen::Vector3d::Zero();
        if (Mu.squaredNorm() > 0) g += du / Mu.squaredNorm() * Mu;
        if (Mv.squaredNorm() > 0) g += dv / Mv.squaredNorm() * Mv;
        g -= g.dot(n) * n;
        const Eigen::Vector3d r = (n - g).normalized();
        for (int k = 0; k < 3; ++k) out[(std::size_t(y) * T + std::size_t(x)) * 3 + std::size_t(k)] = float(r(k));
      }
    return out;
  };
  // Displacement: forehead wrinkles (horizontal furrows), crow's feet, pores; in world units
  // (the head is about 0.2 units tall).
  std::vector<double> d0(std::size_t(T) * T);
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  for (int y = 0; y < T; ++y)
    for (int x = 0; x < T; ++x) {
      const double s = (x + 0.5) / T, t = (y + 0.5) / T;
      double d = 0;
      const double fore = std::exp(-std::pow((s - 0.5) / 0.12, 2) - std::pow((t - 0.25) / 0.06, 2));
      d -= 0.0012 * fore * std::pow(std::max(0.0, std::cos(2 * 3.14159265 * (t * 38 + 0.15 * std::sin(9 * s)))), 8);
      for (const double cs : {0.35, 0.65}) {
        const double crow = std::exp(-std::pow((s - cs) / 0.05, 2) - std::pow((t - 0.42) / 0.05, 2));
        d -= 0.0008 * crow * std::pow(std::max(0.0, std::cos(2 * 3.14159265 * 30 * ((t - 0.42) + 0.6 * (s - cs) * (cs < 0.5 ? -1 : 1)))), 8);
      }
      d += 0.00006 * g(rng);  // pores
      d0[std::size_t(y) * T + std::size_t(x)] = d;
    }
  for (const double sigma : {2.0, 1.0, 0.5}) {  // red, green, blue
    std::vector<double> d = d0;
    blur(d, T, sigma);
    h.normalMaps.push_back(normalsOf(d));
  }
  return h;
}

Image<float> renderPanel(const Head& h, const RenderScene& scene, int maps, ShadowMode shadows, int px = P) {
  TextureSampler tex(h.tex.data(), T, T, 3);
  std::vector<TextureSampler> nm;
  for (const auto& m : h.normalMaps) nm.emplace_back(m.data(), T, T, 3);
  RenderSurface s;
  s.uvs = h.uv;
  s.texture = &tex;
  if (maps == 0) s.normalMaps = {&nm[0]};
  if (maps == 1) s.normalMaps = {&nm[2]};  // the green displacement's map for all channels
  if (maps == 3) s.normalMaps = {&nm[1], &nm[2], &nm[3]};
  SceneRenderOptions opt;
  opt.shadows = shadows;
  opt.supersample = 2;
  Eigen::AlignedBox3d box;
  box.setEmpty();
  for (Eigen::Index i = 0; i < h.V.rows(); ++i) box.extend(Eigen::Vector3d(h.V.row(i).transpose()));
  const Camera cam = Camera::lookAt({0, 0, 1}, {0, 0, 0}, {0, 1, 0}, 22.0, px, px).fitToBox(box, {0, 0, -1}, 0.03);
  return SceneRenderer(h.V, h.F, s, scene, opt).render(cam).color;
}

void writeStrip(const std::string& path, const std::vector<Image<float>>& panels) {
  const std::size_t W = panels[0].width(), H = panels[0].height(), gap = 4;
  Image<std::uint8_t> out(W * panels.size() + gap * (panels.size() - 1), H, 3, 255);
  for (std::size_t k = 0; k < panels.size(); ++k)
    for (std::size_t y = 0; y < H; ++y)
      for (std::size_t x = 0; x < W; ++x)
        for (std::size_t c = 0; c < 3; ++c)
          out(k * (W + gap) + x, y, c) = std::uint8_t(std::lround(255 * linearToSrgb(panels[k](x, y, c))));
  writePNG(path, out.view());
  std::printf("%s:", path.c_str());
  for (const auto& p : panels) {
    double m = 0;
    for (float v : p.pixels()) m += v;
    std::printf(" mean %.4f", m / double(p.size()));
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) try {
  const std::string outDir = argc > 1 ? argv[1] : "out";
  std::filesystem::create_directories(outDir);
  const Head h = makeHead();
  RenderScene base = defaultPortraitScene().scene;
  // Figure 5.21: smooth, one displacement (green) for all channels, three displacements.
  writeStrip(outDir + "/render_normal_maps.png",
             {renderPanel(h, base, 0, ShadowMode::ShadowMap), renderPanel(h, base, 1, ShadowMode::ShadowMap),
              renderPanel(h, base, 3, ShadowMode::ShadowMap)});
  // Figure 5.22: Phong vs Torrance-Sparrow (three maps).
  RenderScene phong = base;
  phong.material.brdf = BRDF::Phong;
  phong.material.shininess = 40;
  phong.material.specular = 0.25f;
  writeStrip(outDir + "/render_brdf.png",
             {renderPanel(h, phong, 3, ShadowMode::ShadowMap), renderPanel(h, base, 3, ShadowMode::ShadowMap)});
  // Figure 5.23: key light elevation 80, 40, 0, -40 degrees (from the front, in the y-z plane).
  std::vector<Image<float>> dirs;
  for (const double deg : {80.0, 40.0, 0.0, -40.0}) {
    RenderScene s = base;
    const double a = deg * kPi / 180;
    Light key = Light::directional({0, std::sin(a), std::cos(a)}, 1.2f);
    key.size = 3;
    s.lights = {key};
    s.ambient = Eigen::Vector3f::Constant(0.04f);
    dirs.push_back(renderPanel(h, s, 3, ShadowMode::ShadowMap, 300));
  }
  writeStrip(outDir + "/render_light_directions.png", dirs);
  // Shadows: none, hard (size 0), soft (size 20 degrees), the key light from the upper left.
  std::vector<Image<float>> sh;
  RenderScene s = base;
  s.lights = {Light::directional({-0.7, 0.6, 0.5}, 1.2f)};
  s.ambient = Eigen::Vector3f::Constant(0.05f);
  sh.push_back(renderPanel(h, s, 3, ShadowMode::None));
  sh.push_back(renderPanel(h, s, 3, ShadowMode::ShadowMap));
  s.lights[0].size = 20;
  sh.push_back(renderPanel(h, s, 3, ShadowMode::ShadowMap));
  writeStrip(outDir + "/render_shadows.png", sh);
  // Environment: a procedural sky (bright warm sun upper left, blue sky, dark ground), no lights.
  Image<float> env(128, 64, 3);
  for (std::size_t j = 0; j < 64; ++j)
    for (std::size_t i = 0; i < 128; ++i) {
      const Eigen::Vector3d d = EnvironmentLight::direction((i + 0.5) / 128, (j + 0.5) / 64);
      const double sun = 10.0 * std::exp(60.0 * (d.dot(Eigen::Vector3d(-0.5, 0.6, 0.62).normalized()) - 1.0));
      const double sky = d.y() > 0 ? 0.25 + 0.2 * d.y() : 0.05;
      env(i, j, 0) = float(0.6 * sky + sun);
      env(i, j, 1) = float(0.75 * sky + 0.9 * sun);
      env(i, j, 2) = float(1.0 * sky + 0.75 * sun);
    }
  RenderScene e = base;
  e.lights.clear();
  e.ambient.setZero();
  e.environment = std::make_shared<EnvironmentLight>(env.view());
  RenderScene e2 = e;
  e2.lights = {Light::directional({-0.5, 0.6, 0.62}, 0.8f, Eigen::Vector3f(1.0f, 0.9f, 0.75f))};
  e2.lights[0].size = 3;
  writeStrip(outDir + "/render_environment.png",
             {renderPanel(h, e, 3, ShadowMode::None), renderPanel(h, e2, 3, ShadowMode::ShadowMap)});
  std::printf("wrote %s/render_{normal_maps,brdf,light_directions,shadows,environment}.png\n", outDir.c_str());
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "example_050_render_thesis: %s\n", e.what());
  return 1;
}
