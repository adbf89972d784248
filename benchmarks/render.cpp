// Renderer benchmarks (issue 15), peers in the same binary:
//  - BM_Render_TorranceSparrow_2Lights_PCF: 1024 x 1024 render of a 52,900-vertex textured face
//    (the Cyberware head 'josie', its 40 x 40 scan grid resampled bilinearly to 230 x 230) with
//    three 2048^2 normal maps, Torrance-Sparrow, two soft lights with 2048^2 PCF shadow maps;
//    the time includes building the renderer (normals, both shadow maps) and rendering.
//  - BM_Render_Phong_1Light vs BM_OSMesa_Phong_1Light: Phong, one light, textured, same mesh and
//    size, per-pixel lighting in both (a GLSL 1.20 fragment shader on Mesa's llvmpipe through
//    OSMesa), setup outside the loop, each iteration clear + draw + finish.
//  - BM_ShadowRays_BVH vs BM_ShadowRays_Embree: the same 2^19 occlusion rays (from points on the
//    face towards the key light), one query per ray, parallel_for over rays in both.
#include <benchmark/benchmark.h>

#include <morphage/geometry/bvh.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/render/scene_renderer.hpp>

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#ifdef MORPHAGE_HAVE_OSMESA
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#endif
#ifdef MORPHAGE_HAVE_EMBREE
#include <embree3/rtcore.h>
#endif

#ifndef MORPHAGE_BENCH_SOURCE_DIR
#define MORPHAGE_BENCH_SOURCE_DIR "."  // run from the source tree
#endif

namespace {

constexpr int kImage = 1024;
constexpr int kGridOut = 230;  // 230^2 = 52,900 vertices

struct BenchFace {
  morphage::PointMatrix<double> V;
  morphage::TriangleMatrix F;
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv;
  morphage::Image<std::uint8_t> texture;
};

const BenchFace& benchFace() {
  static const BenchFace face = [] {
    const std::string dir = std::string(MORPHAGE_BENCH_SOURCE_DIR) + "/tests/data/cyberware/";
    const auto m = morphage::readMesh<double>(dir + "josie.obj");
    const int n = 40;
    if (m.numVertices() != std::size_t(n * n) || !m.hasUVs() || m.uvs.rows() != n * n) std::abort();
    BenchFace f;
    const int N = kGridOut;
    f.V.resize(N * N, 3);
    f.uv.resize(N * N, 2);
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) {
        const double x = double(i) * (n - 1) / (N - 1), y = double(j) * (n - 1) / (N - 1);
        const int x0 = std::min(int(x), n - 2), y0 = std::min(int(y), n - 2);
        const double ax = x - x0, ay = y - y0;
        const auto at = [&](int a, int b) { return Eigen::Index(b * n + a); };
        const double w[4] = {(1 - ax) * (1 - ay), ax * (1 - ay), (1 - ax) * ay, ax * ay};
        const Eigen::Index k[4] = {at(x0, y0), at(x0 + 1, y0), at(x0, y0 + 1), at(x0 + 1, y0 + 1)};
        Eigen::RowVector3d p = Eigen::RowVector3d::Zero();
        Eigen::RowVector2d t = Eigen::RowVector2d::Zero();
        for (int q = 0; q < 4; ++q) {
          p += w[q] * m.vertices.row(k[q]);
          t += w[q] * m.uvs.row(k[q]);
        }
        f.V.row(j * N + i) = p;
        f.uv.row(j * N + i) = t;
      }
    f.F.resize(2 * (N - 1) * (N - 1), 3);
    int r = 0;
    for (int j = 0; j + 1 < N; ++j)
      for (int i = 0; i + 1 < N; ++i) {
        const int a = j * N + i;  // same winding as the scan's faces (1, 42, 2), (1, 41, 42)
        f.F.row(r++) << a, a + N + 1, a + 1;
        f.F.row(r++) << a, a + N, a + N + 1;
      }
    f.texture = morphage::readImage(dir + "josie.png", 3);
    return f;
  }();
  return face;
}

