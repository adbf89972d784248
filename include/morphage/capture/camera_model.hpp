/// \file camera_model.hpp
/// Calibrated cameras of a capture rig (thesis Appendix A): the scanner's Tsai camera with one
/// radial distortion coefficient, and the pinhole + Brown-Conrady camera of OpenCV calibrations.
///
/// **Pixel convention (both models, every command):** OpenCV's. Pixel (x, y) has its centre at
/// (x, y): the centre of the top-left pixel is (0, 0), x runs right, y runs down; the image covers
/// [-0.5, width - 0.5] x [-0.5, height - 0.5]. The Tsai image coordinate u of eq. A.4 is taken
/// as such a pixel coordinate unchanged (Tsai's Cx, Cy are pixel indices of the same frame).
///
/// **Camera frame** (both models): x right, y down, z forward; a point is in front of the camera
/// when its camera z is > 0. `toCamera(x) = rotation() * x + translation()`.
///
/// **OpenCV model** (cv::projectPoints with 5 coefficients [k1, k2, p1, p2, k3]):
///   X_c = R X + t, x' = X_c.x / X_c.z, y' = X_c.y / X_c.z, r^2 = x'^2 + y'^2,
///   x'' = x' (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x' y' + p2 (r^2 + 2 x'^2),
///   y'' = y' (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y'^2) + 2 p2 x' y',
///   u = fx x'' + cx, v = fy y'' + cy.
/// `ray` inverts the distortion by damped Newton iteration (2 x 2 Jacobian) with a convergence
/// check: the residual must fall below `solveTolerance` (relative) within `maxSolveIterations`,
/// and the Jacobian there must have a positive determinant (the root lies on the branch of the
/// distortion map that contains the optical axis).
///
/// **Tsai model** (thesis eq. A.4-A.23), u = Psi(x) = Rt (S d^-1(p(Rw (Ra^-1 (x - ta)) + tw)) + c) + tt:
///   - rotation matrices exactly as printed in the thesis: rotx(a) = [[1,0,0],[0,c,-s],[0,s,c]],
///     rotz(a) = [[c,-s,0],[s,c,0],[0,0,1]], and roty(a) = [[c,0,-s],[0,1,0],[s,0,c]] (A.9, the
///     transpose of the usual right-handed rotation about y);
///   - additional world transform (AdditionalTransformation: rx ry rz, tx ty tz):
///     Ra = rotx(rx) roty(-ry) rotz(rz) (A.6), applied as Ra^-1 (x - ta) with
///     Ra^-1 = rotz(-rz) roty(ry) rotx(-rx) (A.7). In usual right-handed rotations R_x, R_y, R_z
///     this is Ra = R_x(rx) R_y(ry) R_z(rz);
///   - world transform (calibratedParam: Rx Ry Rz, Tx Ty Tz): Rw = diag(1, 1, -1) rotz(Rz)
///     roty(-Ry) rotx(Rx) (A.13), tw = (Tx, Ty, -Tz) (A.14). The rotation part is
///     R_z(Rz) R_y(Ry) R_x(Rx) in usual rotations (Tsai's own convention: x first, then y, then z),
///     the z flip only turns the camera frame into OpenGL's (looking down -z);
///   - perspective division p(x, y, z) = (-f x / z, -f y / z) (A.17), with the flipped z; so
///     in the camera frame above (before the flip) p = f (X_c.x / X_c.z, X_c.y / X_c.z);
///   - radial distortion d(x, y) = (1 + kappa1 (x^2 + y^2)) (x, y) (A.18) maps distorted to
///     undistorted sensor coordinates; projection needs its inverse d^-1 (A.19), computed by
///     safeguarded Newton iteration on the radius (Newton steps kept inside a bracket of the
///     monotone branch, bisection when a step leaves it). When kappa1 < 0 and the undistorted
///     radius exceeds the largest value d reaches, there is no pre-image: `project` gives NaN;
///   - pixel transform (cameraParameters: sx dx dy Cx Cy): S = diag(sx / dx, 1 / dy), c = (Cx, Cy)
///     (A.20-A.21);
///   - additional pixel similarity (textureRecal: scale angle tx ty):
///     Rt = scale [[cos a, -sin a], [sin a, cos a]], tt = (tx, ty) (A.22-A.23).
///   `ray` needs only the forward d, so it is closed form for this model.
///
/// **Concept used by renderers and texture code** (any camera type with these members works;
/// `is_camera_model_v<C>` checks them):
/// `int width() const`, `int height() const`, `const std::string& name() const`,
/// `Eigen::Vector2d project(const Eigen::Vector3d&) const` (NaN when not projectable),
/// `bool isInFront(const Eigen::Vector3d&) const`, `double depth(const Eigen::Vector3d&) const`
/// (camera z), `Eigen::Vector3d center() const`, `CameraRay ray(const Eigen::Vector2d&) const`.
/// Distortion makes projection non-linear: a rasterizer that projects vertices and interpolates
/// linearly in the image is exact only without distortion.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"

