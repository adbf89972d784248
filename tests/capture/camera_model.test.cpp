// CameraModel (thesis Appendix A; OpenCV pinhole + Brown-Conrady): projection against OpenCV's
// cv2.projectPoints and against an independent numpy evaluation of eq. A.4 (with its literal
// rotation matrices A.6-A.14 and the cubic of d^-1 solved by np.roots), rays against projection.
#include <catch2/catch.hpp>

#include <morphage/capture/camera_model.hpp>
#include <morphage/capture/io/cameras_json.hpp>
#include <morphage/core/random.hpp>
#include <morphage/io/npy.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "support/test_support.hpp"

using morphage::CameraModel;
using morphage::OpenCVCameraParameters;
using morphage::TsaiCameraParameters;

namespace {

Eigen::Matrix3d cameraTestRotation(morphage::Random& rng, double maxAngle) {
  const Eigen::Vector3d axis = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
  return Eigen::AngleAxisd(rng.uniform(-maxAngle, maxAngle), axis).toRotationMatrix();
}

CameraModel cameraTestOpenCV(morphage::Random& rng, int k) {
  OpenCVCameraParameters p;
  p.fx = rng.uniform(600, 1600);
  p.fy = p.fx * rng.uniform(0.97, 1.03);
  p.cx = rng.uniform(300, 340);
  p.cy = rng.uniform(220, 260);
  const double s = k == 0 ? 0.0 : 1.0;  // camera 0 without distortion
  p.dist = {{s * rng.uniform(-0.3, 0.3), s * rng.uniform(-0.1, 0.1), s * rng.uniform(-0.005, 0.005),
             s * rng.uniform(-0.005, 0.005), s * rng.uniform(-0.02, 0.02)}};
  p.R = cameraTestRotation(rng, 3.0);
  p.t = Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
  return CameraModel::opencv("cv" + std::to_string(k), 640, 480, p);
}

CameraModel cameraTestTsai(morphage::Random& rng, int k) {
  TsaiCameraParameters p;
  p.additionalRotation = Eigen::Vector3d(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2));
  p.additionalTranslation = Eigen::Vector3d(rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-50, 50));
  p.rotation = Eigen::Vector3d(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-3, 3));
  p.translation = Eigen::Vector3d(rng.uniform(-30, 30), rng.uniform(-30, 30), rng.uniform(800, 1200));
  p.f = rng.uniform(20, 30);
  p.kappa1 = (k % 2 ? 1 : -1) * rng.uniform(1e-4, 6e-4);
  p.sx = rng.uniform(0.98, 1.02);
  p.dx = 0.0064;
  p.dy = 0.0064 * rng.uniform(0.99, 1.01);
  p.Cx = rng.uniform(1700, 1800);
  p.Cy = rng.uniform(1100, 1200);
  p.recal = {rng.uniform(0.9, 1.1), rng.uniform(-0.05, 0.05), rng.uniform(-20, 20), rng.uniform(-20, 20)};
  return CameraModel::tsai("tsai" + std::to_string(k), 3504, 2336, p);
}

// World points in front of `c`, normalised image radius up to `spread`.
Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> cameraTestPoints(const CameraModel& c, morphage::Random& rng,
                                                                            int n, double spread, double zmin,
                                                                            double zmax) {
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> X(n, 3);
  for (int i = 0; i < n; ++i) {
    const double z = rng.uniform(zmin, zmax);
    const Eigen::Vector3d xc(rng.uniform(-spread, spread) * z, rng.uniform(-spread, spread) * z, z);
    X.row(i) = (c.rotation().transpose() * (xc - c.translation())).transpose();
  }
  return X;
}