struct BenchMaps {
  morphage::TextureSampler texture;
  std::vector<morphage::TextureSampler> normals;
};

const BenchMaps& benchMaps() {
  static const BenchMaps maps = [] {
    BenchMaps m;
    m.texture = morphage::TextureSampler::fromImage(benchFace().texture.view());
    const int S = 2048;
    std::vector<float> buf(std::size_t(S) * S * 3);
    for (int c = 0; c < 3; ++c) {
      for (int y = 0; y < S; ++y)
        for (int x = 0; x < S; ++x) {
          // Object-space normals of a face looking down +z with fine wrinkle-like ripples.
          const double u = double(x) / S, v = double(y) / S;
          Eigen::Vector3d nn(0.8 * (u - 0.5) + 0.05 * std::sin(300 * u + 40 * v) * (1.0 - 0.2 * c),
                             -0.6 * (v - 0.5) + 0.05 * std::cos(260 * v) * (1.0 - 0.2 * c), 1.0);
          nn.normalize();
          for (int k = 0; k < 3; ++k) buf[(std::size_t(y) * S + std::size_t(x)) * 3 + std::size_t(k)] = float(nn(k));
        }
      m.normals.emplace_back(buf.data(), S, S, 3);
    }
    return m;
  }();
  return maps;
}

morphage::Camera benchCamera() {
  const auto& f = benchFace();
  Eigen::AlignedBox3d box;
  box.setEmpty();
  for (Eigen::Index i = 0; i < f.V.rows(); ++i) box.extend(Eigen::Vector3d(f.V.row(i).transpose()));
  return morphage::Camera::lookAt({0, 0, 1}, {0, 0, 0}, {0, 1, 0}, 25.0, kImage, kImage).fitToBox(box, {0, 0, -1}, 0.05);
}

morphage::Light benchKeyLight() {
  morphage::Light key = morphage::Light::directional({-0.5, 0.55, 0.8}, 1.1f);
  key.size = 4.0;
  return key;
}

void BM_Render_TorranceSparrow_2Lights_PCF(benchmark::State& state) {
  const auto& f = benchFace();
  const auto& maps = benchMaps();
  morphage::RenderSurface s;
  s.uvs = f.uv;
  s.texture = &maps.texture;
  s.normalMaps = {&maps.normals[0], &maps.normals[1], &maps.normals[2]};
  morphage::RenderScene scene;
  morphage::Light fill = morphage::Light::directional({0.7, 0.05, 0.6}, 0.35f);
  fill.size = 12.0;
  scene.lights = {benchKeyLight(), fill};
  scene.ambient = Eigen::Vector3f::Constant(0.06f);
  scene.material.brdf = morphage::BRDF::TorranceSparrow;
  morphage::SceneRenderOptions opt;
  opt.shadows = morphage::ShadowMode::ShadowMap;
  opt.shadowMap.resolution = 2048;
  const morphage::Camera cam = benchCamera();
  const bool rebuild = state.range(0) != 0;
  std::unique_ptr<morphage::SceneRenderer> once;
  if (!rebuild) once = std::make_unique<morphage::SceneRenderer>(f.V, f.F, s, scene, opt);
  morphage::SceneRenderResult img;
  for (auto _ : state) {
    if (rebuild) {
      const morphage::SceneRenderer r(f.V, f.F, s, scene, opt);  // normals and both 2048^2 shadow maps
      r.render(cam, img);
    } else {
      once->render(cam, img);  // shadow maps built once (static lights and mesh)
    }
    benchmark::DoNotOptimize(img.color.data());
  }
  state.counters["vertices"] = double(f.V.rows());
}
BENCHMARK(BM_Render_TorranceSparrow_2Lights_PCF)->ArgName("rebuild_shadow_maps")->Arg(1)->Arg(0)
    ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

