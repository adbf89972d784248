// `morphage photometric-stereo` (texture space) driven as a user does: a Lambertian height
// field with per-channel albedo rendered by numpy into 16-bit PNGs under four point lights;
// the normals and albedo the command writes are compared with the truth; bad inputs fail with
// the offending file named and nothing written.
#include <catch2/catch.hpp>

#include <morphage/io/image_io.hpp>
#include <morphage/io/npy.hpp>

#include <cmath>
#include <filesystem>
#include <string>

#include "support/test_support.hpp"

namespace {

const char* psCliScene = R"PY(
import numpy as np, json, sys
from PIL import Image
d = sys.argv[1]; N = int(sys.argv[2])
y, x = np.mgrid[0:N, 0:N].astype(np.float64)
u = (x + 0.5) / N; v = 1 - (y + 0.5) / N                      # row 0 at v = 1
def h(u, v): return 0.2*np.exp(-((u-.5)**2+(v-.5)**2)/0.1) + 0.003*np.sin(2*np.pi*8*u)*np.sin(2*np.pi*6*v)
e = 1e-6
hu = (h(u+e, v)-h(u-e, v))/(2*e); hv = (h(u, v+e)-h(u, v-e))/(2*e)
n = np.stack([-hu, -hv, np.ones_like(u)], -1); n /= np.linalg.norm(n, axis=-1, keepdims=True)
P = np.stack([u, v, h(u, v)], -1)
alb = np.stack([0.7+0.1*np.sin(6*u), 0.5+0.1*np.cos(5*v), 0.35+0.05*np.sin(4*u+3*v)], -1)
lights = np.array([[-1.0, -1.0, 1.5], [2.0, -1.0, 1.6], [2.0, 2.0, 1.4], [-1.0, 2.0, 1.5]])
np.save(d+'/positions.npy', P.astype(np.float32)); np.save(d+'/true_normals.npy', n); np.save(d+'/true_albedo.npy', alb)
np.save(d+'/vertex_normals.npy', n.astype(np.float32))
json.dump({'lights': [{'position': list(l)} for l in lights]}, open(d+'/lights.json', 'w'))
P32 = P.astype(np.float32).astype(np.float64)
for j, L in enumerate(lights):
    l = L - P32; l /= np.linalg.norm(l, axis=-1, keepdims=True)
    g = alb * np.clip((l*n).sum(-1), 0, None)[..., None]
    q = np.round(np.clip(g, 0, 1)*65535).astype(np.uint16)
    # PIL writes 16-bit RGB badly: write each channel as a 16-bit gray PNG and let the test merge? No:
    # write a raw .npy too, and a 16-bit PNG through the 'I;16' mode per channel.
    np.save(d+'/L%d.npy' % j, g.astype(np.float32))
    for c in range(3): Image.fromarray(q[..., c], 'I;16').save(d+'/L%d_c%d.png' % (j, c))
)PY";

std::string psCliQ(const std::string& s) { return "'" + s + "'"; }

}  // namespace