const char* cameraTestPeerScript = R"PY(
import sys, json
import numpy as np
import cv2
cams = json.load(open(sys.argv[1]))["cameras"]
X = np.load(sys.argv[2])
def rotx(a): return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
def roty(a): return np.array([[np.cos(a), 0, -np.sin(a)], [0, 1, 0], [np.sin(a), 0, np.cos(a)]])  # A.9 as printed
def rotz(a): return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
out = []
for k, c in enumerate(cams):
    P = X[k]
    if c["model"] == "opencv":
        K = np.array([[c["fx"], 0, c["cx"]], [0, c["fy"], c["cy"]], [0, 0, 1]], dtype=np.float64)
        rvec, _ = cv2.Rodrigues(np.array(c["R"], dtype=np.float64))
        uv, _ = cv2.projectPoints(P.reshape(-1, 1, 3), rvec, np.array(c["t"], dtype=np.float64), K,
                                  np.array(c["dist"], dtype=np.float64))
        out.append(uv.reshape(-1, 2))
    else:
        rx, ry, rz = c["additional_rotation"]; ta = np.array(c["additional_translation"])
        Rx, Ry, Rz = c["rotation"]; Tx, Ty, Tz = c["translation"]
        Ra = rotx(rx) @ roty(-ry) @ rotz(rz)                                   # A.6
        Rw = np.diag([1.0, 1.0, -1.0]) @ rotz(Rz) @ roty(-Ry) @ rotx(Rx)       # A.13
        tw = np.array([Tx, Ty, -Tz])                                           # A.14
        f, k1 = c["f"], c["kappa1"]
        S = np.diag([c["sx"] / c["dx"], 1.0 / c["dy"]]); cc = np.array([c["Cx"], c["Cy"]])
        rc = c["recal"]; a = rc["angle"]
        Rt = rc["scale"] * np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]); tt = np.array([rc["tx"], rc["ty"]])
        uvs = []
        for x in P:
            y = Rw @ (np.linalg.inv(Ra) @ (x - ta)) + tw
            p = np.array([-f * y[0] / y[2], -f * y[1] / y[2]])                # A.17
            ru = np.linalg.norm(p)
            roots = np.roots([k1, 0.0, 1.0, -ru])                              # d(r) = r (1 + k1 r^2) = ru
            real = sorted(r.real for r in roots if abs(r.imag) < 1e-9 * max(1.0, abs(r)) and r.real > 0)
            rd = real[0]
            # polish the root (np.roots is an eigenvalue method, accurate to ~1e-12 relative)
            for _ in range(3): rd = rd - (k1 * rd**3 + rd - ru) / (3 * k1 * rd**2 + 1)
            pd = p * (rd / ru)
            uvs.append(Rt @ (S @ pd + cc) + tt)
        out.append(np.array(uvs))
np.save(sys.argv[3], np.stack(out))
)PY";

}  // namespace

TEST_CASE("CameraModel projects as cv2.projectPoints and as the Appendix A formulas (numpy)", "[capture][camera]") {
  // cv2 is required, not optional: the peer script fails (and so this case) without it.
  INFO("OpenCV for python is required: scripts/install-deps.sh installs python3-opencv");
  morphage::Random rng(20261216);
  std::vector<CameraModel> cams;
  for (int k = 0; k < 4; ++k) cams.push_back(cameraTestOpenCV(rng, k));
  for (int k = 0; k < 4; ++k) cams.push_back(cameraTestTsai(rng, k));
  const int n = 200;
  std::vector<double> all;
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>> ours;
  for (const auto& c : cams) {
    const bool cv = c.kind() == morphage::CameraModelKind::OpenCV;
    const auto X = cv ? cameraTestPoints(c, rng, n, 0.5, 0.5, 5.0) : cameraTestPoints(c, rng, n, 0.35, 500, 1500);
    for (Eigen::Index i = 0; i < X.size(); ++i) all.push_back(X.data()[i]);
    std::size_t bad = 99;
    ours.push_back(c.projectPoints(X, &bad));
    REQUIRE(bad == 0);
  }
  const std::string dir = morphage_test::tmpPath("camera_model_peer");
  morphage_test::run("mkdir -p '" + dir + "'");
  morphage::writeCamerasJson(dir + "/cams.json", cams);
  morphage::writeNpy(dir + "/points.npy", all.data(), {cams.size(), std::size_t(n), 3});
  morphage_test::writeTestFile(dir + "/peer.py", cameraTestPeerScript);
  REQUIRE(morphage_test::run("\"" + morphage_test::python() + "\" '" + dir + "/peer.py' '" + dir + "/cams.json' '" + dir +
                             "/points.npy' '" + dir + "/uv.npy'") == 0);
  const morphage::NpyArray peer = morphage::readNpy(dir + "/uv.npy");
  REQUIRE(peer.shape == std::vector<std::size_t>{cams.size(), std::size_t(n), 2});
  const std::vector<double> ref = peer.toVector<double>();
  for (std::size_t k = 0; k < cams.size(); ++k) {
    double worst = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < 2; ++j)
        worst = std::max(worst, std::abs(ours[k](i, j) - ref[(k * std::size_t(n) + std::size_t(i)) * 2 + std::size_t(j)]));
    INFO(cams[k].name() << ": worst difference " << worst << " px");
    CHECK(worst < 1e-6);
  }
}

