// `morphage camera project|rays`, `morphage uv` and `morphage geometry-map`, driven as a user
// does: outputs against OpenCV (cv2.projectPoints), against the library and against closed forms;
// bad input gives exit code 1, a message naming the file, and no output.
#include <morphage/capture/camera_model.hpp>
#include <morphage/capture/io/cameras_json.hpp>
#include <morphage/geometry/parameterization.hpp>
#include <morphage/io/image_io.hpp>
#include <morphage/io/mesh_io.hpp>
#include <morphage/io/npy.hpp>

#include <sys/wait.h>

#include <cmath>
#include <filesystem>

#include "support/test_support.hpp"

namespace {

int captureCliRun(const std::string& args, const std::string& errFile) {
  const int st = morphage_test::run(morphage_test::cli() + " " + args + " 2>'" + errFile + "'");
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string captureCliDir(const std::string& name) {
  const std::string d = morphage_test::tmpPath(name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

const char* captureCliCameras = R"({"cameras": [
  {"name": "cv", "width": 640, "height": 480, "model": "opencv", "fx": 800, "fy": 790, "cx": 321.5, "cy": 238.25,
   "dist": [-0.2, 0.05, 0.001, -0.002, 0.01], "R": [[0.8, 0.6, 0], [-0.6, 0.8, 0], [0, 0, 1]], "t": [0.1, -0.2, 4]},
  {"name": "ts", "width": 3504, "height": 2336, "model": "tsai", "rotation": [0.1, -0.2, 0.3],
   "translation": [5, -3, 900], "f": 25, "kappa1": 3e-4, "sx": 1.01, "dx": 0.0064, "dy": 0.0065,
   "Cx": 1750, "Cy": 1170, "recal": {"scale": 1.02, "angle": 0.01, "tx": 2, "ty": -1}}]})";

// Cap of the unit sphere (polar angle < 50 degrees) as a latitude-longitude grid, CCW outside.
morphage::TriangleMesh<double> captureCliCap() {
  morphage::TriangleMesh<double> m;
  const int rings = 10, seg = 32;
  m.vertices.resize(1 + rings * seg, 3);
  m.vertices.row(0) << 0, 0, 1;
  for (int r = 1; r <= rings; ++r)
    for (int s = 0; s < seg; ++s) {
      const double th = 0.87 * r / rings, ph = 2 * M_PI * s / seg + 0.1 * r;
      m.vertices.row(1 + (r - 1) * seg + s) << std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th);
    }
  std::vector<Eigen::Vector3i> f;
  for (int s = 0; s < seg; ++s) f.emplace_back(0, 1 + s, 1 + (s + 1) % seg);
  for (int r = 1; r < rings; ++r)
    for (int s = 0; s < seg; ++s) {
      const int a = 1 + (r - 1) * seg + s, b = 1 + (r - 1) * seg + (s + 1) % seg, c = 1 + r * seg + s,
                d = 1 + r * seg + (s + 1) % seg;
      f.emplace_back(a, c, d);
      f.emplace_back(a, d, b);
    }
  m.faces.resize(Eigen::Index(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.faces.row(Eigen::Index(i)) = f[i].transpose().cast<std::int32_t>();
  return m;
}

}  // namespace

TEST_CASE("camera project: OpenCV and Tsai cameras, NaN rows behind the camera", "[cli][capture]") {
  const std::string d = captureCliDir("cli_camera");
  morphage_test::writeTestFile(d + "/cams.json", captureCliCameras);
  const auto cams = morphage::readCamerasJson(d + "/cams.json");
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> X(5, 3);
  X << 0.3, 0.2, 0.5, -0.5, 0.1, 1, 0, 0, -10, 0.2, -0.4, 0, 1, 1, 2;  // row 2 is behind the OpenCV camera
  morphage::writeNpy(d + "/pts.npy", X.data(), {5, 3});
  const std::string err = d + "/err.txt";
  REQUIRE(captureCliRun("camera project --cameras '" + d + "/cams.json' --camera cv --points '" + d +
                            "/pts.npy' --out '" + d + "/uv.npy'",
                        err) == 0);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("1 of 5 points"));
  const auto uvFile = morphage::readNpy(d + "/uv.npy");  // readNpyMatrix refuses NaN, as consumers should
  REQUIRE(uvFile.shape == std::vector<std::size_t>{5, 2});
  const auto uvValues = uvFile.toVector<double>();
  const Eigen::Map<const Eigen::Matrix<double, 5, 2, Eigen::RowMajor>> uv(uvValues.data());
  CHECK(std::isnan(uv(2, 0)));
  CHECK(std::isnan(uv(2, 1)));
  for (int i : {0, 1, 3, 4}) CHECK((uv.row(i).transpose() - cams[0].project(X.row(i).transpose())).norm() == 0);
  // Against OpenCV directly.
  if (morphage_test::havePeer("python:cv2")) {
    morphage_test::writeTestFile(d + "/cv.py", R"(import sys, json, numpy as np, cv2
c = json.load(open(sys.argv[1]))["cameras"][0]
X = np.load(sys.argv[2]); uv = np.load(sys.argv[3])
K = np.array([[c["fx"], 0, c["cx"]], [0, c["fy"], c["cy"]], [0, 0, 1.0]])
rv, _ = cv2.Rodrigues(np.array(c["R"], dtype=float))
ref, _ = cv2.projectPoints(X.reshape(-1, 1, 3), rv, np.array(c["t"], dtype=float), K, np.array(c["dist"], dtype=float))
ok = [0, 1, 3, 4]
err = np.abs(ref.reshape(-1, 2)[ok] - uv[ok]).max()
print("max difference", err)
sys.exit(0 if err < 1e-6 else 1)
)");
    CHECK(morphage_test::run(morphage_test::python() + " '" + d + "/cv.py' '" + d + "/cams.json' '" + d + "/pts.npy' '" +
                             d + "/uv.npy' >/dev/null") == 0);
  }
  // Tsai camera: points around the scanner origin.
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Y(3, 3);
  Y << 0, 0, 0, 50, -20, 10, -80, 60, -30;
  morphage::writeNpy(d + "/pts2.npy", Y.data(), {3, 3});
  REQUIRE(captureCliRun("camera project --cameras '" + d + "/cams.json' --camera ts --points '" + d +
                            "/pts2.npy' --out '" + d + "/uv2.npy'",
                        err) == 0);
  const auto uv2 = morphage::readNpyMatrix<double>(d + "/uv2.npy");
  for (int i = 0; i < 3; ++i) CHECK((uv2.row(i).transpose() - cams[1].project(Y.row(i).transpose())).norm() == 0);
  // Several cameras and no --camera: exit 1, names listed, nothing written.
  CHECK(captureCliRun("camera project --cameras '" + d + "/cams.json' --points '" + d + "/pts.npy' --out '" + d +
                          "/none.npy'",
                      err) == 1);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("choose one with --camera") && Catch::Contains("'cv', 'ts'"));
  CHECK(!morphage_test::fileExists(d + "/none.npy"));
  // Wrong shape and NaN input.
  morphage::writeNpy(d + "/bad.npy", X.data(), {3, 5});
  CHECK(captureCliRun("camera project --cameras '" + d + "/cams.json' --camera cv --points '" + d + "/bad.npy' --out '" +
                          d + "/none.npy'",
                      err) == 1);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("bad.npy") && Catch::Contains("N x 3"));
  X(1, 1) = std::nan("");
  morphage::writeNpy(d + "/nan.npy", X.data(), {5, 3});
  CHECK(captureCliRun("camera project --cameras '" + d + "/cams.json' --camera cv --points '" + d + "/nan.npy' --out '" +
                          d + "/none.npy'",
                      err) == 1);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("nan.npy") && Catch::Contains("non-finite"));
  CHECK(!morphage_test::fileExists(d + "/none.npy"));
  CHECK(captureCliRun("camera project --cameras '" + d + "/cams.json' --camera zz --points '" + d + "/pts.npy' --out '" +
                          d + "/none.npy'",
                      err) == 1);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("no camera named 'zz'"));
}