TEST_CASE("photometric-stereo: texture-space normals and albedo of a rendered height field", "[cli][photometric]") {
  if (!morphage_test::havePeer("python:numpy") || !morphage_test::havePeer("python:PIL")) return;
  namespace fs = std::filesystem;
  const std::string d = morphage_test::tmpPath("ps_cli");
  fs::remove_all(d);
  fs::create_directories(d);
  const std::size_t N = 96;
  morphage_test::writeTestFile(d + "/scene.py", psCliScene);
  REQUIRE(morphage_test::run(morphage_test::python() + " " + d + "/scene.py " + d + " " + std::to_string(N)) == 0);
  // merge the three 16-bit gray PNGs of each light into one 16-bit RGB PNG (the library's writer)
  std::string images;
  for (int j = 0; j < 4; ++j) {
    morphage::Image<std::uint16_t> rgb(N, N, 3);
    for (int c = 0; c < 3; ++c) {
      const auto g = morphage::readImage16(d + "/L" + std::to_string(j) + "_c" + std::to_string(c) + ".png");
      REQUIRE(g.channels() == 1);
      for (std::size_t y = 0; y < N; ++y)
        for (std::size_t x = 0; x < N; ++x) rgb(x, y, std::size_t(c)) = g(x, y);
    }
    const std::string p = d + "/L" + std::to_string(j) + ".png";
    morphage::writePNG(p, rgb);
    images += " " + psCliQ(p);
  }
  const std::string out = d + "/out";
  REQUIRE(morphage_test::run(morphage_test::cli() + " photometric-stereo --images" + images + " --lights " + psCliQ(d + "/lights.json") +
                             " --positions " + psCliQ(d + "/positions.npy") + " --vertex-normals " + psCliQ(d + "/vertex_normals.npy") +
                             " --refine 20 --out-dir " + psCliQ(out)) == 0);
  for (const char* f : {"normals.npy", "albedo.npy", "lights_used.png", "normals.png", "albedo.png", "positions_refined.npy", "displacement.npy"})
    CHECK(fs::exists(out + "/" + f));
  const auto nA = morphage::readNpy(out + "/normals.npy");
  REQUIRE(nA.shape == std::vector<std::size_t>{N, N, 3, 3});
  const auto aA = morphage::readNpy(out + "/albedo.npy");
  REQUIRE(aA.shape == std::vector<std::size_t>{N, N, 3});
  REQUIRE(morphage::readNpy(out + "/positions_refined.npy").shape == std::vector<std::size_t>{N, N, 3, 3});
  REQUIRE(morphage::readNpy(out + "/displacement.npy").shape == std::vector<std::size_t>{N, N, 3});
  const auto used = morphage::readImage(out + "/lights_used.png");
  CHECK(morphage::readImageInfo(out + "/albedo.png").bitDepth == 16);  // 16-bit in, 16-bit out
  const auto n = nA.toVector<double>(), a = aA.toVector<double>();
  const auto tn = morphage::readNpy(d + "/true_normals.npy").toVector<double>();
  const auto ta = morphage::readNpy(d + "/true_albedo.npy").toVector<double>();
  double errDeg = 0, albMax = 0;
  std::size_t cnt = 0;
  for (std::size_t t = 0; t < N * N; ++t) {
    if (used.pixels()[t] < 3) continue;
    for (std::size_t c = 0; c < 3; ++c) {
      double dot = 0;
      for (std::size_t q = 0; q < 3; ++q) dot += n[t * 9 + c * 3 + q] * tn[t * 3 + q];
      errDeg += std::acos(std::min(1.0, dot)) * 180 / M_PI;
      albMax = std::max(albMax, std::abs(a[t * 3 + c] - ta[t * 3 + c]) / ta[t * 3 + c]);
      ++cnt;
    }
  }
  errDeg /= double(cnt);
  INFO("texels with >= 3 lights: " << cnt / 3 << ", mean error " << errDeg << " deg, max albedo error " << albMax);
  CHECK(cnt / 3 > N * N / 2);
  CHECK(errDeg <= 0.2);
  CHECK(albMax <= 0.005);

  // .npy radiance maps work too (float, no quantisation)
  const std::string out2 = d + "/out_npy";
  std::string npys;
  for (int j = 0; j < 4; ++j) npys += " " + psCliQ(d + "/L" + std::to_string(j) + ".npy");
  REQUIRE(morphage_test::run(morphage_test::cli() + " photometric-stereo --quiet --images" + npys + " --lights " + psCliQ(d + "/lights.json") +
                             " --positions " + psCliQ(d + "/positions.npy") + " --out-dir " + psCliQ(out2)) == 0);
  CHECK(morphage::readNpy(out2 + "/normals.npy").shape == std::vector<std::size_t>{N, N, 3, 3});
}

