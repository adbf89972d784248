// `morphage render` end to end, in its linear float output: a sphere under a directional light
// against the closed forms (Lambert RMS, Blinn-Phong and Torrance-Sparrow at sampled pixels,
// from the analytic ray-sphere hit of the issue's look_at pixel convention), per-channel normal
// maps against single-map renders, the sRGB PNG, a calibrated OpenCV camera against the
// equivalent look_at, and bad input (clear error, exit 1, nothing written).
#include <morphage/io/image_io.hpp>
#include <morphage/io/npy.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>
#include <sys/wait.h>

#include "support/icosphere.hpp"
#include "support/test_support.hpp"

namespace {

int renderCliExit(const std::string& args) {
  const int status = morphage_test::run("'" + morphage_test::cli() + "' render " + args);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string renderCliDir(const std::string& name) {
  const std::string d = morphage_test::tmpPath("cli_render_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// Icosphere (radius 1) as OBJ with exact normals (vn = position).
void renderCliWriteSphere(const std::string& path, int levels, bool withNormals = true) {
  const morphage_test::Icosphere sph = morphage_test::icosphere(levels);
  std::ostringstream o;
  o.precision(17);
  for (Eigen::Index i = 0; i < sph.V.rows(); ++i) o << "v " << sph.V(i, 0) << " " << sph.V(i, 1) << " " << sph.V(i, 2) << "\n";
  if (withNormals)
    for (Eigen::Index i = 0; i < sph.V.rows(); ++i) o << "vn " << sph.V(i, 0) << " " << sph.V(i, 1) << " " << sph.V(i, 2) << "\n";
  for (Eigen::Index i = 0; i < sph.F.rows(); ++i) {
    const auto x = sph.F.row(i);
    if (withNormals)
      o << "f " << x[0] + 1 << "//" << x[0] + 1 << " " << x[1] + 1 << "//" << x[1] + 1 << " " << x[2] + 1 << "//" << x[2] + 1 << "\n";
    else
      o << "f " << x[0] + 1 << " " << x[1] + 1 << " " << x[2] + 1 << "\n";
  }
  morphage_test::writeTestFile(path, o.str());
}

// The issue's look_at convention written out: eye (0, 0, 4), target 0, up +y.
bool renderCliHit(int i, int j, int W, int H, double fovY, Eigen::Vector3d& q, Eigen::Vector3d& v) {
  const double tn = std::tan(0.5 * fovY * 3.14159265358979323846 / 180.0);
  const double x = (2.0 * (i + 0.5) / W - 1.0) * tn * double(W) / H, y = (1.0 - 2.0 * (j + 0.5) / H) * tn;
  const Eigen::Vector3d o(0, 0, 4), d = Eigen::Vector3d(x, y, -1.0).normalized();
  const double b = o.dot(d), c = o.squaredNorm() - 1.0, disc = b * b - c;
  if (disc <= 0) return false;
  q = o + (-b - std::sqrt(disc)) * d;
  v = -d;
  return true;
}

std::string renderCliScene(const std::string& brdf, const std::string& extraMaterial = "") {
  return R"({"camera": {"look_at": {"eye": [0, 0, 4], "target": [0, 0, 0], "up": [0, 1, 0], "fov_y_degrees": 30}},
 "lights": [{"type": "directional", "direction": [0.3, 0.4, 1.0], "intensity": 1.0, "color": [1, 1, 1]}],
 "ambient": [0.05, 0.05, 0.05], "background": [0, 0, 0],
 "material": {"albedo": [0.6, 0.45, 0.35], "brdf": ")" + brdf + R"(", "specular": 0.5, "shininess": 12, "roughness": 0.3, "ior": 1.5)" +
         extraMaterial + "}}";
}

double renderCliExpected(const std::string& brdf, double albedo, const Eigen::Vector3d& n, const Eigen::Vector3d& v) {
  const Eigen::Vector3d l = Eigen::Vector3d(0.3, 0.4, 1.0).normalized();
  const double nl = n.dot(l);
  double S = 0;
  if (nl > 0) {
    const Eigen::Vector3d h = (l + v).normalized();
    const double nh = n.dot(h), nv = n.dot(v), vh = v.dot(h);
    if (brdf == "phong") S = 0.5 * std::pow(nh, 12.0);
    if (brdf == "torrance-sparrow") {
      const double m = 0.3, c2 = nh * nh, tan2 = (1 - c2) / c2;
      const double D = std::exp(-tan2 / (m * m)) / (3.14159265358979323846 * m * m * c2 * c2);
      const double f0 = 0.04, F = f0 + (1 - f0) * std::pow(1 - vh, 5);
      const double G = std::min({1.0, 2 * nh * nv / vh, 2 * nh * nl / vh});
      S = 0.5 * D * F * G / (4 * nv);
    }
  }
  return albedo * std::max(0.0, nl) + S + 0.05 * albedo;
}

}  // namespace

TEST_CASE("CLI render: sphere against the closed forms in the float output", "[cli][render][slow]") {
  const std::string dir = renderCliDir("sphere");
  renderCliWriteSphere(dir + "/sphere.obj", 7);
  const int W = 120, H = 100;
  const double albedo[3] = {0.6, 0.45, 0.35};
  for (const std::string brdf : {"lambert", "phong", "torrance-sparrow"}) {
    morphage_test::writeTestFile(dir + "/scene.json", renderCliScene(brdf));
    const std::string out = dir + "/" + brdf;
    REQUIRE(renderCliExit("--quiet --mesh '" + dir + "/sphere.obj' --scene '" + dir + "/scene.json' --size 120x100 --out '" + out +
                          ".png' --out-float '" + out + ".npy'") == 0);
    const morphage::NpyArray a = morphage::readNpy(out + ".npy");
    REQUIRE(a.shape == std::vector<std::size_t>{std::size_t(H), std::size_t(W), 3});
    const std::vector<double> img = a.toVector<double>();
    const morphage::Image<std::uint8_t> png = morphage::readImage(out + ".png");
    double se = 0, worst = 0;
    std::size_t n = 0, sampled = 0;
    for (int j = 0; j < H; ++j)
      for (int i = 0; i < W; ++i) {
        Eigen::Vector3d q, v;
        const double* px = &img[std::size_t((j * W + i) * 3)];
        if (!renderCliHit(i, j, W, H, 30.0, q, v)) {
          CHECK(px[0] == 0.0);
          continue;
        }
        if (px[0] == 0.0 && px[1] == 0.0) continue;  // between the polygon and the sphere outline
        for (int c = 0; c < 3; ++c) {
          const double e = renderCliExpected(brdf, albedo[c], q, v);
          se += (px[c] - e) * (px[c] - e);
          ++n;
          if (q.dot(v) > 0.5 && i % 4 == 0 && j % 4 == 0) worst = std::max(worst, std::abs(px[c] - e) / e);
          // The PNG is the sRGB encoding of the clamped float.
          const double lin = std::min(1.0, std::max(0.0, px[c]));
          const double srgb = lin <= 0.0031308 ? 12.92 * lin : 1.055 * std::pow(lin, 1 / 2.4) - 0.055;
          CHECK(std::abs(double(png(std::size_t(i), std::size_t(j), std::size_t(c))) - 255 * srgb) <= 0.51);
        }
        sampled += (q.dot(v) > 0.5 && i % 4 == 0 && j % 4 == 0) ? 1 : 0;
      }
    const double rms = std::sqrt(se / double(n));
    INFO(brdf << ": RMS " << rms * 255 << "/255, worst relative at " << sampled << " sampled pixels " << worst);
    CHECK(n > 3 * 2500);
    CHECK(sampled > 100);
    CHECK(rms < 0.5 / 255);
    CHECK(worst < 1e-4);
  }
}

TEST_CASE("CLI render: per-channel normal maps equal the single-map renders channel by channel", "[cli][render]") {
  if (!morphage_test::havePeer("python:numpy")) return;
  const std::string dir = renderCliDir("normalmaps");
  // A 20 x 20 grid on z = 0 with vt = (x, y).
  std::ostringstream o;
  const int n = 20;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) o << "v " << double(i) / n << " " << double(j) / n << " 0\nvt " << double(i) / n << " " << double(j) / n << "\n";
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i + 1;
      o << "f " << a << "/" << a << " " << a + 1 << "/" << a + 1 << " " << a + n + 2 << "/" << a + n + 2 << "\n";
      o << "f " << a << "/" << a << " " << a + n + 2 << "/" << a + n + 2 << " " << a + n + 1 << "/" << a + n + 1 << "\n";
    }
  morphage_test::writeTestFile(dir + "/grid.obj", o.str());
  morphage_test::writeTestFile(dir + "/mk.py", R"(import numpy as np, sys
d = sys.argv[1]
y, x = np.mgrid[0:48, 0:48].astype(np.float64)
for c, name in enumerate("rgb"):
    nx = 0.6 * np.sin(0.25 * (c + 1) * x + 0.1 * y); ny = 0.5 * np.cos(0.2 * y * (3 - c)); nz = np.ones_like(x)
    m = np.stack([nx, ny, nz], axis=2); m /= np.linalg.norm(m, axis=2, keepdims=True)
    np.save(d + "/n" + name + ".npy", m.astype(np.float32))
np.save(d + "/small.npy", np.zeros((8, 8, 3), np.float32) + [0, 0, 1])
)");
  REQUIRE(morphage_test::run("\"" + morphage_test::python() + "\" '" + dir + "/mk.py' '" + dir + "'") == 0);
  morphage_test::writeTestFile(dir + "/scene.json", R"({"camera": {"look_at": {"eye": [0.5, 0.4, 2.0], "target": [0.5, 0.5, 0], "fov_y_degrees": 35}},
 "lights": [{"type": "directional", "direction": [0.3, 0.5, 1.0]}, {"type": "point", "position": [0.2, 0.8, 1.5], "intensity": 0.5}],
 "ambient": [0.05, 0.05, 0.05], "material": {"albedo": [0.8, 0.6, 0.5], "brdf": "torrance-sparrow"}})");
  const std::string base = "--quiet --mesh '" + dir + "/grid.obj' --scene '" + dir + "/scene.json' --size 80x80 ";
  REQUIRE(renderCliExit(base + "--normal-maps '" + dir + "/nr.npy' '" + dir + "/ng.npy' '" + dir + "/nb.npy' --out '" + dir +
                        "/all.png' --out-float '" + dir + "/all.npy'") == 0);
  const std::vector<double> all = morphage::readNpy(dir + "/all.npy").toVector<double>();
  std::vector<std::vector<double>> single;
  for (const std::string c : {"r", "g", "b"}) {
    REQUIRE(renderCliExit(base + "--normal-map '" + dir + "/n" + c + ".npy' --out '" + dir + "/" + c + ".png' --out-float '" + dir +
                          "/" + c + ".npy'") == 0);
    single.push_back(morphage::readNpy(dir + "/" + c + ".npy").toVector<double>());
  }
  double maxDiff = 0, between = 0;
  for (std::size_t k = 0; k < all.size(); ++k) {
    maxDiff = std::max(maxDiff, std::abs(all[k] - single[k % 3][k]));
    between = std::max(between, std::abs(single[0][k] - single[2][k]));
  }
  CHECK(maxDiff < 1e-6);
  CHECK(between > 0.05);
  // A normal map of another size than the texture is refused.
  morphage::Image<std::uint8_t> tex(32, 32, 3, 128);
  morphage::writePNG(dir + "/tex.png", tex.view());
  CHECK(renderCliExit(base + "--texture '" + dir + "/tex.png' --normal-map '" + dir + "/nr.npy' --out '" + dir +
                      "/bad.png' 2> '" + dir + "/err.txt'") == 1);
  CHECK(morphage_test::readTestFile(dir + "/err.txt").find("48x48") != std::string::npos);
  CHECK(renderCliExit(base + "--normal-maps '" + dir + "/nr.npy' '" + dir + "/small.npy' '" + dir + "/nb.npy' --out '" + dir +
                      "/bad.png' 2> /dev/null") == 1);
  CHECK_FALSE(std::filesystem::exists(dir + "/bad.png"));
}