TEST_CASE("camera rays invert camera project", "[cli][capture]") {
  const std::string d = captureCliDir("cli_rays");
  morphage_test::writeTestFile(d + "/cams.json", captureCliCameras);
  const auto cams = morphage::readCamerasJson(d + "/cams.json");
  for (const auto& cam : cams) {
    Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> P(4, 2);
    P << 0, 0, cam.width() - 1, cam.height() - 1, 0.5 * cam.width(), 0.3 * cam.height(), 17.25, cam.height() - 3.5;
    morphage::writeNpy(d + "/px.npy", P.data(), {4, 2});
    const std::string err = d + "/err.txt";
    REQUIRE(captureCliRun("camera rays --cameras '" + d + "/cams.json' --camera " + cam.name() + " --pixels '" + d +
                              "/px.npy' --out '" + d + "/rays.npy'",
                          err) == 0);
    const auto R = morphage::readNpyMatrix<double>(d + "/rays.npy");
    REQUIRE(R.rows() == 4);
    REQUIRE(R.cols() == 6);
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d o = R.row(i).head<3>().transpose(), dir = R.row(i).tail<3>().transpose();
      CHECK(std::abs(dir.norm() - 1) < 1e-12);
      const Eigen::Vector2d back = cam.project(o + 5.0 * dir);
      CHECK((back - P.row(i).transpose()).norm() < 1e-9 * (1 + P.row(i).norm()));
    }
  }
}