TEST_CASE("photometric-stereo: bad input names the file and writes nothing", "[cli][photometric]") {
  if (!morphage_test::havePeer("python:numpy") || !morphage_test::havePeer("python:PIL")) return;
  namespace fs = std::filesystem;
  const std::string d = morphage_test::tmpPath("ps_cli_bad");
  fs::remove_all(d);
  fs::create_directories(d);
  morphage_test::writeTestFile(d + "/scene.py", psCliScene);
  REQUIRE(morphage_test::run(morphage_test::python() + " " + d + "/scene.py " + d + " 32") == 0);
  std::string images;
  for (int j = 0; j < 4; ++j) images += " " + psCliQ(d + "/L" + std::to_string(j) + "_c1.png");
  const std::string base = morphage_test::cli() + " photometric-stereo --quiet --lights ";
  auto fails = [&](const std::string& args, const std::string& expect) {
    const std::string out = d + "/out", err = d + "/err.txt";
    fs::remove_all(out);
    const int rc = morphage_test::run(base + args + " --out-dir " + psCliQ(out) + " 2> " + psCliQ(err));
    INFO(args << "\n" << morphage_test::readTestFile(err));
    CHECK(rc != 0);
    CHECK(morphage_test::readTestFile(err).find(expect) != std::string::npos);
    CHECK(!fs::exists(out));
  };
  // mismatched image size
  morphage::Image<std::uint8_t> small(20, 32, 1, 100);
  morphage::writePNG(d + "/small.png", small);
  fails(psCliQ(d + "/lights.json") + " --positions " + psCliQ(d + "/positions.npy") + " --images" + images.substr(0, images.rfind(' ')) + " " +
            psCliQ(d + "/small.png"),
        "small.png");
  // a light behind every texel
  morphage_test::writeTestFile(d + "/behind.json", R"({"lights":[{"position":[-1,-1,1.5]},{"position":[2,-1,1.6]},{"position":[2,2,1.4]},{"direction":[0,0,-1]}]})");
  fails(psCliQ(d + "/behind.json") + " --positions " + psCliQ(d + "/positions.npy") + " --images" + images, "behind every texel");
  fails(psCliQ(d + "/behind.json") + " --positions " + psCliQ(d + "/positions.npy") + " --images" + images, "behind.json");
  // NaN in the geometry map
  REQUIRE(morphage_test::run(morphage_test::python() + " -c \"import numpy as np; P=np.load('" + d + "/positions.npy'); P[3,5,2]=np.nan; np.save('" + d +
                             "/nan.npy', P)\"") == 0);
  fails(psCliQ(d + "/lights.json") + " --positions " + psCliQ(d + "/nan.npy") + " --images" + images, "nan.npy");
  // more images than lights
  fails(psCliQ(d + "/lights.json") + " --positions " + psCliQ(d + "/positions.npy") + " --images" + images + images.substr(0, images.find(' ', 1)),
        "lights.json");
}

// ---- the whole chain from photos: `morphage texture` and `photometric-stereo --mesh` ----------
#include <morphage/capture/geometry_map.hpp>
#include <morphage/capture/io/cameras_json.hpp>
#include <morphage/capture/io/lights_json.hpp>
#include <morphage/geometry/bvh.hpp>
#include <morphage/geometry/normals.hpp>
#include <morphage/io/mesh_io.hpp>

namespace {

// a lat-long sphere (radius 1) with per-vertex UVs in [0, 1]^2, counter-clockwise from outside
morphage::TriangleMesh<double> psCliSphere(int nu, int nv) {
  morphage::TriangleMesh<double> m;
  m.vertices.resize((nu + 1) * (nv + 1), 3);
  m.uvs.resize((nu + 1) * (nv + 1), 2);
  m.faces.resize(2 * nu * nv, 3);
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      const double s = double(i) / nu, t = double(j) / nv, phi = 2 * M_PI * s, theta = M_PI * t;
      const int k = j * (nu + 1) + i;
      m.vertices.row(k) << std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi);
      m.uvs.row(k) << s, 1 - t;
    }
  int f = 0;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const int a = j * (nu + 1) + i, b = a + 1, c = a + nu + 1, d = c + 1;
      m.faces.row(f++) << a, b, c;
      m.faces.row(f++) << b, d, c;
    }
  return m;
}

morphage::CameraModel psCliCamera(const std::string& name, const Eigen::Vector3d& eye, int W, int H, double f) {
  const Eigen::Vector3d z = (-eye).normalized(), x = z.cross(Eigen::Vector3d(0, 1, 0)).normalized(), y = z.cross(x);
  morphage::OpenCVCameraParameters p;
  p.fx = p.fy = f, p.cx = 0.5 * (W - 1), p.cy = 0.5 * (H - 1);
  p.R.row(0) = x.transpose(), p.R.row(1) = y.transpose(), p.R.row(2) = z.transpose();
  p.t = -(p.R * eye);
  return morphage::CameraModel::opencv(name, W, H, p);
}

Eigen::Vector3d psCliAlbedo(double u, double v) {
  return {0.6 + 0.15 * std::sin(2 * M_PI * 3 * u), 0.45 + 0.1 * std::cos(2 * M_PI * 2 * v), 0.3 + 0.1 * std::sin(2 * M_PI * (u + v))};
}

