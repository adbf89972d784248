/// \file camera.hpp
/// Pinhole (perspective) and orthographic cameras for the small rasterizer, in double precision.
///
/// Conventions: the camera looks from `eye` towards `target`; its frame is right = forward x up,
/// trueUp = right x forward. Image pixel (x, y) has its centre at (x + 0.5, y + 0.5), x to the
/// right and y downwards (row 0 is the top of the picture). Depth is the distance along the
/// forward axis (positive in front of the camera), in world units.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "morphage/core/constants.hpp"
#include "morphage/core/error.hpp"

namespace morphage {

/// How 3D points map to the image plane.
enum class Projection {
  Perspective,  ///< pinhole with vertical field of view `fovY`
  Orthographic  ///< parallel projection showing `viewHeight` world units vertically
};

/// A camera: pose, projection and image size.
class Camera {
public:
  using Vec3 = Eigen::Vector3d;

  Projection projection = Projection::Perspective;
  Vec3 eye = Vec3(0, 0, 1);      ///< centre of projection (perspective) or of the view plane (orthographic)
  Vec3 target = Vec3(0, 0, 0);   ///< a point on the optical axis
  Vec3 up = Vec3(0, 1, 0);       ///< approximate up direction (must not be parallel to the view axis)
  double fovY = 30.0;            ///< vertical field of view in degrees (perspective)
  double viewHeight = 1.0;       ///< world units visible from top to bottom of the image (orthographic)
  double nearPlane = 1e-3;       ///< geometry closer than this depth is clipped away
  double farPlane = 1e6;         ///< geometry farther than this depth is clipped away
  int width = 512;               ///< image width in pixels
  int height = 512;              ///< image height in pixels

  /// Perspective camera at `eye` looking at `target`.
  static Camera lookAt(const Vec3& eye, const Vec3& target, const Vec3& up, double fovYDegrees, int width,
                       int height) {
    Camera c = placed(Projection::Perspective, eye, target, up, width, height);
    c.fovY = fovYDegrees;
    c.validate();
    return c;
  }

  /// Orthographic camera at `eye` looking at `target`, showing `viewHeight` world units vertically.
  static Camera orthographic(const Vec3& eye, const Vec3& target, const Vec3& up, double viewHeight, int width,
                             int height) {
    Camera c = placed(Projection::Orthographic, eye, target, up, width, height);
    c.viewHeight = viewHeight;
    c.validate();
    return c;
  }

  /// Frames `box` seen along `viewDirection` (the direction the camera looks, e.g. (0,0,-1) to
  /// look at a face whose front points to +z): the camera aims at the box centre and backs off
  /// (perspective) or scales its view (orthographic) until all 8 box corners project inside the
  /// image minus `margin` (a fraction of each side, on each border). Near and far planes enclose
  /// the box. Keeps this camera's projection, fovY, up, width and height.
  template <class S>
  Camera fitToBox(const Eigen::AlignedBox<S, 3>& box, const Vec3& viewDirection, double margin = 0.05) const {
    if (box.isEmpty()) throw InvalidArgument("Camera::fitToBox: the box is empty");
    if (!(viewDirection.norm() > 0) || !viewDirection.allFinite())
      throw InvalidArgument("Camera::fitToBox: view direction must be finite and non-zero");
    if (!(margin >= 0 && margin < 0.5)) throw InvalidArgument("Camera::fitToBox: margin must be in [0, 0.5)");
    Camera c = *this;
    const Vec3 centre = box.center().template cast<double>();
    const double radius = std::max(0.5 * box.diagonal().template cast<double>().norm(), 1e-12);
    const Vec3 dir = viewDirection.normalized();
    c.target = centre;
    c.eye = centre - dir * radius;
    // Keep `up` usable when the view runs along it.
    if (std::abs(dir.dot(c.up.normalized())) > 0.999) c.up = std::abs(dir.y()) < 0.9 ? Vec3(0, 1, 0) : Vec3(0, 0, 1);
    c.validate();
    const Eigen::Matrix3d R = c.rotation();
    const double fill = 1.0 - 2.0 * margin;
    // Corners relative to the centre in camera axes (x right, y up, z forward).
    Vec3 corners[8];
    double zmin = 0, zmax = 0;
    for (int k = 0; k < 8; ++k) {
      const Vec3 p(k & 1 ? box.max().x() : box.min().x(), k & 2 ? box.max().y() : box.min().y(),
                   k & 4 ? box.max().z() : box.min().z());
      corners[k] = R * (p - centre);
      zmin = std::min(zmin, corners[k].z());
      zmax = std::max(zmax, corners[k].z());
    }
    if (projection == Projection::Perspective) {
      const double tanY = std::tan(0.5 * fovY * kPi / 180.0) * fill;
      const double tanX = tanY * double(width) / double(height);
      // Corner k projects inside when |x| <= tanX (dist + z) and |y| <= tanY (dist + z).
      double dist = 1e-9;
      for (const Vec3& q : corners)
        dist = std::max({dist, std::abs(q.x()) / tanX - q.z(), std::abs(q.y()) / tanY - q.z()});
      dist = std::max(dist, -zmin + 1e-6 * radius);  // every corner in front of the eye
      c.eye = centre - dir * dist;
      c.nearPlane = std::max(0.99 * (dist + zmin), 1e-6 * radius);
      c.farPlane = 1.01 * (dist + zmax) + 1e-6 * radius;
    } else {
      double hx = 0, hy = 0;
      for (const Vec3& q : corners) {
        hx = std::max(hx, std::abs(q.x()));
        hy = std::max(hy, std::abs(q.y()));
      }
      c.viewHeight = std::max({2.0 * hy / fill, 2.0 * hx / fill * double(height) / double(width), 1e-12 * radius});
      c.eye = centre - dir * (2.0 * radius);
      c.nearPlane = 0.99 * (2.0 * radius + zmin);
      c.farPlane = 1.01 * (2.0 * radius + zmax);
    }
    c.validate();
    return c;
  }