namespace morphage {

/// Which projection a CameraModel uses.
enum class CameraModelKind {
  OpenCV,  ///< pinhole + Brown-Conrady distortion (fx fy cx cy, k1 k2 p1 p2 k3, R, t)
  Tsai     ///< the scanner camera of thesis Appendix A (kappa1, sx dx dy Cx Cy, recal)
};

/// Parameters of the OpenCV pinhole + Brown-Conrady camera.
struct OpenCVCameraParameters {
  double fx = 1, fy = 1;  ///< focal lengths in pixels
  double cx = 0, cy = 0;  ///< principal point in pixels (OpenCV convention)
  std::array<double, 5> dist{{0, 0, 0, 0, 0}};           ///< k1, k2, p1, p2, k3
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();      ///< world to camera rotation
  Eigen::Vector3d t = Eigen::Vector3d::Zero();          ///< world to camera translation (X_c = R X + t)
};

/// Parameters of the Tsai camera as named in the scanner's calibration files (angles in radians).
struct TsaiCameraParameters {
  Eigen::Vector3d additionalRotation = Eigen::Vector3d::Zero();     ///< rx, ry, rz (AdditionalTransformation)
  Eigen::Vector3d additionalTranslation = Eigen::Vector3d::Zero();  ///< tx, ty, tz (AdditionalTransformation)
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();               ///< Rx, Ry, Rz (calibratedParam)
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();            ///< Tx, Ty, Tz (calibratedParam)
  double f = 1;       ///< effective focal length (sensor units, e.g. mm)
  double kappa1 = 0;  ///< radial distortion (1 / sensor unit^2)
  double sx = 1;      ///< horizontal scale factor
  double dx = 1;      ///< sensor element size in x (sensor units per pixel)
  double dy = 1;      ///< sensor element size in y (sensor units per pixel)
  double Cx = 0, Cy = 0;  ///< image centre in pixels
  /// The additional pixel similarity (textureRecal): u = scale Rot(angle) q + (tx, ty).
  struct Recal {
    double scale = 1, angle = 0, tx = 0, ty = 0;
  } recal;
};

/// A ray from a pixel: origin (the camera centre) and unit direction in world coordinates.
struct CameraRay {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
  bool converged = true;  ///< the undistortion converged (always true for the Tsai model)
  int iterations = 0;     ///< Newton iterations of the undistortion
  double residual = 0;    ///< final residual of the undistortion, in normalised image units
};

namespace detail {

inline Eigen::Matrix3d tsaiRotX(double a) {
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return m;
}
/// roty as printed in the thesis (A.9): the transpose of the usual rotation about y.
inline Eigen::Matrix3d tsaiRotY(double a) {
  Eigen::Matrix3d m;
  m << std::cos(a), 0, -std::sin(a), 0, 1, 0, std::sin(a), 0, std::cos(a);
  return m;
}
inline Eigen::Matrix3d tsaiRotZ(double a) {
  Eigen::Matrix3d m;
  m << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return m;
}

inline void cameraRequireFinite(double v, const std::string& what) {
  if (!std::isfinite(v)) throw InvalidArgument(what + " must be finite, got " + std::to_string(v));
}

}  // namespace detail

/// A calibrated camera: either model, its image size and name. Cheap to copy.
class CameraModel {
public:
  using Vec2 = Eigen::Vector2d;
  using Vec3 = Eigen::Vector3d;

  CameraModel() = default;