// renders the sphere: shading normal = interpolated vertex normal, Lambert under `light`
// (no light: the albedo itself), cast shadows by the BVH; 16-bit
morphage::Image<std::uint16_t> psCliRender(const morphage::CameraModel& cam, const morphage::TriangleMesh<double>& m,
                                           const morphage::PointMatrix<double>& N, const morphage::BVH<double>& bvh,
                                           const morphage::PhotometricLight* light) {
  morphage::Image<std::uint16_t> img(std::size_t(cam.width()), std::size_t(cam.height()), 3, 0);
  for (int y = 0; y < cam.height(); ++y)
    for (int x = 0; x < cam.width(); ++x) {
      const auto r = cam.tryRay(Eigen::Vector2d(x, y));
      morphage::Ray<double> ray;
      ray.origin = r.origin, ray.direction = r.direction;
      const auto hit = bvh.intersect(ray);
      if (!hit.hit()) continue;
      const Eigen::Vector3d b = hit.barycentric();
      Eigen::Vector2d uv = Eigen::Vector2d::Zero();
      Eigen::Vector3d n = Eigen::Vector3d::Zero(), p = Eigen::Vector3d::Zero();
      for (int k = 0; k < 3; ++k) {
        const int vi = m.faces(hit.face, k);
        uv += b[k] * m.uvs.row(vi).transpose(), n += b[k] * N.row(vi).transpose(), p += b[k] * m.vertices.row(vi).transpose();
      }
      n.normalize();
      double shade = 1;
      if (light) {
        const Eigen::Vector3d l = (light->position - p).normalized();
        shade = std::max(0.0, l.dot(n));
        morphage::Ray<double> sr;
        sr.origin = p + 1e-6 * l, sr.direction = l, sr.tMax = (light->position - p).norm();
        if (shade > 0 && bvh.occluded(sr)) shade = 0;
      }
      const Eigen::Vector3d c = shade * psCliAlbedo(uv.x(), uv.y());
      for (int q = 0; q < 3; ++q) img(std::size_t(x), std::size_t(y), std::size_t(q)) = std::uint16_t(std::lround(std::min(1.0, c[q]) * 65535));
    }
  return img;
}

}  // namespace