TEST_CASE("CLI render: an OpenCV camera entry renders as the equivalent look_at camera", "[cli][render][camera]") {
  const std::string dir = renderCliDir("camera");
  renderCliWriteSphere(dir + "/sphere.obj", 4);
  // Eye at (0, 0, 4) looking at -z, up +y: camera x = world x, camera y = -world y, z = -world z.
  const double f = 0.5 * 100 / std::tan(0.5 * 30 * 3.14159265358979323846 / 180);
  std::ostringstream cam;
  cam.precision(17);
  cam << R"({"camera": {"name": "c0", "model": "opencv", "width": 120, "height": 100, "fx": )" << f << ", \"fy\": " << f
      << R"(, "cx": 59.5, "cy": 49.5, "R": [[1, 0, 0], [0, -1, 0], [0, 0, -1]], "t": [0, 0, 4]},
 "lights": [{"type": "directional", "direction": [0.3, 0.4, 1.0]}], "material": {"brdf": "phong"}})";
  morphage_test::writeTestFile(dir + "/cv.json", cam.str());
  morphage_test::writeTestFile(dir + "/la.json", R"({"camera": {"look_at": {"eye": [0, 0, 4], "target": [0, 0, 0], "up": [0, 1, 0], "fov_y_degrees": 30}},
 "lights": [{"type": "directional", "direction": [0.3, 0.4, 1.0]}], "material": {"brdf": "phong"}})");
  REQUIRE(renderCliExit("--quiet --mesh '" + dir + "/sphere.obj' --scene '" + dir + "/cv.json' --out '" + dir +
                        "/cv.png' --out-float '" + dir + "/cv.npy'") == 0);
  REQUIRE(renderCliExit("--quiet --mesh '" + dir + "/sphere.obj' --scene '" + dir + "/la.json' --size 120x100 --out '" + dir +
                        "/la.png' --out-float '" + dir + "/la.npy'") == 0);
  const auto a = morphage::readNpy(dir + "/cv.npy").toVector<double>(), b = morphage::readNpy(dir + "/la.npy").toVector<double>();
  REQUIRE(a.size() == b.size());
  double worst = 0;
  for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, std::abs(a[k] - b[k]));
  CHECK(worst < 1e-4);
  // With lens distortion the picture is resampled (not silently pinhole): it differs, and the
  // centre, where distortion vanishes, still agrees.
  std::string d = cam.str();
  d.replace(d.find("\"R\""), 0, "\"dist\": [-0.2, 0.05, 0, 0, 0], ");
  morphage_test::writeTestFile(dir + "/cvd.json", d);
  REQUIRE(renderCliExit("--quiet --mesh '" + dir + "/sphere.obj' --scene '" + dir + "/cvd.json' --out '" + dir +
                        "/cvd.png' --out-float '" + dir + "/cvd.npy'") == 0);
  const auto c = morphage::readNpy(dir + "/cvd.npy").toVector<double>();
  double diff = 0;
  for (std::size_t k = 0; k < a.size(); ++k) diff = std::max(diff, std::abs(a[k] - c[k]));
  CHECK(diff > 0.1);
  const std::size_t centre = std::size_t((50 * 120 + 60) * 3);
  CHECK(c[centre] == Approx(a[centre]).epsilon(0.02));
}