  /// Unit forward (view) axis.
  Vec3 forward() const { return (target - eye).normalized(); }
  /// Unit right axis (image +x).
  Vec3 right() const { return forward().cross(up).normalized(); }
  /// Unit up axis (image -y).
  Vec3 trueUp() const { return right().cross(forward()); }

  /// Rotation whose rows are right, trueUp, forward: camera coordinates = R * (p - eye).
  Eigen::Matrix3d rotation() const {
    Eigen::Matrix3d R;
    R.row(0) = right().transpose();
    R.row(1) = trueUp().transpose();
    R.row(2) = forward().transpose();
    return R;
  }

  /// Focal length in pixels (perspective) or pixels per world unit (orthographic).
  double focalPixels() const {
    return projection == Projection::Perspective ? 0.5 * double(height) / std::tan(0.5 * fovY * kPi / 180.0)
                                                 : double(height) / viewHeight;
  }

  /// Camera coordinates (right, up, depth) of a world point.
  Vec3 toCamera(const Vec3& p) const { return rotation() * (p - eye); }

  /// Projects a world point to (pixel x, pixel y, depth). Perspective points at depth <= 0 give
  /// non-finite pixel coordinates; the rasterizer clips them first.
  Vec3 project(const Vec3& p) const {
    const Vec3 q = toCamera(p);
    const double f = focalPixels();
    const double s = projection == Projection::Perspective ? f / q.z() : f;
    return {0.5 * width + s * q.x(), 0.5 * height - s * q.y(), q.z()};
  }

  /// World-space ray through pixel coordinates (x, y) (use x + 0.5 for pixel centres): origin
  /// and unit direction. For orthographic cameras the origin lies on the plane through `eye`.
  std::pair<Vec3, Vec3> pixelRay(double x, double y) const {
    const Eigen::Matrix3d R = rotation();
    const double f = focalPixels();
    const double cx = (x - 0.5 * width) / f, cy = (0.5 * height - y) / f;
    if (projection == Projection::Perspective)
      return {eye, (R.transpose() * Vec3(cx, cy, 1.0)).normalized()};
    return {eye + R.transpose() * Vec3(cx, cy, 0.0), forward()};
  }

  /// Throws InvalidArgument naming the first unusable setting.
  void validate() const {
    if (width <= 0 || height <= 0)
      throw InvalidArgument("Camera: image size must be positive, got " + std::to_string(width) + "x" +
                            std::to_string(height));
    if (!eye.allFinite() || !target.allFinite() || !up.allFinite())
      throw InvalidArgument("Camera: eye, target and up must be finite");
    if (!((target - eye).norm() > 0)) throw InvalidArgument("Camera: eye and target coincide");
    const Vec3 f = (target - eye).normalized();
    if (!(f.cross(up).norm() > 1e-9)) throw InvalidArgument("Camera: up is parallel to the view direction");
    if (projection == Projection::Perspective && !(fovY > 0 && fovY < 180))
      throw InvalidArgument("Camera: fovY must be in (0, 180) degrees, got " + std::to_string(fovY));
    if (projection == Projection::Orthographic && !(viewHeight > 0))
      throw InvalidArgument("Camera: viewHeight must be positive, got " + std::to_string(viewHeight));
    if (!(nearPlane > 0 && farPlane > nearPlane))
      throw InvalidArgument("Camera: need 0 < nearPlane < farPlane, got " + std::to_string(nearPlane) + ", " +
                            std::to_string(farPlane));
  }

private:
  /// The pose and image size shared by both projections (not yet validated).
  static Camera placed(Projection p, const Vec3& eye, const Vec3& target, const Vec3& up, int width, int height) {
    Camera c;
    c.projection = p;
    c.eye = eye;
    c.target = target;
    c.up = up;
    c.width = width;
    c.height = height;
    return c;
  }
};

}  // namespace morphage