TEST_CASE("texture and photometric-stereo --mesh on synthetic photos of a sphere", "[cli][photometric]") {
  namespace fs = std::filesystem;
  const std::string d = morphage_test::tmpPath("ps_cli_mesh");
  fs::remove_all(d);
  fs::create_directories(d + "/photos");
  const auto m = psCliSphere(48, 24);
  morphage::writeMesh(d + "/sphere.obj", m);
  const morphage::BVH<double> bvh(m.vertices, m.faces);
  const auto N = morphage::vertexNormals(m.vertices, m.faces);
  std::vector<morphage::CameraModel> cams;
  for (int k = 0; k < 3; ++k) {
    const double a = -M_PI / 2 + 0.6 * (k - 1);
    cams.push_back(psCliCamera("cam" + std::to_string(k), 4.0 * Eigen::Vector3d(std::cos(a), 0.3, std::sin(a)), 320, 280, 350));
  }
  morphage::writeCamerasJson(d + "/cameras.json", cams);
  std::vector<morphage::PhotometricLight> lights{morphage::PhotometricLight::point({-3, 2, -3}), morphage::PhotometricLight::point({3, 2, -3}),
                                                 morphage::PhotometricLight::point({0, -2.5, -3.5}), morphage::PhotometricLight::point({0, 3, -2})};
  morphage::writeLightsJson(d + "/lights.json", lights);
  std::string images;
  for (int k = 0; k < 3; ++k) {
    const std::string p = d + "/albedo_cam" + std::to_string(k) + ".png";
    morphage::writePNG(p, psCliRender(cams[std::size_t(k)], m, N, bvh, nullptr));
    images += " " + psCliQ(p);
    for (std::size_t j = 0; j < lights.size(); ++j)
      morphage::writePNG(d + "/photos/cam" + std::to_string(k) + "_light" + std::to_string(j) + ".png", psCliRender(cams[std::size_t(k)], m, N, bvh, &lights[j]));
  }
  const int S = 128;
  // texture
  REQUIRE(morphage_test::run(morphage_test::cli() + " texture --quiet --mesh " + psCliQ(d + "/sphere.obj") + " --cameras " + psCliQ(d + "/cameras.json") +
                             " --images" + images + " --size " + std::to_string(S) + " --out " + psCliQ(d + "/tex.png") + " --weights-dir " +
                             psCliQ(d + "/weights") + " --vertex-colors " + psCliQ(d + "/colored.ply")) == 0);
  const auto tex = morphage::readImage16(d + "/tex.png");
  CHECK(morphage::readImageInfo(d + "/tex.png").bitDepth == 16);
  CHECK(fs::exists(d + "/weights/weight_0_cam0.png"));
  CHECK(morphage::readMesh<double>(d + "/colored.ply").colors.rows() == m.vertices.rows());
  const auto gm = morphage::computeGeometryMap<float>(m, S, S);
  morphage::Image<std::uint8_t> seen(S, S, 1, 0);
  double se = 0;
  std::size_t n = 0;
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x) {
      const Eigen::Vector2d uv = morphage::texelCenterUV(x, y, S, S);
      const Eigen::Vector3d p = gm.position(x, y).cast<double>(), nn = gm.normal(x, y).cast<double>();
      bool vis = false;
      for (const auto& c : cams) vis = vis || (c.center() - p).normalized().dot(nn) > 0.4;
      if (!gm.covered(x, y) || !vis) continue;
      const Eigen::Vector3d t = psCliAlbedo(uv.x(), uv.y());
      for (int c = 0; c < 3; ++c) se += std::pow(tex(std::size_t(x), std::size_t(y), std::size_t(c)) / 65535.0 - t[c], 2), ++n;
    }
  INFO("texture RMS on well-seen texels " << std::sqrt(se / double(n)) * 255 << "/255 over " << n / 3);
  CHECK(n > 3000);
  CHECK(std::sqrt(se / double(n)) * 255 <= 2.0);
  // photometric stereo from the photos
  const std::string out = d + "/ps";
  REQUIRE(morphage_test::run(morphage_test::cli() + " photometric-stereo --quiet --mesh " + psCliQ(d + "/sphere.obj") + " --cameras " +
                             psCliQ(d + "/cameras.json") + " --lights " + psCliQ(d + "/lights.json") + " --photos-dir " + psCliQ(d + "/photos") +
                             " --size " + std::to_string(S) + " --out-dir " + psCliQ(out)) == 0);
  const auto nn = morphage::readNpy(out + "/normals.npy");
  REQUIRE(nn.shape == std::vector<std::size_t>{std::size_t(S), std::size_t(S), 3, 3});
  const auto nv = nn.toVector<double>();
  const auto used = morphage::readImage(out + "/lights_used.png");
  double err = 0;
  std::size_t cnt = 0;
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x) {
      if (!gm.covered(x, y) || used(std::size_t(x), std::size_t(y)) < 3) continue;
      const Eigen::Vector3d t = gm.normal(x, y).cast<double>().normalized();
      const std::size_t i = (std::size_t(y) * S + std::size_t(x)) * 9 + 3;  // green
      err += std::acos(std::min(1.0, t.dot(Eigen::Vector3d(nv[i], nv[i + 1], nv[i + 2])))) * 180 / M_PI;
      ++cnt;
    }
  INFO("photometric normals from photos: " << cnt << " texels with >= 3 lights, mean error " << err / double(std::max<std::size_t>(cnt, 1)) << " deg");
  CHECK(cnt > 1000);
  CHECK(err / double(cnt) <= 1.0);
  // a missing photo is named
  fs::remove(d + "/photos/cam2_light3.png");
  const std::string bad = d + "/ps_bad";
  CHECK(morphage_test::run(morphage_test::cli() + " photometric-stereo --quiet --mesh " + psCliQ(d + "/sphere.obj") + " --cameras " +
                           psCliQ(d + "/cameras.json") + " --lights " + psCliQ(d + "/lights.json") + " --photos-dir " + psCliQ(d + "/photos") +
                           " --size 32 --out-dir " + psCliQ(bad) + " 2> " + psCliQ(d + "/err.txt")) != 0);
  CHECK(morphage_test::readTestFile(d + "/err.txt").find("cam2_light3.png") != std::string::npos);
  CHECK(!fs::exists(bad));
}