TEST_CASE("CLI render: depth, normal and albedo buffers against the analytic sphere", "[cli][render]") {
  const std::string dir = renderCliDir("buffers");
  renderCliWriteSphere(dir + "/sphere.obj", 5);
  morphage_test::writeTestFile(dir + "/scene.json", renderCliScene("phong"));
  const int W = 90, H = 70;
  REQUIRE(renderCliExit("--quiet --mesh '" + dir + "/sphere.obj' --scene '" + dir + "/scene.json' --size 90x70 --supersample 3 --out '" +
                        dir + "/b.png' --out-depth '" + dir + "/d.npy' --out-normals '" + dir + "/n.npy' --out-albedo '" + dir +
                        "/a.npy'") == 0);
  const morphage::NpyArray da = morphage::readNpy(dir + "/d.npy"), na = morphage::readNpy(dir + "/n.npy"),
                           aa = morphage::readNpy(dir + "/a.npy");
  REQUIRE(da.shape == std::vector<std::size_t>{std::size_t(H), std::size_t(W)});
  REQUIRE(na.shape == std::vector<std::size_t>{std::size_t(H), std::size_t(W), 3});
  REQUIRE(aa.shape == std::vector<std::size_t>{std::size_t(H), std::size_t(W), 3});
  const auto d = da.toVector<double>(), n = na.toVector<double>(), al = aa.toVector<double>();
  const double albedo[3] = {0.6, 0.45, 0.35};
  double worstDepth = 0, worstNormal = 0;
  int inside = 0;
  for (int j = 0; j < H; ++j)
    for (int i = 0; i < W; ++i) {
      const std::size_t p = std::size_t(j * W + i);
      Eigen::Vector3d q, v;
      const bool hit = renderCliHit(i, j, W, H, 30.0, q, v);
      if (std::isinf(d[p])) {
        // Background: only outside the polygonal outline (a sliver inside the analytic disk).
        CHECK((n[3 * p] == 0 && n[3 * p + 1] == 0 && n[3 * p + 2] == 0 && al[3 * p] == 0));
        if (hit) CHECK(q.dot(v) < 0.2);
        continue;
      }
      REQUIRE(hit);
      if (q.dot(v) < 0.3) continue;  // near the outline the polygon and the sphere part
      ++inside;
      // Eye (0, 0, 4) looking along -z: depth is 4 - z of the visible point.
      worstDepth = std::max(worstDepth, std::abs(d[p] - (4.0 - q.z())));
      const Eigen::Vector3d nn(n[3 * p], n[3 * p + 1], n[3 * p + 2]);
      worstNormal = std::max(worstNormal, (nn - q).norm());
      for (int c = 0; c < 3; ++c) CHECK(std::abs(al[3 * p + std::size_t(c)] - albedo[c]) < 1e-6);
    }
  INFO("inside pixels " << inside << ", worst depth error " << worstDepth << ", worst normal error " << worstNormal);
  CHECK(inside > 1000);
  CHECK(worstDepth < 2e-3);   // the 5-times subdivided icosphere lies within 1.2e-3 of the sphere
  CHECK(worstNormal < 1e-2);  // interpolated exact vertex normals
  // Only .npy buffers; nothing written on refusal.
  CHECK(renderCliExit("--quiet --mesh '" + dir + "/sphere.obj' --out '" + dir + "/x.png' --out-depth '" + dir + "/x.png' 2> /dev/null") == 2);  // two outputs on one path
  CHECK(!std::filesystem::exists(dir + "/x.png"));
}