  /// OpenCV camera; throws InvalidArgument for non-finite values, fx or fy <= 0, a size < 1 or a
  /// rotation that is not orthonormal with determinant +1 (tolerance 1e-6).
  static CameraModel opencv(std::string name, int width, int height, const OpenCVCameraParameters& p) {
    CameraModel c;
    c.kind_ = CameraModelKind::OpenCV;
    c.name_ = std::move(name);
    c.width_ = width;
    c.height_ = height;
    c.cv_ = p;
    c.checkSize();
    const std::string w = c.what();
    for (double v : {p.fx, p.fy, p.cx, p.cy}) detail::cameraRequireFinite(v, w + ": fx, fy, cx, cy");
    for (double v : p.dist) detail::cameraRequireFinite(v, w + ": dist");
    requireFinite(p.R, w + ": R");
    requireFinite(p.t, w + ": t");
    require(p.fx > 0 && p.fy > 0, w + ": fx and fy must be > 0, got " + std::to_string(p.fx) + ", " + std::to_string(p.fy));
    const double orth = (p.R * p.R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    require(orth < 1e-6 && p.R.determinant() > 0,
            w + ": R must be a rotation (orthonormal, determinant +1); |R R^T - I| = " + std::to_string(orth) +
                ", det = " + std::to_string(p.R.determinant()));
    c.R_ = p.R;
    c.t_ = p.t;
    c.center_ = -(c.R_.transpose() * c.t_);
    return c;
  }

  /// Tsai camera (Appendix A); throws InvalidArgument for non-finite values, f = 0, sx = 0,
  /// dx or dy <= 0, recal scale <= 0 or a size < 1.
  static CameraModel tsai(std::string name, int width, int height, const TsaiCameraParameters& p) {
    CameraModel c;
    c.kind_ = CameraModelKind::Tsai;
    c.name_ = std::move(name);
    c.width_ = width;
    c.height_ = height;
    c.ts_ = p;
    c.checkSize();
    const std::string w = c.what();
    requireFinite(p.additionalRotation, w + ": additional_rotation");
    requireFinite(p.additionalTranslation, w + ": additional_translation");
    requireFinite(p.rotation, w + ": rotation");
    requireFinite(p.translation, w + ": translation");
    for (double v : {p.f, p.kappa1, p.sx, p.dx, p.dy, p.Cx, p.Cy}) detail::cameraRequireFinite(v, w + ": f, kappa1, sx, dx, dy, Cx, Cy");
    for (double v : {p.recal.scale, p.recal.angle, p.recal.tx, p.recal.ty}) detail::cameraRequireFinite(v, w + ": recal");
    require(p.f != 0, w + ": f must be non-zero");
    require(p.sx != 0, w + ": sx must be non-zero");
    require(p.dx > 0 && p.dy > 0, w + ": dx and dy must be > 0, got " + std::to_string(p.dx) + ", " + std::to_string(p.dy));
    require(p.recal.scale > 0, w + ": recal scale must be > 0, got " + std::to_string(p.recal.scale));
    using detail::tsaiRotX;
    using detail::tsaiRotY;
    using detail::tsaiRotZ;
    const Vec3& a = p.additionalRotation;
    const Eigen::Matrix3d RaInv = tsaiRotZ(-a.z()) * tsaiRotY(a.y()) * tsaiRotX(-a.x());  // A.7
    const Eigen::Matrix3d Rw0 = tsaiRotZ(p.rotation.z()) * tsaiRotY(-p.rotation.y()) * tsaiRotX(p.rotation.x());
    // Camera frame before the z flip of A.13: X_c = Rw0 Ra^-1 (x - ta) + T.
    c.R_ = Rw0 * RaInv;
    c.t_ = p.translation - c.R_ * p.additionalTranslation;
    c.cosRecal_ = std::cos(p.recal.angle);
    c.sinRecal_ = std::sin(p.recal.angle);
    c.center_ = -(c.R_.transpose() * c.t_);
    return c;
  }

  CameraModelKind kind() const noexcept { return kind_; }
  const std::string& name() const noexcept { return name_; }
  int width() const noexcept { return width_; }
  int height() const noexcept { return height_; }

  /// The OpenCV parameters; throws InvalidArgument for a Tsai camera.
  const OpenCVCameraParameters& opencvParameters() const {
    require(kind_ == CameraModelKind::OpenCV, what() + ": not an OpenCV camera");
    return cv_;
  }
  /// The Tsai parameters; throws InvalidArgument for an OpenCV camera.
  const TsaiCameraParameters& tsaiParameters() const {
    require(kind_ == CameraModelKind::Tsai, what() + ": not a Tsai camera");
    return ts_;
  }

  /// World to camera rotation (camera frame: x right, y down, z forward).
  const Eigen::Matrix3d& rotation() const noexcept { return R_; }
  /// World to camera translation.
  const Vec3& translation() const noexcept { return t_; }
  /// Camera coordinates of a world point.
  Vec3 toCamera(const Vec3& x) const { return R_ * x + t_; }
  /// Centre of projection in world coordinates.
  const Vec3& center() const noexcept { return center_; }
  /// Unit viewing direction (camera +z) in world coordinates.
  Vec3 viewDirection() const { return R_.row(2).transpose(); }
  /// Camera z of a world point (> 0 in front).
  double depth(const Vec3& x) const { return R_.row(2).dot(x) + t_.z(); }
  /// True when the point lies strictly in front of the camera (camera z > 0).
  bool isInFront(const Vec3& x) const { return depth(x) > 0; }
  /// True when pixel coordinate uv lies on the image: [-0.5, width - 0.5) x [-0.5, height - 0.5).
  bool inImage(const Vec2& uv) const {
    return uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() < width_ - 0.5 && uv.y() < height_ - 0.5;
  }

  /// Projects a world point to pixel coordinates (OpenCV convention). Returns false and leaves
  /// `uv` NaN when the point is not in front of the camera or (Tsai, kappa1 < 0) beyond the
  /// radius the distortion can reach.
  bool tryProject(const Vec3& x, Vec2& uv) const {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    uv = Vec2(nan, nan);
    const Vec3 c = toCamera(x);
    if (!(c.z() > 0)) return false;
    const double xn = c.x() / c.z(), yn = c.y() / c.z();
    if (kind_ == CameraModelKind::OpenCV) {
      const auto& d = cv_.dist;
      const double r2 = xn * xn + yn * yn;
      const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
      const double xd = xn * radial + 2 * d[2] * xn * yn + d[3] * (r2 + 2 * xn * xn);
      const double yd = yn * radial + d[2] * (r2 + 2 * yn * yn) + 2 * d[3] * xn * yn;
      uv = Vec2(cv_.fx * xd + cv_.cx, cv_.fy * yd + cv_.cy);
      return std::isfinite(uv.x()) && std::isfinite(uv.y());
    }
    // Tsai: undistorted sensor coordinates, then d^-1 on the radius.
    const double xu = ts_.f * xn, yu = ts_.f * yn;
    const double ru = std::sqrt(xu * xu + yu * yu);
    double s = 1;  // r_d / r_u
    if (ru > 0 && ts_.kappa1 != 0) {
      double rd = 0;
      if (!tsaiUndistortedToDistortedRadius(ru, rd)) return false;
      s = rd / ru;
    }
    const double xd = s * xu, yd = s * yu;
    const double qx = ts_.sx * xd / ts_.dx + ts_.Cx, qy = yd / ts_.dy + ts_.Cy;
    const double ca = cosRecal_, sa = sinRecal_;
    uv = Vec2(ts_.recal.scale * (ca * qx - sa * qy) + ts_.recal.tx, ts_.recal.scale * (sa * qx + ca * qy) + ts_.recal.ty);
    return std::isfinite(uv.x()) && std::isfinite(uv.y());
  }

  /// Pixel coordinates of a world point, or (NaN, NaN) when it cannot be projected (tryProject).
  Vec2 project(const Vec3& x) const {
    Vec2 uv;
    tryProject(x, uv);
    return uv;
  }

  /// Projects N world points (N x 3, any scalar) to an N x 2 matrix; rows that cannot be projected
  /// are NaN and counted in `*notProjected` when given. Parallel, deterministic.
  template <class Derived>
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> projectPoints(const Eigen::MatrixBase<Derived>& X,
                                                                         std::size_t* notProjected = nullptr) const {
    require(X.cols() == 3, what() + ": projectPoints expects N x 3 points, got " + std::to_string(X.rows()) + " x " +
                               std::to_string(X.cols()));
    const Eigen::Index n = X.rows();
    Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv(n, 2);
    Eigen::Matrix<unsigned char, Eigen::Dynamic, 1> bad(n);
    const auto& Xe = X.derived();
    parallel_for<Eigen::Index>(
        0, n,
        [&](Eigen::Index i) {
          Vec2 p;
          const Vec3 x(double(Xe(i, 0)), double(Xe(i, 1)), double(Xe(i, 2)));
          bad(i) = tryProject(x, p) ? 0 : 1;
          uv.row(i) = p.transpose();
        },
        Eigen::Index(4096));
    if (notProjected) *notProjected = std::size_t(bad.template cast<std::size_t>().sum());
    return uv;
  }

  /// Ray through pixel `uv` (OpenCV convention): origin = camera centre, unit direction in world
  /// coordinates. For the OpenCV model the distortion is inverted by Newton iteration; the result
  /// reports whether it converged (`converged`, `iterations`, `residual`) instead of throwing.
  /// Non-finite `uv` gives converged = false.
  CameraRay tryRay(const Vec2& uv) const {
    CameraRay r;
    r.origin = center();
    if (!std::isfinite(uv.x()) || !std::isfinite(uv.y())) {
      r.converged = false;
      r.residual = std::numeric_limits<double>::infinity();
      return r;
    }
    Vec3 dc;
    if (kind_ == CameraModelKind::OpenCV) {
      const Vec2 target((uv.x() - cv_.cx) / cv_.fx, (uv.y() - cv_.cy) / cv_.fy);
      Vec2 xn = target;
      opencvUndistort(target, xn, r);
      dc = Vec3(xn.x(), xn.y(), 1);
    } else {
      const double ca = cosRecal_, sa = sinRecal_;
      const double ux = (uv.x() - ts_.recal.tx) / ts_.recal.scale, uy = (uv.y() - ts_.recal.ty) / ts_.recal.scale;
      const double qx = ca * ux + sa * uy, qy = -sa * ux + ca * uy;  // Rot(-angle)
      const double xd = (qx - ts_.Cx) * ts_.dx / ts_.sx, yd = (qy - ts_.Cy) * ts_.dy;
      const double k = 1 + ts_.kappa1 * (xd * xd + yd * yd);  // d of A.18
      dc = Vec3(k * xd / ts_.f, k * yd / ts_.f, 1);
    }
    r.direction = (R_.transpose() * dc).normalized();
    if (!r.direction.allFinite()) r.converged = false;
    return r;
  }

  /// Ray through pixel `uv`; throws NumericalError when the undistortion does not converge.
  CameraRay ray(const Vec2& uv) const {
    CameraRay r = tryRay(uv);
    if (!r.converged)
      throw NumericalError(what() + ": undistortion of pixel (" + std::to_string(uv.x()) + ", " + std::to_string(uv.y()) +
                           ") did not converge (" + std::to_string(r.iterations) + " iterations, residual " +
                           std::to_string(r.residual) + ")");
    return r;
  }

  /// Rays of N pixels (N x 2, any scalar) as an N x 6 matrix (origin, unit direction). Rows whose
  /// undistortion does not converge are NaN and counted in `*notConverged` when given.
  template <class Derived>
  Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> rays(const Eigen::MatrixBase<Derived>& uv,
                                                                std::size_t* notConverged = nullptr) const {
    require(uv.cols() == 2, what() + ": rays expects N x 2 pixels, got " + std::to_string(uv.rows()) + " x " +
                                std::to_string(uv.cols()));
    const Eigen::Index n = uv.rows();
    Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor> out(n, 6);
    Eigen::Matrix<unsigned char, Eigen::Dynamic, 1> bad(n);
    const auto& U = uv.derived();
    parallel_for<Eigen::Index>(
        0, n,
        [&](Eigen::Index i) {
          const CameraRay r = tryRay(Vec2(double(U(i, 0)), double(U(i, 1))));
          bad(i) = r.converged ? 0 : 1;
          if (r.converged)
            out.row(i) << r.origin.transpose(), r.direction.transpose();
          else
            out.row(i).setConstant(std::numeric_limits<double>::quiet_NaN());
        },
        Eigen::Index(4096));
    if (notConverged) *notConverged = std::size_t(bad.template cast<std::size_t>().sum());
    return out;
  }

  /// Newton iteration limits of the undistortion (OpenCV `ray`, Tsai `project`).
  int maxSolveIterations = 100;
  /// Convergence: |D(x) - target| <= solveTolerance * (1 + |target|).
  double solveTolerance = 1e-13;

private:
  std::string what() const { return "camera '" + name_ + "'"; }
  void checkSize() const {
    require(width_ >= 1 && height_ >= 1,
            what() + ": width and height must be >= 1, got " + std::to_string(width_) + " x " + std::to_string(height_));
  }

  // Brown-Conrady distortion of normalised coordinates and its Jacobian.
  void opencvDistort(const Vec2& p, Vec2& out, Eigen::Matrix2d& J) const {
    const auto& d = cv_.dist;
    const double x = p.x(), y = p.y();
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    const double dR = d[0] + r2 * (2 * d[1] + 3 * r2 * d[4]);  // d radial / d r2
    out.x() = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
    out.y() = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
    J(0, 0) = radial + 2 * x * x * dR + 2 * d[2] * y + 6 * d[3] * x;
    J(0, 1) = 2 * x * y * dR + 2 * d[2] * x + 2 * d[3] * y;
    J(1, 0) = 2 * x * y * dR + 2 * d[2] * x + 2 * d[3] * y;
    J(1, 1) = radial + 2 * y * y * dR + 6 * d[2] * y + 2 * d[3] * x;
  }

  // Damped Newton: find xn with distort(xn) = target.
  void opencvUndistort(const Vec2& target, Vec2& xn, CameraRay& r) const {
    const double tol = solveTolerance * (1 + target.norm());
    Vec2 f;
    Eigen::Matrix2d J;
    opencvDistort(xn, f, J);
    double res = (f - target).norm();
    int it = 0;
    while (res > tol && it < maxSolveIterations) {
      ++it;
      const double det = J.determinant();
      if (!(std::abs(det) > 0) || !std::isfinite(det)) break;
      const Vec2 step = J.inverse() * (target - f);
      double lambda = 1;
      bool improved = false;
      for (int k = 0; k < 30; ++k) {
        const Vec2 trial = xn + lambda * step;
        Vec2 ft;
        Eigen::Matrix2d Jt;
        opencvDistort(trial, ft, Jt);
        const double rt = (ft - target).norm();
        if (std::isfinite(rt) && rt < res) {
          xn = trial;
          f = ft;
          J = Jt;
          res = rt;
          improved = true;
          break;
        }
        lambda *= 0.5;
      }
      if (!improved) break;
    }
    r.iterations = it;
    r.residual = res;
    r.converged = res <= tol && J.determinant() > 0 && xn.allFinite();
  }

  // Tsai d^-1 on the radius: solve g(r) = r (1 + kappa1 r^2) = ru on the monotone branch.
  bool tsaiUndistortedToDistortedRadius(double ru, double& rd) const {
    const double k = ts_.kappa1;
    double lo, hi;
    if (k > 0) {
      lo = 0;
      hi = ru;  // g(r) >= r
    } else {
      const double rmax = 1 / std::sqrt(-3 * k);  // g' = 0
      if (rmax * (1 + k * rmax * rmax) < ru) return false;
      lo = ru;
      hi = rmax;
    }
    double r = k > 0 ? ru / (1 + k * ru * ru) : ru;
    const double tol = solveTolerance * (1 + ru);
    for (int it = 0; it < maxSolveIterations; ++it) {
      const double g = r * (1 + k * r * r) - ru;
      if (std::abs(g) <= tol) {
        rd = r;
        return true;
      }
      if (g > 0)
        hi = r;
      else
        lo = r;
      const double dg = 1 + 3 * k * r * r;
      double next = r - g / dg;
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      if (next == r) break;
      r = next;
    }
    const double g = r * (1 + k * r * r) - ru;
    rd = r;
    return std::abs(g) <= 16 * tol;
  }

  CameraModelKind kind_ = CameraModelKind::OpenCV;
  std::string name_;
  int width_ = 1, height_ = 1;
  OpenCVCameraParameters cv_;
  TsaiCameraParameters ts_;
  Eigen::Matrix3d R_ = Eigen::Matrix3d::Identity();
  Vec3 t_ = Vec3::Zero();
  Vec3 center_ = Vec3::Zero();
  double cosRecal_ = 1, sinRecal_ = 0;
};

/// True when C has the members of the camera concept in the file comment (width, height, name,
/// project, isInFront, depth, center, ray), so templates on a camera type (renderers, texture
/// code) can `static_assert(is_camera_model_v<C>, ...)` with a readable message.
template <class C, class = void>
struct is_camera_model : std::false_type {};
template <class C>
struct is_camera_model<
    C, std::void_t<decltype(int(std::declval<const C&>().width())), decltype(int(std::declval<const C&>().height())),
                   decltype(std::string(std::declval<const C&>().name())),
                   decltype(Eigen::Vector2d(std::declval<const C&>().project(std::declval<const Eigen::Vector3d&>()))),
                   decltype(bool(std::declval<const C&>().isInFront(std::declval<const Eigen::Vector3d&>()))),
                   decltype(double(std::declval<const C&>().depth(std::declval<const Eigen::Vector3d&>()))),
                   decltype(Eigen::Vector3d(std::declval<const C&>().center())),
                   decltype(CameraRay(std::declval<const C&>().ray(std::declval<const Eigen::Vector2d&>())))>>
    : std::true_type {};
template <class C>
inline constexpr bool is_camera_model_v = is_camera_model<C>::value;

static_assert(is_camera_model_v<CameraModel>, "CameraModel must satisfy its own camera concept");

}  // namespace morphage