void BM_Render_Phong_1Light(benchmark::State& state) {
  const auto& f = benchFace();
  const auto& maps = benchMaps();
  morphage::RenderSurface s;
  s.uvs = f.uv;
  s.texture = &maps.texture;
  morphage::RenderScene scene;
  scene.lights = {morphage::Light::directional({-0.5, 0.55, 0.8}, 1.0f)};
  scene.ambient = Eigen::Vector3f::Constant(0.1f);
  scene.material.brdf = morphage::BRDF::Phong;
  scene.material.shininess = 30.0f;
  scene.material.specular = 0.3f;
  const morphage::SceneRenderer r(f.V, f.F, s, scene);
  const morphage::Camera cam = benchCamera();
  morphage::SceneRenderResult img;
  for (auto _ : state) {
    r.render(cam, img);
    benchmark::DoNotOptimize(img.color.data());
  }
}
BENCHMARK(BM_Render_Phong_1Light)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

#ifdef MORPHAGE_HAVE_OSMESA
const char* kBenchVS = R"(#version 120
varying vec3 wpos; varying vec3 wnor; varying vec2 tc;
uniform mat4 mvp;
void main() { wpos = gl_Vertex.xyz; wnor = gl_Normal; tc = gl_MultiTexCoord0.xy; gl_Position = mvp * gl_Vertex; }
)";
const char* kBenchFS = R"(#version 120
varying vec3 wpos; varying vec3 wnor; varying vec2 tc;
uniform sampler2D tex; uniform vec3 eye; uniform vec3 ldir;
void main() {
  vec3 n = normalize(wnor); vec3 v = normalize(eye - wpos);
  if (dot(n, v) < 0.0) n = -n;
  vec3 a = texture2D(tex, tc).rgb;
  float nl = dot(n, ldir);
  vec3 c = a * 0.1;
  if (nl > 0.0) { vec3 h = normalize(ldir + v); c += a * nl + vec3(0.3 * pow(max(dot(n, h), 0.0), 30.0)); }
  gl_FragColor = vec4(c, 1.0);
}
)";

GLuint benchCompile(GLenum type, const char* src) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) std::abort();
  return s;
}