TEST_CASE("CLI render: a Tsai camera entry, with and without radial distortion", "[cli][render][camera]") {
  if (!morphage_test::havePeer("python:numpy")) return;
  const std::string dir = renderCliDir("tsai");
  renderCliWriteSphere(dir + "/sphere.obj", 4);
  // All angles 0: the camera sits at z = -4 looking towards +z; 200 pixels per unit of f = 1
  // sensor length; principal point (59.5, 49.5) in OpenCV pixel coordinates (centres at integers).
  // Unlit, ambient 1, black background: the image is the sphere's silhouette, a disk of radius
  // 200 tan(asin(1/4)) pixels without distortion.
  const auto scene = [&](double kappa) {
    return R"({"camera": {"name": "t", "model": "tsai", "width": 120, "height": 100, "rotation": [0, 0, 0],
      "translation": [0, 0, 4], "f": 1, "kappa1": )" + std::to_string(kappa) +
           R"(, "sx": 1, "dx": 0.005, "dy": 0.005, "Cx": 59.5, "Cy": 49.5},
      "lights": [], "ambient": [1, 1, 1], "background": [0, 0, 0], "material": {"brdf": "lambert", "albedo": [1, 1, 1]}})";
  };
  std::vector<int> area;
  for (const double kappa : {0.0, 20.0}) {
    morphage_test::writeTestFile(dir + "/s.json", scene(kappa));
    REQUIRE(renderCliExit("--quiet --mesh '" + dir + "/sphere.obj' --scene '" + dir + "/s.json' --out '" + dir + "/s.png' --out-float '" +
                          dir + "/s.npy'") == 0);
    const auto a = morphage::readNpy(dir + "/s.npy").toVector<double>();
    int n = 0;
    for (std::size_t k = 0; k < a.size(); k += 3) n += a[k] > 0.5 ? 1 : 0;
    area.push_back(n);
  }
  const double R = 200 * std::tan(std::asin(0.25));
  int want = 0;
  for (int j = 0; j < 100; ++j)
    for (int i = 0; i < 120; ++i) want += (i - 59.5) * (i - 59.5) + (j - 49.5) * (j - 49.5) < R * R ? 1 : 0;
  INFO("silhouette pixels " << area[0] << " (kappa1 = 0), " << area[1] << " (kappa1 = 20), analytic " << want);
  CHECK(std::abs(area[0] - want) < 0.02 * want);  // the 4-times subdivided icosphere is 0.3 % smaller in area
  // With distortion: d(x) = (1 + kappa1 |x|^2) x maps the distorted sensor radius r_d to the
  // undistorted f tan(asin(1/4)); solve r_d + 20 r_d^3 = 0.005 R by Newton.
  double rd = 0.005 * R;
  for (int it = 0; it < 50; ++it) rd -= (rd + 20 * rd * rd * rd - 0.005 * R) / (1 + 60 * rd * rd);
  const double Rd = rd / 0.005;
  int want2 = 0;
  for (int j = 0; j < 100; ++j)
    for (int i = 0; i < 120; ++i) want2 += (i - 59.5) * (i - 59.5) + (j - 49.5) * (j - 49.5) < Rd * Rd ? 1 : 0;
  INFO("distorted analytic " << want2);
  CHECK(std::abs(area[1] - want2) < 0.02 * want2);
  CHECK(area[1] < 0.8 * area[0]);  // the disk shrinks: distortion is applied, not ignored
}