TEST_CASE("CameraModel rays invert projection", "[capture][camera]") {
  morphage::Random rng(77);
  std::vector<CameraModel> cams;
  for (int k = 0; k < 3; ++k) cams.push_back(cameraTestOpenCV(rng, k + 1));
  for (int k = 0; k < 3; ++k) cams.push_back(cameraTestTsai(rng, k));
  for (const auto& c : cams) {
    INFO(c.name());
    double worstPix = 0, worstDir = 0;
    for (int i = 0; i < 500; ++i) {
      const Eigen::Vector2d uv(rng.uniform(-0.5, c.width() - 0.5), rng.uniform(-0.5, c.height() - 0.5));
      const morphage::CameraRay r = c.ray(uv);
      REQUIRE(r.converged);
      CHECK(std::abs(r.direction.norm() - 1) < 1e-12);
      CHECK((r.origin - c.center()).norm() < 1e-9 * (1 + c.center().norm()));
      for (double s : {0.5, 3.0, 1000.0}) {
        const Eigen::Vector3d P = r.origin + s * r.direction;
        REQUIRE(c.isInFront(P));
        const Eigen::Vector2d back = c.project(P);
        worstPix = std::max(worstPix, (back - uv).norm() / uv.norm());
      }
    }
    const auto X = c.kind() == morphage::CameraModelKind::OpenCV ? cameraTestPoints(c, rng, 500, 0.3, 0.5, 5)
                                                                 : cameraTestPoints(c, rng, 500, 0.3, 500, 1500);
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      const Eigen::Vector3d P = X.row(i).transpose();
      const morphage::CameraRay r = c.ray(c.project(P));
      worstDir = std::max(worstDir, (r.direction - (P - r.origin).normalized()).norm());
    }
    INFO("relative reprojection " << worstPix << ", direction " << worstDir);
    CHECK(worstPix < 1e-9);
    CHECK(worstDir < 1e-9);
  }
}

TEST_CASE("CameraModel batch rays match single rays; float input", "[capture][camera]") {
  morphage::Random rng(5);
  const CameraModel c = cameraTestOpenCV(rng, 2);
  const auto Xd = cameraTestPoints(c, rng, 20, 0.4, 1, 3);
  const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor> Xf = Xd.cast<float>();
  const auto uvf = c.projectPoints(Xf);
  const auto uvd = c.projectPoints(Xf.cast<double>());
  CHECK((uvf - uvd).cwiseAbs().maxCoeff() == 0);
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv(50, 2);
  for (int i = 0; i < 50; ++i) uv.row(i) << rng.uniform(0, 639), rng.uniform(0, 479);
  std::size_t bad = 7;
  const auto R = c.rays(uv, &bad);
  CHECK(bad == 0);
  for (int i = 0; i < 50; ++i) {
    const morphage::CameraRay r = c.ray(uv.row(i).transpose());
    CHECK((R.row(i).head<3>().transpose() - r.origin).norm() == 0);
    CHECK((R.row(i).tail<3>().transpose() - r.direction).norm() == 0);
  }
}

TEST_CASE("CameraModel: the Tsai rotation convention is R_z(Rz) R_y(Ry) R_x(Rx)", "[capture][camera]") {
  // Without distortion and recal a Tsai camera is a pinhole with fx = f sx / dx, fy = f / dy.
  TsaiCameraParameters t;
  t.rotation = Eigen::Vector3d(0.3, -0.2, 1.1);
  t.translation = Eigen::Vector3d(5, -3, 900);
  t.f = 25;
  t.sx = 1.01;
  t.dx = 0.0064;
  t.dy = 0.0065;
  t.Cx = 1750;
  t.Cy = 1170;
  const CameraModel ts = CameraModel::tsai("t", 3504, 2336, t);
  OpenCVCameraParameters o;
  o.fx = t.f * t.sx / t.dx;
  o.fy = t.f / t.dy;
  o.cx = t.Cx;
  o.cy = t.Cy;
  o.R = (Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
  o.t = t.translation;
  const CameraModel cv = CameraModel::opencv("o", 3504, 2336, o);
  morphage::Random rng(3);
  const auto X = cameraTestPoints(cv, rng, 100, 0.3, 600, 1200);
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    const Eigen::Vector3d P = X.row(i).transpose();
    CHECK((ts.project(P) - cv.project(P)).norm() < 1e-8);
  }
}