void BM_OSMesa_Phong_1Light(benchmark::State& state) {
  const auto& f = benchFace();
  const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_PROFILE, OSMESA_COMPAT_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION, 2, OSMESA_CONTEXT_MINOR_VERSION, 1, 0};
  OSMesaContext ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!ctx) {
    state.SkipWithError("OSMesaCreateContextAttribs failed");
    return;
  }
  std::vector<float> fb(std::size_t(kImage) * kImage * 4);
  if (!OSMesaMakeCurrent(ctx, fb.data(), GL_FLOAT, kImage, kImage)) {
    state.SkipWithError("OSMesaMakeCurrent failed");
    OSMesaDestroyContext(ctx);
    return;
  }
  const morphage::Camera cam = benchCamera();
  // Geometry (float) with angle-weighted normals like ours.
  const auto N = morphage::vertexNormals(f.V, f.F, morphage::NormalWeighting::Angle);
  std::vector<float> pos, nor, tc;
  for (Eigen::Index i = 0; i < f.V.rows(); ++i)
    for (int k = 0; k < 3; ++k) {
      pos.push_back(float(f.V(i, k)));
      nor.push_back(float(N(i, k)));
      if (k < 2) tc.push_back(float(f.uv(i, k)));
    }
  std::vector<GLuint> idx(f.F.data(), f.F.data() + f.F.size());
  // Texture (mipmapped, trilinear, like ours).
  GLuint tex;
  glGenTextures(1, &tex);
  glBindTexture(GL_TEXTURE_2D, tex);
  const auto& T = f.texture;
  std::vector<unsigned char> flipped(T.size());  // GL row 0 = bottom = v 0
  for (std::size_t y = 0; y < T.height(); ++y)
    std::copy(T.row(T.height() - 1 - y), T.row(T.height() - 1 - y) + T.stride(), flipped.begin() + std::ptrdiff_t(y * T.stride()));
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexParameteri(GL_TEXTURE_2D, GL_GENERATE_MIPMAP, GL_TRUE);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, GLsizei(T.width()), GLsizei(T.height()), 0, GL_RGB, GL_UNSIGNED_BYTE, flipped.data());
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  const GLuint prog = glCreateProgram();
  glAttachShader(prog, benchCompile(GL_VERTEX_SHADER, kBenchVS));
  glAttachShader(prog, benchCompile(GL_FRAGMENT_SHADER, kBenchFS));
  glLinkProgram(prog);
  glUseProgram(prog);
  // MVP from our camera: GL clip = P * view; y flipped by the framebuffer origin (bottom-left).
  const Eigen::Matrix3d R = cam.rotation();  // rows right, up, forward
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  view.block<1, 3>(0, 0) = R.row(0);
  view.block<1, 3>(1, 0) = R.row(1);
  view.block<1, 3>(2, 0) = -R.row(2);
  view.block<3, 1>(0, 3) = -(Eigen::Matrix3d() << R.row(0), R.row(1), -R.row(2)).finished() * cam.eye;
  const double t = std::tan(0.5 * cam.fovY * morphage::kPi / 180), n = cam.nearPlane, fa = cam.farPlane;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 1 / (t * double(cam.width) / cam.height);
  P(1, 1) = 1 / t;
  P(2, 2) = -(fa + n) / (fa - n);
  P(2, 3) = -2 * fa * n / (fa - n);
  P(3, 2) = -1;
  const Eigen::Matrix4f mvp = (P * view).cast<float>();
  glUniformMatrix4fv(glGetUniformLocation(prog, "mvp"), 1, GL_FALSE, mvp.data());
  glUniform1i(glGetUniformLocation(prog, "tex"), 0);
  glUniform3f(glGetUniformLocation(prog, "eye"), float(cam.eye.x()), float(cam.eye.y()), float(cam.eye.z()));
  const Eigen::Vector3f l = Eigen::Vector3f(-0.5f, 0.55f, 0.8f).normalized();
  glUniform3f(glGetUniformLocation(prog, "ldir"), l.x(), l.y(), l.z());
  GLuint vbo[4];
  glGenBuffers(4, vbo);
  glBindBuffer(GL_ARRAY_BUFFER, vbo[0]);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(pos.size() * 4), pos.data(), GL_STATIC_DRAW);
  glVertexPointer(3, GL_FLOAT, 0, nullptr);
  glBindBuffer(GL_ARRAY_BUFFER, vbo[1]);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(nor.size() * 4), nor.data(), GL_STATIC_DRAW);
  glNormalPointer(GL_FLOAT, 0, nullptr);
  glBindBuffer(GL_ARRAY_BUFFER, vbo[2]);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(tc.size() * 4), tc.data(), GL_STATIC_DRAW);
  glTexCoordPointer(2, GL_FLOAT, 0, nullptr);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, vbo[3]);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(idx.size() * 4), idx.data(), GL_STATIC_DRAW);
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_NORMAL_ARRAY);
  glEnableClientState(GL_TEXTURE_COORD_ARRAY);
  glEnable(GL_DEPTH_TEST);
  glViewport(0, 0, kImage, kImage);
  glClearColor(0, 0, 0, 1);
  for (auto _ : state) {
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glDrawElements(GL_TRIANGLES, GLsizei(idx.size()), GL_UNSIGNED_INT, nullptr);
    glFinish();
    benchmark::DoNotOptimize(fb.data());
  }
  // Sanity: the face covers a good part of the image.
  std::size_t covered = 0;
  for (std::size_t k = 0; k < fb.size(); k += 4) covered += (fb[k] + fb[k + 1] + fb[k + 2]) > 0 ? 1 : 0;
  state.counters["covered_pixels"] = double(covered);
  OSMesaDestroyContext(ctx);
}
BENCHMARK(BM_OSMesa_Phong_1Light)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
#endif

struct BenchRays {
  std::vector<morphage::Ray<double>> rays;
};