TEST_CASE("CLI render: a constant environment gives pi L albedo", "[cli][render][env]") {
  if (!morphage_test::havePeer("python:numpy")) return;
  const std::string dir = renderCliDir("env");
  renderCliWriteSphere(dir + "/sphere.obj", 4);
  // Flat RGBE, 32 x 16, radiance (0.5, 0.25, 1.0) everywhere: mantissas 128 with exponents 128, 127, 129.
  morphage_test::writeTestFile(dir + "/mk.py", R"(import sys
W, H = 32, 16
out = bytearray(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (H, W))
# r = 0.5 = 128/256 * 2^0, g = 0.25 = 64/256, b = 1.0 = 256/256 -> with shared exponent 2^1: (64, 32, 128, 129)
for i in range(W * H):
    out += bytes([64, 32, 128, 129])
open(sys.argv[1], "wb").write(out)
)");
  REQUIRE(morphage_test::run("\"" + morphage_test::python() + "\" '" + dir + "/mk.py' '" + dir + "/const.hdr'") == 0);
  morphage_test::writeTestFile(dir + "/scene.json", R"({"camera": {"look_at": {"eye": [0, 0, 4], "target": [0, 0, 0], "fov_y_degrees": 30}},
 "material": {"brdf": "lambert", "albedo": [0.6, 0.4, 0.2]}})");
  const double L[3] = {0.5, 0.25, 1.0}, albedo[3] = {0.6, 0.4, 0.2};
  for (const std::string& scene : {"--scene '" + dir + "/scene.json'", std::string("")}) {
    REQUIRE(renderCliExit("--quiet --mesh '" + dir + "/sphere.obj' " + scene + " --brdf lambert --env '" + dir +
                          "/const.hdr' --size 64x64 --out '" + dir + "/e.png' --out-float '" + dir + "/e.npy'") == 0);
    const auto a = morphage::readNpy(dir + "/e.npy").toVector<double>();
    const std::size_t centre = std::size_t((32 * 64 + 32) * 3), off = std::size_t((24 * 64 + 40) * 3);
    for (int c = 0; c < 3; ++c) {
      const double want = 3.14159265358979323846 * L[c] * (scene.empty() ? 0.8 : albedo[c]);
      CHECK(a[centre + std::size_t(c)] == Approx(want).epsilon(1e-5));
      CHECK(a[off + std::size_t(c)] == Approx(want).epsilon(1e-5));
    }
  }
}