TEST_CASE("uv writes a conformal layout; rejects meshes that are not disk-like", "[cli][capture]") {
  const std::string d = captureCliDir("cli_uv");
  morphage::writeMesh(d + "/cap.obj", captureCliCap());
  const std::string err = d + "/err.txt";
  REQUIRE(captureCliRun("uv --mesh '" + d + "/cap.obj' --out '" + d + "/cap_uv.obj' --picture '" + d +
                            "/cap_uv.png' --picture-size 128",
                        err) == 0);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("0 flipped, 0 overlapping"));
  const auto m = morphage::readMesh<double>(d + "/cap_uv.obj");
  REQUIRE(m.hasPerVertexUVs());
  CHECK(m.uvs.minCoeff() >= 0);
  CHECK(m.uvs.maxCoeff() <= 1);
  std::size_t flipped = 0;
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f) {
    const Eigen::Vector2d a = m.uvs.row(m.faces(f, 0)).transpose(), b = m.uvs.row(m.faces(f, 1)).transpose(),
                          c = m.uvs.row(m.faces(f, 2)).transpose();
    flipped += ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x()) > 0 ? 0 : 1;
  }
  CHECK(flipped == 0);
  const auto info = morphage::readImageInfo(d + "/cap_uv.png");
  CHECK(info.width == 128);
  // A closed mesh: exit 1, the file and the reason named, nothing written.
  morphage::TriangleMesh<double> oct;
  oct.vertices.resize(6, 3);
  oct.vertices << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  oct.faces.resize(8, 3);
  oct.faces << 0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5;
  morphage::writeMesh(d + "/oct.obj", oct);
  CHECK(captureCliRun("uv --mesh '" + d + "/oct.obj' --out '" + d + "/oct_uv.obj' --picture '" + d + "/oct.png'", err) == 1);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("oct.obj") && Catch::Contains("closed"));
  CHECK(!morphage_test::fileExists(d + "/oct_uv.obj"));
  CHECK(!morphage_test::fileExists(d + "/oct.png"));
}

TEST_CASE("uv on a real head that LSCM folds: the one-to-one mean-value layout, and --method", "[cli][capture]") {
  const std::string d = captureCliDir("cli_uv_josie");
  const std::string josie = morphage_test::dataPath("cyberware/josie.obj"), err = d + "/err.txt";
  REQUIRE(captureCliRun("uv --mesh '" + josie + "' --out '" + d + "/auto.obj'", err) == 0);
  const std::string text = morphage_test::readTestFile(err);
  CHECK_THAT(text, Catch::Contains("mean-value embedding") && Catch::Contains("0 flipped, 0 overlapping") &&
                       Catch::Contains("LSCM folded"));
  const auto m = morphage::readMesh<double>(d + "/auto.obj");
  REQUIRE(m.hasPerVertexUVs());
  CHECK(morphage::uvDistortion(m.vertices, m.faces, m.uvs).flipped == 0);
  CHECK(morphage::countUVOverlaps(m.faces, m.uvs) == 0);
  // --method lscm keeps the folded layout and says so.
  REQUIRE(captureCliRun("uv --mesh '" + josie + "' --out '" + d + "/lscm.obj' --method lscm", err) == 0);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("least-squares conformal map") &&
                                                   Catch::Contains("not one-to-one"));
  // --method mean-value on a mesh LSCM maps cleanly.
  REQUIRE(captureCliRun("uv --mesh '" + morphage_test::dataPath("cyberware/paul.obj") + "' --out '" + d +
                            "/paul.obj' --method mean-value",
                        err) == 0);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("mean-value embedding") &&
                                                   Catch::Contains("0 flipped, 0 overlapping"));
  CHECK(captureCliRun("uv --mesh '" + josie + "' --out '" + d + "/bad.obj' --method tutte", err) == 2);  // a bad option value
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("--method") && Catch::Contains("tutte"));
  CHECK(!morphage_test::fileExists(d + "/bad.obj"));
}