const BenchRays& benchRays() {
  static const BenchRays r = [] {
    const auto& f = benchFace();
    const auto FN = morphage::faceNormals(f.V, f.F);
    BenchRays b;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> U(0, 1);
    std::uniform_int_distribution<Eigen::Index> face(0, f.F.rows() - 1);
    const Eigen::Vector3d l = benchKeyLight().direction.normalized();
    for (int k = 0; k < (1 << 19); ++k) {
      const Eigen::Index fi = face(rng);
      double a = U(rng), c = U(rng);
      if (a + c > 1) {
        a = 1 - a;
        c = 1 - c;
      }
      const Eigen::Vector3d p = (1 - a - c) * f.V.row(f.F(fi, 0)).transpose() + a * f.V.row(f.F(fi, 1)).transpose() +
                                c * f.V.row(f.F(fi, 2)).transpose();
      const Eigen::Vector3d n = FN.row(fi).transpose();
      morphage::Ray<double> ray;
      ray.origin = p + (n.dot(l) >= 0 ? 1.0 : -1.0) * 1e-5 * n;
      ray.direction = l;
      ray.tMin = 1e-6;
      b.rays.push_back(ray);
    }
    return b;
  }();
  return r;
}

void BM_ShadowRays_BVH(benchmark::State& state) {
  const auto& f = benchFace();
  const morphage::BVH<double> bvh(f.V, f.F);
  const auto& rays = benchRays().rays;
  std::vector<char> hit(rays.size());
  for (auto _ : state) {
    morphage::parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) { hit[i] = bvh.occluded(rays[i]) ? 1 : 0; },
                           std::size_t(1024));
    benchmark::DoNotOptimize(hit.data());
  }
  std::size_t n = 0;
  for (char h : hit) n += std::size_t(h);
  state.counters["occluded_fraction"] = double(n) / double(rays.size());
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(rays.size()));
}
BENCHMARK(BM_ShadowRays_BVH)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

#ifdef MORPHAGE_HAVE_EMBREE
void BM_ShadowRays_Embree(benchmark::State& state) {
  const auto& f = benchFace();
  RTCDevice dev = rtcNewDevice(nullptr);
  RTCScene scene = rtcNewScene(dev);
  RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* vb = static_cast<float*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), std::size_t(f.V.rows())));
  unsigned* ib = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), std::size_t(f.F.rows())));
  for (Eigen::Index i = 0; i < f.V.rows(); ++i)
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = float(f.V(i, k));
  for (Eigen::Index i = 0; i < f.F.rows(); ++i)
    for (int k = 0; k < 3; ++k) ib[3 * i + k] = unsigned(f.F(i, k));
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene);
  const auto& rays = benchRays().rays;
  std::vector<char> hit(rays.size());
  for (auto _ : state) {
    morphage::parallel_for(std::size_t(0), rays.size(), [&](std::size_t i) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      RTCRay r;
      r.org_x = float(rays[i].origin.x());
      r.org_y = float(rays[i].origin.y());
      r.org_z = float(rays[i].origin.z());
      r.dir_x = float(rays[i].direction.x());
      r.dir_y = float(rays[i].direction.y());
      r.dir_z = float(rays[i].direction.z());
      r.tnear = float(rays[i].tMin);
      r.tfar = std::numeric_limits<float>::infinity();
      r.mask = 0xFFFFFFFFu;
      r.flags = 0;
      r.time = 0;
      r.id = 0;
      rtcOccluded1(scene, &ctx, &r);
      hit[i] = r.tfar < 0 ? 1 : 0;
    }, std::size_t(1024));
    benchmark::DoNotOptimize(hit.data());
  }
  std::size_t n = 0;
  for (char h : hit) n += std::size_t(h);
  state.counters["occluded_fraction"] = double(n) / double(rays.size());
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(rays.size()));
  rtcReleaseScene(scene);
  rtcReleaseDevice(dev);
}
BENCHMARK(BM_ShadowRays_Embree)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
#endif

}  // namespace

BENCHMARK_MAIN();