TEST_CASE("CLI render: bad input gives a clear error and writes nothing", "[cli][render][errors]") {
  const std::string dir = renderCliDir("errors");
  renderCliWriteSphere(dir + "/sphere.obj", 2, false);
  const std::string out = dir + "/o.png", err = dir + "/err.txt";
  const auto fails = [&](const std::string& args, const std::string& msg) {
    const int code = renderCliExit(args + " --out '" + out + "' --out-float '" + dir + "/o.npy' 2> '" + err + "'");
    const std::string text = morphage_test::readTestFile(err);
    INFO(args << " -> exit " << code << ": " << text);
    CHECK(code == 1);
    CHECK(text.find(msg) != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(out));
    CHECK_FALSE(std::filesystem::exists(dir + "/o.npy"));
  };
  const std::string mesh = "--mesh '" + dir + "/sphere.obj'";
  fails(mesh + " --texture '" + dir + "/missing.png'", "missing.png");
  fails(mesh + " --brdf cook-torrance", "unknown BRDF 'cook-torrance'");
  morphage_test::writeTestFile(dir + "/inside.json", R"({"camera": {"look_at": {"eye": [0.1, 0, 0], "target": [1, 0, 0]}}})");
  fails(mesh + " --scene '" + dir + "/inside.json'", "inside the mesh");
  morphage_test::writeTestFile(dir + "/nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n");
  fails("--mesh '" + dir + "/nan.obj'", "nan.obj");
  morphage_test::writeTestFile(dir + "/typo.json", R"({"lights": [{"type": "directional", "direction": [0, 0, 1], "intensty": 2}]})");
  fails(mesh + " --scene '" + dir + "/typo.json'", "intensty");
  morphage_test::writeTestFile(dir + "/brdf.json", R"({"material": {"brdf": "ward"}})");
  fails(mesh + " --scene '" + dir + "/brdf.json'", "unknown BRDF 'ward'");
  // A texture on a mesh without texture coordinates.
  morphage::Image<std::uint8_t> tex(8, 8, 3, 100);
  morphage::writePNG(dir + "/t.png", tex.view());
  fails(mesh + " --texture '" + dir + "/t.png'", "texture coordinates");
  // And it works once the input is fine.
  CHECK(renderCliExit("--quiet " + mesh + " --size 64x48 --out '" + out + "'") == 0);
  const auto png = morphage::readImage(out);
  CHECK(png.width() == 64);
  CHECK(png.height() == 48);
}

