/// \file scan_transfer.hpp
/// Carries a change of the registered template onto the scan it was registered to (thesis 6.4,
/// Figure 6.14: the wrinkles and the aged shape rendered into the 3D face scan itself, hair, ears
/// and shoulders kept).
///
/// Every scan vertex p is matched once to its closest point on the registered template R (a
/// triangle and barycentrics), at distance d. Its weight is
///     w(p) = fadeBorder(b) * fadeDistance(d),
/// where b is the distance of the matched point from the template's open border (the longest
/// boundary loop: the outline of the face mask, not its eye and mouth holes), interpolated from
/// the template's vertices, and
///     fadeBorder(b) = smoothstep(b / borderBand),
///     fadeDistance(d) = 1 for d <= fullDistance, 1 - smoothstep((d - fullDistance) / (fadeDistance - fullDistance)) up to
///                       fadeDistance, 0 beyond,
/// all lengths as fractions of the template's bounding-box diagonal (defaults 8 %, 2 % and 5 %:
/// the bands together are 13 % of the diagonal). A change given per template vertex (the aged
/// template minus the template) moves p by w(p) times its barycentric interpolation; vertices
/// with w = 0 (beyond the bands: the back of the head, hair past the face, the shoulders) are
/// copied bit for bit. The same matching resamples a change in the template's UV layout (colour,
/// wrinkle shading) into the scan's own texture.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/parallel_for.hpp"
#include "morphage/geometry/boundary.hpp"
#include "morphage/geometry/closest_point.hpp"
#include "morphage/geometry/triangle_mesh.hpp"

namespace morphage {

/// Band widths of ScanTransfer, as fractions of the template's bounding-box diagonal.
struct ScanTransferOptions {
  double borderBand = 0.08;     ///< the change fades in over this distance from the open border
  double fullDistance = 0.02;   ///< scan vertices this close to the template take the whole change
  double fadeDistance = 0.05;   ///< ... fading to none at this distance

  void validate() const {
    if (!(borderBand > 0 && fullDistance >= 0 && fadeDistance > fullDistance) || borderBand + fadeDistance > 0.2)
      throw InvalidArgument("ScanTransferOptions: need borderBand > 0, 0 <= fullDistance < fadeDistance and borderBand + fadeDistance <= 0.2 "
                            "(of the diagonal), got " + std::to_string(borderBand) + ", " + std::to_string(fullDistance) + ", " +
                            std::to_string(fadeDistance));
  }
};

/// The correspondence of a scan to its registered template (see the file comment).
class ScanTransfer {
public:
  /// `registered`: the template registered onto the scan (the scan's frame); `scanVertices`: #N by 3.
  ScanTransfer(const TriangleMesh<double>& registered, const PointMatrix<double>& scanVertices, ScanTransferOptions options = {})
      : faces_(registered.faces), opt_(options) {
    opt_.validate();
    if (registered.numFaces() == 0) throw InvalidArgument("ScanTransfer: the registered template has no triangles");
    if (scanVertices.rows() == 0) throw InvalidArgument("ScanTransfer: the scan has no vertices");
    requireFinite(scanVertices, "ScanTransfer scan vertices");
    const PointMatrix<double>& V = registered.vertices;
    Eigen::AlignedBox3d box;
    for (Eigen::Index i = 0; i < V.rows(); ++i) box.extend(Eigen::Vector3d(V.row(i).transpose()));
    diagonal_ = box.diagonal().norm();
    if (!(diagonal_ > 0)) throw InvalidArgument("ScanTransfer: the registered template is degenerate (zero extent)");
    borderDistance_ = outerBorderDistance(registered);
    const ClosestPointQuery<double> query(V, registered.faces);
    const Eigen::Index n = scanVertices.rows();
    face_.assign(std::size_t(n), -1);
    bary_.resize(n, 3);
    weight_ = Eigen::VectorXd::Zero(n);
    const double band = opt_.borderBand * diagonal_, full = opt_.fullDistance * diagonal_, fade = opt_.fadeDistance * diagonal_;
    parallel_for<Eigen::Index>(0, n, [&](Eigen::Index i) {
      const ClosestPoint<double> c = query.closest(Eigen::Vector3d(scanVertices.row(i).transpose()));
      if (!c.valid()) return;
      face_[std::size_t(i)] = c.face;
      bary_.row(i) = c.barycentric.transpose();
      double b = 0;
      for (int k = 0; k < 3; ++k) b += c.barycentric(k) * borderDistance_(faces_(c.face, k));
      const double d = std::sqrt(c.squaredDistance);
      const double wd = d <= full ? 1.0 : 1.0 - smoothstep((d - full) / (fade - full));
      weight_(i) = smoothstep(b / band) * wd;
    }, Eigen::Index(256));
  }