TEST_CASE("geometry-map writes positions, normals and mask as a unit", "[cli][capture]") {
  const std::string d = captureCliDir("cli_geometry_map");
  // A plane z = 0.5 x - 0.25 y with UV = (x, y) on [0, 1]^2.
  morphage::TriangleMesh<double> m;
  const int n = 6;
  m.vertices.resize((n + 1) * (n + 1), 3);
  m.uvs.resize((n + 1) * (n + 1), 2);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = double(i) / n, y = double(j) / n;
      m.vertices.row(j * (n + 1) + i) << x, y, 0.5 * x - 0.25 * y;
      m.uvs.row(j * (n + 1) + i) << x, y;
    }
  m.faces.resize(2 * n * n, 3);
  for (int j = 0, r = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      m.faces.row(r++) << a, a + 1, a + n + 2;
      m.faces.row(r++) << a, a + n + 2, a + n + 1;
    }
  morphage::writeMesh(d + "/plane.obj", m);
  const std::string err = d + "/err.txt";
  REQUIRE(captureCliRun("geometry-map --mesh '" + d + "/plane.obj' --size 24x16 --out-dir '" + d + "/gm' --fd-normals", err) ==
          0);
  const auto P = morphage::readNpy(d + "/gm/positions.npy");
  REQUIRE(P.shape == std::vector<std::size_t>{16, 24, 3});
  CHECK(P.type == morphage::NpyType::Float32);
  const auto p = P.toVector<double>();
  double worst = 0;
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 24; ++x) {
      const double u = (x + 0.5) / 24, v = 1 - (y + 0.5) / 16;  // row 0 at v = 1
      const std::size_t k = (std::size_t(y) * 24 + std::size_t(x)) * 3;
      worst = std::max({worst, std::abs(p[k] - u), std::abs(p[k + 1] - v), std::abs(p[k + 2] - (0.5 * u - 0.25 * v))});
    }
  CHECK(worst < 1e-6);
  const auto N = morphage::readNpy(d + "/gm/normals.npy").toVector<double>();
  const auto NF = morphage::readNpy(d + "/gm/normals_fd.npy").toVector<double>();
  const Eigen::Vector3d nTrue = Eigen::Vector3d(-0.5, 0.25, 1).normalized();
  CHECK(std::abs(N[3 * 40 + 2] - nTrue.z()) < 1e-6);
  CHECK(std::abs(NF[3 * 40 + 0] - nTrue.x()) < 1e-5);
  const auto mask = morphage::readImage(d + "/gm/mask.png");
  CHECK(mask.width() == 24);
  CHECK(mask.height() == 16);
  CHECK(mask.channels() == 1);
  CHECK(*std::min_element(mask.pixels().begin(), mask.pixels().end()) == 255);
  const auto ids = morphage::readNpy(d + "/gm/triangle_ids.npy");
  CHECK(ids.type == morphage::NpyType::Int32);
  // No UVs: exit 1 naming the file, no folder.
  morphage::TriangleMesh<double> bare = m;
  bare.uvs.resize(0, 2);
  morphage::writeMesh(d + "/bare.obj", bare);
  CHECK(captureCliRun("geometry-map --mesh '" + d + "/bare.obj' --size 16 --out-dir '" + d + "/gm2'", err) == 1);
  CHECK_THAT(morphage_test::readTestFile(err), Catch::Contains("bare.obj") && Catch::Contains("no texture coordinates"));
  CHECK(!std::filesystem::exists(d + "/gm2"));
  CHECK(captureCliRun("geometry-map --mesh '" + d + "/plane.obj' --size 0 --out-dir '" + d + "/gm3'", err) != 0);
  CHECK(!std::filesystem::exists(d + "/gm3"));
}