TEST_CASE("CLI render: the OBJ's own texture from a relative path; --png16 is the sRGB of the float image", "[cli][render]") {
  const std::string dir = renderCliDir("png16");
  // Run from the data folder's parent with a relative mesh path: the texture named in the MTL is
  // found beside the OBJ (not looked up twice relative to it).
  const std::string cd = "cd '" + std::string(MORPHAGE_TEST_DATA_DIR) + "' && ";
  REQUIRE(morphage_test::run(cd + "'" + morphage_test::cli() + "' render --mesh cyberware/paul.obj --size 120x100 --png16 --out '" +
                             dir + "/a.png' --out-float '" + dir + "/a.npy' --quiet") == 0);
  const morphage::ImageInfo info = morphage::readImageInfo(dir + "/a.png");
  CHECK(info.bitDepth == 16);
  const auto png = morphage::readImage16(dir + "/a.png");
  const std::vector<float> f = morphage::readNpy(dir + "/a.npy").toVector<float>();  // 100 x 120 x 3
  REQUIRE(png.width() == 120);
  REQUIRE(png.height() == 100);
  REQUIRE(f.size() == png.size());
  double worst = 0;
  for (std::size_t k = 0; k < png.size(); ++k) {
    const double c = std::min(1.0, std::max(0.0, double(f[k])));
    const double s = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
    worst = std::max(worst, std::abs(double(png.pixels()[k]) / 65535.0 - s));
  }
  CHECK(worst <= 0.51 / 65535.0);
}