  /// The scan vertices moved by the change `delta` given per template vertex (#V by 3, in the
  /// scan's frame): p + w(p) * sum_k bary_k delta(v_k); untouched (bitwise) where w = 0.
  PointMatrix<double> apply(const PointMatrix<double>& scanVertices, const PointMatrix<double>& delta) const {
    if (scanVertices.rows() != weight_.size())
      throw InvalidArgument("ScanTransfer::apply: " + std::to_string(scanVertices.rows()) + " scan vertices, the correspondence has " +
                            std::to_string(weight_.size()));
    if (delta.rows() != borderDistance_.size())
      throw InvalidArgument("ScanTransfer::apply: a change for " + std::to_string(delta.rows()) + " vertices, the template has " +
                            std::to_string(borderDistance_.size()));
    PointMatrix<double> out = scanVertices;
    for (Eigen::Index i = 0; i < out.rows(); ++i) {
      const double w = weight_(i);
      if (w == 0) continue;
      const std::int32_t f = face_[std::size_t(i)];
      Eigen::RowVector3d dv = Eigen::RowVector3d::Zero();
      for (int k = 0; k < 3; ++k) dv += bary_(i, k) * delta.row(faces_(f, k));
      out.row(i) += w * dv;
    }
    return out;
  }

  /// Per scan vertex: the weight w in [0, 1], the matched template triangle (-1: none) and its barycentrics.
  const Eigen::VectorXd& weights() const noexcept { return weight_; }
  const std::vector<std::int32_t>& matchedFaces() const noexcept { return face_; }
  const PointMatrix<double>& barycentrics() const noexcept { return bary_; }
  /// Distance of every template vertex from the open border (scan units).
  const Eigen::VectorXd& borderDistance() const noexcept { return borderDistance_; }
  /// The template's bounding-box diagonal (scan units) the bands are measured in.
  double diagonal() const noexcept { return diagonal_; }
  /// Number of scan vertices with a weight above zero.
  std::size_t affectedVertices() const { return std::size_t((weight_.array() > 0).count()); }
  const ScanTransferOptions& options() const noexcept { return opt_; }

  static double smoothstep(double t) {
    t = std::clamp(t, 0.0, 1.0);
    return t * t * (3 - 2 * t);
  }

private:
  /// Euclidean distance of each vertex from the longest boundary loop (its polyline); zeros
  /// when the template is closed (no border to fade at: the distance fade alone applies).
  static Eigen::VectorXd outerBorderDistance(const TriangleMesh<double>& m) {
    const auto loops = boundaryLoops(m);
    const PointMatrix<double>& V = m.vertices;
    Eigen::VectorXd dist = Eigen::VectorXd::Constant(V.rows(), std::numeric_limits<double>::infinity());
    if (loops.empty()) return dist;
    std::size_t best = 0;
    double bestLength = -1;
    for (std::size_t l = 0; l < loops.size(); ++l) {
      double len = 0;
      for (std::size_t k = 0; k < loops[l].size(); ++k)
        len += (V.row(loops[l][k]) - V.row(loops[l][(k + 1) % loops[l].size()])).norm();
      if (len > bestLength) bestLength = len, best = l;
    }
    const std::vector<std::int32_t>& loop = loops[best];
    parallel_for<Eigen::Index>(0, V.rows(), [&](Eigen::Index i) {
      const Eigen::Vector3d p = V.row(i).transpose();
      double d2 = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < loop.size(); ++k) {
        const Eigen::Vector3d a = V.row(loop[k]).transpose(), b = V.row(loop[(k + 1) % loop.size()]).transpose();
        const Eigen::Vector3d ab = b - a;
        const double t = ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
        d2 = std::min(d2, (a + t * ab - p).squaredNorm());
      }
      dist(i) = std::sqrt(d2);
    }, Eigen::Index(64));
    return dist;
  }

  TriangleMatrix faces_;
  ScanTransferOptions opt_;
  double diagonal_ = 0;
  Eigen::VectorXd borderDistance_, weight_;
  std::vector<std::int32_t> face_;
  PointMatrix<double> bary_;
};

}  // namespace morphage