TEST_CASE("CameraModel: points behind, unreachable radii and non-converging undistortion", "[capture][camera]") {
  OpenCVCameraParameters o;
  o.fx = o.fy = 500;
  o.cx = 320;
  o.cy = 240;
  const CameraModel plain = CameraModel::opencv("plain", 640, 480, o);
  CHECK_FALSE(plain.isInFront(Eigen::Vector3d(0, 0, -1)));
  CHECK_FALSE(plain.isInFront(Eigen::Vector3d(1, 0, 0)));
  CHECK(plain.isInFront(Eigen::Vector3d(0, 0, 1e-9)));
  CHECK(std::isnan(plain.project(Eigen::Vector3d(0, 0, -1)).x()));
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> X;
  X << 0, 0, 1, 0, 0, -2, 0.1, 0, 3;
  std::size_t behind = 0;
  const auto uv = plain.projectPoints(X, &behind);
  CHECK(behind == 1);
  CHECK(std::isnan(uv(1, 0)));
  CHECK(uv(0, 0) == Approx(320));
  CHECK(uv(2, 0) == Approx(320 + 500 * 0.1 / 3));
  // Barrel distortion k1 = -0.5: the distorted radius never exceeds 0.544 (at r = 0.816).
  o.dist = {{-0.5, 0, 0, 0, 0}};
  const CameraModel barrel = CameraModel::opencv("barrel", 640, 480, o);
  const morphage::CameraRay inside = barrel.tryRay(Eigen::Vector2d(320 + 500 * 0.5, 240));
  CHECK(inside.converged);
  const morphage::CameraRay outside = barrel.tryRay(Eigen::Vector2d(320 + 500 * 0.7, 240));
  CHECK_FALSE(outside.converged);
  CHECK_THROWS_AS(barrel.ray(Eigen::Vector2d(320 + 500 * 0.7, 240)), morphage::NumericalError);
  CHECK_FALSE(barrel.tryRay(Eigen::Vector2d(std::nan(""), 0)).converged);
  std::size_t notConv = 0;
  Eigen::Matrix<double, 2, 2, Eigen::RowMajor> px;
  px << 320, 240, 320 + 500 * 0.7, 240;
  const auto R = barrel.rays(px, &notConv);
  CHECK(notConv == 1);
  CHECK(std::isnan(R(1, 3)));
  // Tsai with kappa1 < 0: undistorted radii beyond 2 / (3 sqrt(3 |k|)) have no pre-image.
  TsaiCameraParameters t;
  t.f = 1;
  t.kappa1 = -0.5;
  const CameraModel tn = CameraModel::tsai("tn", 100, 100, t);
  CHECK(std::isfinite(tn.project(Eigen::Vector3d(0.5, 0, 1)).x()));
  CHECK(std::isnan(tn.project(Eigen::Vector3d(0.6, 0, 1)).x()));
  // d(d^-1(x)) = x right below the limit.
  const double lim = 2.0 / (3.0 * std::sqrt(3.0 * 0.5));
  const Eigen::Vector2d u = tn.project(Eigen::Vector3d(lim * 0.999, 0, 1));
  CHECK(u.x() * (1 - 0.5 * u.x() * u.x()) == Approx(lim * 0.999).epsilon(1e-12));
}

TEST_CASE("CameraModel rejects bad parameters", "[capture][camera]") {
  STATIC_REQUIRE(morphage::is_camera_model_v<CameraModel>);
  STATIC_REQUIRE(!morphage::is_camera_model_v<OpenCVCameraParameters>);
  OpenCVCameraParameters o;
  CHECK_NOTHROW(CameraModel::opencv("ok", 10, 10, o));
  o.fx = -1;
  CHECK_THROWS_WITH(CameraModel::opencv("neg", 10, 10, o), Catch::Contains("camera 'neg'") && Catch::Contains("fx"));
  o.fx = 1;
  o.R(0, 0) = 2;
  CHECK_THROWS_WITH(CameraModel::opencv("rot", 10, 10, o), Catch::Contains("rotation"));
  o.R.setIdentity();
  o.R(2, 2) = -1;  // a reflection
  CHECK_THROWS_AS(CameraModel::opencv("refl", 10, 10, o), morphage::InvalidArgument);
  o.R.setIdentity();
  o.dist[1] = std::nan("");
  CHECK_THROWS_WITH(CameraModel::opencv("nan", 10, 10, o), Catch::Contains("dist"));
  o.dist[1] = 0;
  CHECK_THROWS_WITH(CameraModel::opencv("size", 0, 10, o), Catch::Contains("width and height"));
  TsaiCameraParameters t;
  t.dx = 0;
  CHECK_THROWS_WITH(CameraModel::tsai("dx", 10, 10, t), Catch::Contains("dx and dy"));
  t.dx = 1;
  t.recal.scale = 0;
  CHECK_THROWS_WITH(CameraModel::tsai("rc", 10, 10, t), Catch::Contains("recal"));
  t.recal.scale = 1;
  t.f = 0;
  CHECK_THROWS_AS(CameraModel::tsai("f", 10, 10, t), morphage::InvalidArgument);
  const CameraModel c = CameraModel::opencv("ok", 10, 10, OpenCVCameraParameters{});
  CHECK_THROWS_AS(c.tsaiParameters(), morphage::InvalidArgument);
}
