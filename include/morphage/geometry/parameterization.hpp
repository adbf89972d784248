/// \file parameterization.hpp
/// Texture parameterization (thesis 2.4): least-squares conformal maps (LSCM, Levy et al. 2002)
/// of a disk-like triangle mesh into [0, 1]^2, with a per-triangle distortion report.
///
/// The thesis uses a circle-pattern method [43] for a quasi-conformal map of the face region;
/// LSCM minimises the same kind of angle distortion (the discrete Cauchy-Riemann residual of
/// each triangle, weighted by its area) with a single sparse linear solve. Two boundary vertices
/// far apart are pinned; the layout is then rotated (LSCMOrientation: by default so that u and v
/// follow the world x and y axes as well as a rotation can) and scaled uniformly into [0, 1]^2
/// (the longer side of the layout spans [0, 1], the shorter is centred): scale and orientation
/// are fixed by the mesh, not by the solver. Where LSCM folds (flipped or overlapping triangles
/// after its flip repair, on surfaces that fold back sharply), the layout falls back to Floater's
/// mean-value embedding (meanValueParameterization), one-to-one by construction.
///
/// Accepted meshes ("disk-like"): one connected component, edge- and vertex-manifold,
/// consistently oriented, genus 0 and at least one boundary loop (further loops are holes: eyes,
/// mouth). Anything else throws InvalidArgument saying what is wrong and where (the first
/// offending edge or vertex). Vertices that no triangle uses are ignored and get UV (0, 0).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseLU>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "morphage/core/error.hpp"
#include "morphage/core/progress.hpp"
#include "morphage/geometry/adjacency.hpp"
#include "morphage/geometry/mesh_arrays.hpp"

namespace morphage {

/// Per-triangle distortion of a UV map against the 3D triangles.
struct UVDistortion {
  /// #F: sigma_max / sigma_min of the Jacobian 3D -> UV (1 = conformal); infinity for a
  /// triangle degenerate in UV or in 3D.
  Eigen::VectorXd conformal;
  /// #F: (UV area / total UV area) / (3D area / total 3D area) (1 = area-preserving up to one
  /// global scale). Flipped triangles count with their absolute area.
  Eigen::VectorXd areaRatio;
  /// #F: +1 orientation kept, -1 flipped, 0 degenerate in UV.
  Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1> orientation;
  double meanConformal = 0;    ///< mean of `conformal`, weighted by 3D area
  double maxConformal = 0;     ///< largest `conformal`
  double meanAreaDistortion = 0;  ///< 3D-area-weighted mean of max(r, 1/r), r = areaRatio
  std::size_t flipped = 0;     ///< triangles with orientation -1
  std::size_t degenerate = 0;  ///< triangles with orientation 0 (or zero 3D area)
};

/// How lscmParameterization turns the layout before scaling it into [0, 1]^2.
enum class LSCMOrientation {
  /// Rotate (never mirror) so that +u and +v follow the world x and y axes as closely as
  /// possible (2D Procrustes between the layout and the vertices' (x, y)): a face looking down
  /// +z with +y up comes out upright. Falls back to PinnedAlongU when the mesh is seen edge-on.
  WorldXY,
  /// Keep the solver's frame: the first pinned vertex at smaller u, the pair on one v.
  PinnedAlongU
};

/// Options of lscmParameterization.
struct LSCMOptions {
  LSCMOrientation orientation = LSCMOrientation::WorldXY;
  /// Vertices to pin (two distinct vertices); {-1, -1}: the two boundary vertices farthest
  /// apart in 3D on the longest boundary loop (found by a double sweep).
  std::array<std::int32_t, 2> pinned{{-1, -1}};
  /// Rounds of flip repair: when triangles come out flipped (LSCM does not exclude it where the
  /// surface folds back sharply), their weight is multiplied by 4 and their neighbours' by 1.5
  /// and the system is solved again. The layout with the fewest flipped triangles is kept; the
  /// repair stops after three rounds without improvement. 0 gives plain LSCM.
  int flipRepairRounds = 20;
  /// When the best LSCM layout still has flipped or overlapping triangles (a surface that folds
  /// back sharply, e.g. a head scan's ears or lips), fall back to the mean-value embedding
  /// (meanValueParameterization), which is one-to-one by construction but less conformal.
  /// false keeps the folded LSCM layout.
  bool bijectiveFallback = true;
  ProgressCallback progress;  ///< stages "LSCM check", "LSCM assemble", "LSCM solve"
};

/// Which method made a layout.
enum class UVMethod {
  LSCM,      ///< least-squares conformal map (with flip repair)
  MeanValue  ///< Floater's mean-value embedding, outer boundary on a circle
};

/// Result of lscmParameterization.
struct LSCMResult {
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> uv;  ///< #V x 2 in [0, 1]^2
  std::array<std::int32_t, 2> pinned{{-1, -1}};  ///< the pinned vertices
  std::size_t boundaryLoops = 0;                 ///< 1 for a disk, 1 + number of holes
  std::size_t unreferencedVertices = 0;          ///< vertices no triangle uses (UV 0, 0)
  std::size_t overlapping = 0;                   ///< triangles whose UV interior overlaps another's
  int repairRounds = 0;                          ///< repair round of the kept layout (0: plain LSCM)
  UVDistortion distortion;
  UVMethod method = UVMethod::LSCM;  ///< MeanValue when LSCM folded and bijectiveFallback took over
  std::size_t lscmFlipped = 0;       ///< flipped triangles of the best LSCM layout (before any fallback)
  std::size_t lscmOverlapping = 0;   ///< overlapping triangles of the best LSCM layout
};

namespace detail {

inline double paramTriArea3(const PointMatrix<double>& V, std::int32_t a, std::int32_t b, std::int32_t c) {
  return 0.5 * (V.row(b) - V.row(a)).cross(V.row(c) - V.row(a)).norm();
}

// Local isometric 2D frame of triangle f: z0 = 0, z1 on +x, z2 with y > 0.
inline void paramLocalFrame(const PointMatrix<double>& V, const TriangleMatrix& F, Eigen::Index f,
                            Eigen::Vector2d z[3], double& area) {
  const Eigen::Vector3d p0 = V.row(F(f, 0)).transpose(), p1 = V.row(F(f, 1)).transpose(), p2 = V.row(F(f, 2)).transpose();
  const Eigen::Vector3d e1 = p1 - p0, e2 = p2 - p0;
  const Eigen::Vector3d n = e1.cross(e2);
  area = 0.5 * n.norm();
  const double l1 = e1.norm();
  z[0] = Eigen::Vector2d(0, 0);
  if (!(area > 0) || !(l1 > 0)) {
    z[1] = z[2] = Eigen::Vector2d(0, 0);
    area = 0;
    return;
  }
  const Eigen::Vector3d x = e1 / l1;
  const Eigen::Vector3d y = n.normalized().cross(x);
  z[1] = Eigen::Vector2d(l1, 0);
  z[2] = Eigen::Vector2d(e2.dot(x), e2.dot(y));
}

// Throws unless F is a single connected, manifold, consistently oriented genus-0 surface with
// boundary. Returns the boundary loops (vertex lists), longest (by 3D length) first.
inline std::vector<std::vector<std::int32_t>> paramCheckDiskLike(const PointMatrix<double>& V, const TriangleMatrix& F,
                                                                std::size_t& unreferenced, const std::string& what) {
  const Eigen::Index nv = V.rows(), nf = F.rows();
  if (nf == 0) throw InvalidArgument(what + ": the mesh has no triangles");
  for (Eigen::Index f = 0; f < nf; ++f)
    if (F(f, 0) == F(f, 1) || F(f, 1) == F(f, 2) || F(f, 0) == F(f, 2))
      throw InvalidArgument(what + ": face " + std::to_string(f) + " repeats a vertex (" + std::to_string(F(f, 0)) + ", " +
                            std::to_string(F(f, 1)) + ", " + std::to_string(F(f, 2)) + ")");
  const MeshEdges E = meshEdgesOf(F);
  for (Eigen::Index e = 0; e < E.numEdges(); ++e) {
    if (E.faceCount(e) > 2)
      throw InvalidArgument(what + ": non-manifold edge (" + std::to_string(E.edges(e, 0)) + ", " +
                            std::to_string(E.edges(e, 1)) + ") shared by " + std::to_string(E.faceCount(e)) +
                            " triangles; LSCM needs a manifold, disk-like mesh");
    if (E.faceCount(e) == 2) {
      // Consistent orientation: the two faces traverse the edge in opposite directions.
      auto dir = [&](std::int32_t f) {
        for (int k = 0; k < 3; ++k)
          if (E.faceEdges(f, k) == e) return F(f, k) == E.edges(e, 0);
        return true;
      };
      if (dir(E.edgeFaces(e, 0)) == dir(E.edgeFaces(e, 1)))
        throw InvalidArgument(what + ": faces " + std::to_string(E.edgeFaces(e, 0)) + " and " +
                              std::to_string(E.edgeFaces(e, 1)) + " have opposite orientations across edge (" +
                              std::to_string(E.edges(e, 0)) + ", " + std::to_string(E.edges(e, 1)) +
                              "); orient the mesh consistently");
    }
  }
  // Used vertices and vertex manifoldness: the faces around each vertex form one fan.
  std::vector<std::int32_t> deg(std::size_t(nv), 0);
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) ++deg[std::size_t(F(f, k))];
  std::vector<std::int32_t> off(std::size_t(nv) + 1, 0);
  for (Eigen::Index i = 0; i < nv; ++i) off[std::size_t(i) + 1] = off[std::size_t(i)] + deg[std::size_t(i)];
  std::vector<std::int32_t> vf(std::size_t(off.back())), fill(off.begin(), off.end() - 1);
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) vf[std::size_t(fill[std::size_t(F(f, k))]++)] = std::int32_t(f);
  unreferenced = 0;
  std::vector<std::int32_t> stack, seenMark(std::size_t(nf), -1);
  for (Eigen::Index v = 0; v < nv; ++v) {
    const std::int32_t b = off[std::size_t(v)], n = deg[std::size_t(v)];
    if (n == 0) {
      ++unreferenced;
      continue;
    }
    // Flood the fan through edges incident to v.
    std::int32_t reached = 0;
    stack.assign(1, vf[std::size_t(b)]);
    seenMark[std::size_t(vf[std::size_t(b)])] = std::int32_t(v);
    while (!stack.empty()) {
      const std::int32_t f = stack.back();
      stack.pop_back();
      ++reached;
      for (int k = 0; k < 3; ++k) {
        if (F(f, k) != v && F(f, (k + 1) % 3) != v) continue;  // edge k not incident to v
        const std::int32_t e = E.faceEdges(f, k);
        for (int s = 0; s < 2; ++s) {
          const std::int32_t g = E.edgeFaces(e, s);
          if (g >= 0 && seenMark[std::size_t(g)] != std::int32_t(v)) {
            seenMark[std::size_t(g)] = std::int32_t(v);
            stack.push_back(g);
          }
        }
      }
    }
    if (reached != n)
      throw InvalidArgument(what + ": non-manifold vertex " + std::to_string(v) + " (its " + std::to_string(n) +
                            " triangles form more than one fan); LSCM needs a manifold, disk-like mesh");
  }
  // Connected components over faces (through vertices).
  {
    std::vector<char> seen(std::size_t(nf), 0);
    std::size_t components = 0;
    for (Eigen::Index f0 = 0; f0 < nf; ++f0) {
      if (seen[std::size_t(f0)]) continue;
      ++components;
      if (components > 1)
        throw InvalidArgument(what + ": the mesh has more than one connected component (face " + std::to_string(f0) +
                              " is not connected to face 0); parameterize each component separately");
      stack.assign(1, std::int32_t(f0));
      seen[std::size_t(f0)] = 1;
      while (!stack.empty()) {
        const std::int32_t f = stack.back();
        stack.pop_back();
        for (int k = 0; k < 3; ++k) {
          const std::int32_t v = F(f, k);
          for (std::int32_t j = off[std::size_t(v)]; j < off[std::size_t(v) + 1]; ++j) {
            const std::int32_t g = vf[std::size_t(j)];
            if (!seen[std::size_t(g)]) {
              seen[std::size_t(g)] = 1;
              stack.push_back(g);
            }
          }
        }
      }
    }
  }
  // Boundary loops from boundary half-edges (oriented as in their face).
  std::vector<std::int32_t> next(std::size_t(nv), -1);
  std::size_t nb = 0;
  for (Eigen::Index e = 0; e < E.numEdges(); ++e) {
    if (!E.isBoundary(e)) continue;
    const std::int32_t f = E.edgeFaces(e, 0);
    for (int k = 0; k < 3; ++k)
      if (E.faceEdges(f, k) == e) {
        next[std::size_t(F(f, k))] = F(f, (k + 1) % 3);  // unique: vertex manifoldness
        ++nb;
      }
  }
  if (nb == 0)
    throw InvalidArgument(what + ": the mesh is closed (no boundary edge); LSCM needs a disk-like mesh: cut it open "
                                 "or remove a region first");
  std::vector<std::vector<std::int32_t>> loops;
  std::vector<char> onLoop(std::size_t(nv), 0);
  for (Eigen::Index v = 0; v < nv; ++v) {
    if (next[std::size_t(v)] < 0 || onLoop[std::size_t(v)]) continue;
    std::vector<std::int32_t> loop;
    std::int32_t c = std::int32_t(v);
    while (!onLoop[std::size_t(c)]) {
      onLoop[std::size_t(c)] = 1;
      loop.push_back(c);
      c = next[std::size_t(c)];
      if (c < 0) throw InvalidArgument(what + ": open boundary chain at vertex " + std::to_string(loop.back()));
    }
    loops.push_back(std::move(loop));
  }
  // Euler characteristic of a genus-0 surface with b boundary loops: 2 - b.
  const long long chi = (long long)(nv - Eigen::Index(unreferenced)) - (long long)E.numEdges() + (long long)nf;
  const long long b = (long long)loops.size();
  if (chi != 2 - b) {
    const long long genus = (2 - b - chi) / 2;
    throw InvalidArgument(what + ": the mesh is not disk-like: Euler characteristic " + std::to_string(chi) + " with " +
                          std::to_string(b) + " boundary loop(s) means genus " + std::to_string(genus) +
                          " (handles); cut it to a disk first");
  }
  auto loopLength = [&](const std::vector<std::int32_t>& l) {
    double s = 0;
    for (std::size_t i = 0; i < l.size(); ++i) s += (V.row(l[i]) - V.row(l[(i + 1) % l.size()])).norm();
    return s;
  };
  std::stable_sort(loops.begin(), loops.end(),
                   [&](const auto& a, const auto& c) { return loopLength(a) > loopLength(c); });
  return loops;
}

// Separating-axis test of two triangles' interiors (touching counts as separate).
inline bool paramTrianglesOverlap(const Eigen::Vector2d a[3], const Eigen::Vector2d b[3], double eps) {
  auto separated = [&](const Eigen::Vector2d t[3], const Eigen::Vector2d s[3]) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d e = t[(k + 1) % 3] - t[k];
      const Eigen::Vector2d n(-e.y(), e.x());
      const double len = n.norm();
      if (!(len > 0)) continue;
      double minT = 1e300, maxT = -1e300, minS = 1e300, maxS = -1e300;
      for (int j = 0; j < 3; ++j) {
        const double pt = n.dot(t[j]) / len, ps = n.dot(s[j]) / len;
        minT = std::min(minT, pt);
        maxT = std::max(maxT, pt);
        minS = std::min(minS, ps);
        maxS = std::max(maxS, ps);
      }
      if (maxT <= minS + eps || maxS <= minT + eps) return true;
    }
    return false;
  };
  return !separated(a, b) && !separated(b, a);
}

}  // namespace detail

/// Distortion of the map V -> UV per triangle (F: #F x 3, UV: #V x 2). Throws InvalidArgument
/// for mismatched sizes or non-finite UVs.
template <class DV, class DF, class DUV>
UVDistortion uvDistortion(const Eigen::MatrixBase<DV>& V, const Eigen::MatrixBase<DF>& F, const Eigen::MatrixBase<DUV>& UV) {
  const PointMatrix<double> Vd = validatedPoints(V, "uvDistortion").template cast<double>();
  const TriangleMatrix Fi = validatedTriangles(F, Vd.rows(), "uvDistortion");
  require(UV.rows() == Vd.rows() && UV.cols() == 2, "uvDistortion: UV must be #V x 2 (" + std::to_string(Vd.rows()) +
                                                        " x 2), got " + std::to_string(UV.rows()) + " x " +
                                                        std::to_string(UV.cols()));
  const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> U = UV.template cast<double>();
  requireFinite(U, "uvDistortion UV");
  const Eigen::Index nf = Fi.rows();
  UVDistortion d;
  d.conformal.resize(nf);
  d.areaRatio.resize(nf);
  d.orientation.resize(nf);
  Eigen::VectorXd a3(nf), auv(nf);
  for (Eigen::Index f = 0; f < nf; ++f) {
    Eigen::Vector2d z[3];
    double area = 0;
    detail::paramLocalFrame(Vd, Fi, f, z, area);
    a3(f) = area;
    const Eigen::Vector2d u0 = U.row(Fi(f, 0)).transpose(), u1 = U.row(Fi(f, 1)).transpose(), u2 = U.row(Fi(f, 2)).transpose();
    const double su = 0.5 * ((u1 - u0).x() * (u2 - u0).y() - (u1 - u0).y() * (u2 - u0).x());
    auv(f) = std::abs(su);
    d.orientation(f) = std::int8_t(su > 0 ? 1 : (su < 0 ? -1 : 0));
    if (!(area > 0) || su == 0) {
      d.conformal(f) = std::numeric_limits<double>::infinity();
      ++d.degenerate;
      continue;
    }
    if (su < 0) ++d.flipped;
    // J = [u1-u0, u2-u0] [z1-z0, z2-z0]^-1.
    Eigen::Matrix2d Zm, Um;
    Zm.col(0) = z[1] - z[0];
    Zm.col(1) = z[2] - z[0];
    Um.col(0) = u1 - u0;
    Um.col(1) = u2 - u0;
    const Eigen::Matrix2d J = Um * Zm.inverse();
    // Singular values of a 2x2 matrix in closed form.
    const double e = 0.5 * (J(0, 0) + J(1, 1)), ff = 0.5 * (J(0, 0) - J(1, 1));
    const double g = 0.5 * (J(1, 0) + J(0, 1)), h = 0.5 * (J(1, 0) - J(0, 1));
    const double q = std::hypot(e, h), r = std::hypot(ff, g);
    const double smax = q + r, smin = std::abs(q - r);
    d.conformal(f) = smin > 0 ? smax / smin : std::numeric_limits<double>::infinity();
  }
  const double A3 = a3.sum(), AUV = auv.sum();
  double wsum = 0, csum = 0, asum = 0;
  for (Eigen::Index f = 0; f < nf; ++f) {
    d.areaRatio(f) = (A3 > 0 && AUV > 0 && a3(f) > 0) ? (auv(f) / AUV) / (a3(f) / A3) : 0.0;
    if (std::isfinite(d.conformal(f))) {
      d.maxConformal = std::max(d.maxConformal, d.conformal(f));
      csum += a3(f) * d.conformal(f);
      const double r = d.areaRatio(f);
      asum += a3(f) * (r > 0 ? std::max(r, 1 / r) : 0.0);
      wsum += a3(f);
    } else {
      d.maxConformal = std::numeric_limits<double>::infinity();
    }
  }
  d.meanConformal = wsum > 0 ? csum / wsum : std::numeric_limits<double>::infinity();
  d.meanAreaDistortion = wsum > 0 ? asum / wsum : std::numeric_limits<double>::infinity();
  return d;
}

/// Number of triangles whose UV interior overlaps the interior of another triangle (flipped
/// folds and global overlaps). Triangles that only touch (shared edges or vertices) do not
/// count. Uses a uniform grid over the triangles' bounding boxes and an exact separating-axis
/// test (tolerance 1e-12 of the layout size); expected O(#F).
template <class DF, class DUV>
std::size_t countUVOverlaps(const Eigen::MatrixBase<DF>& F, const Eigen::MatrixBase<DUV>& UV) {
  const TriangleMatrix Fi = validatedTriangles(F, UV.rows(), "countUVOverlaps");
  require(UV.cols() == 2, "countUVOverlaps: UV must be N x 2");
  const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> U = UV.template cast<double>();
  requireFinite(U, "countUVOverlaps UV");
  const Eigen::Index nf = Fi.rows();
  if (nf < 2) return 0;
  const Eigen::Vector2d lo = U.colwise().minCoeff().transpose(), hi = U.colwise().maxCoeff().transpose();
  const double size = std::max((hi - lo).maxCoeff(), 1e-300);
  const int g = std::max(1, std::min(4096, int(std::sqrt(double(nf)))));
  const double cell = size / g * (1 + 1e-9);
  std::vector<std::vector<std::int32_t>> grid(static_cast<std::size_t>(g) * static_cast<std::size_t>(g));
  auto cellOf = [&](double x, double lo0) { return std::min(g - 1, std::max(0, int((x - lo0) / cell))); };
  for (Eigen::Index f = 0; f < nf; ++f) {
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (int k = 0; k < 3; ++k) {
      x0 = std::min(x0, U(Fi(f, k), 0));
      x1 = std::max(x1, U(Fi(f, k), 0));
      y0 = std::min(y0, U(Fi(f, k), 1));
      y1 = std::max(y1, U(Fi(f, k), 1));
    }
    for (int cy = cellOf(y0, lo.y()); cy <= cellOf(y1, lo.y()); ++cy)
      for (int cx = cellOf(x0, lo.x()); cx <= cellOf(x1, lo.x()); ++cx)
        grid[std::size_t(cy) * std::size_t(g) + std::size_t(cx)].push_back(std::int32_t(f));
  }
  std::vector<char> bad(std::size_t(nf), 0);
  const double eps = 1e-12 * size;
  for (const auto& list : grid)
    for (std::size_t i = 0; i < list.size(); ++i)
      for (std::size_t j = i + 1; j < list.size(); ++j) {
        const std::int32_t a = list[i], b = list[j];
        if (bad[std::size_t(a)] && bad[std::size_t(b)]) continue;
        Eigen::Vector2d ta[3], tb[3];
        for (int k = 0; k < 3; ++k) {
          ta[k] = U.row(Fi(a, k)).transpose();
          tb[k] = U.row(Fi(b, k)).transpose();
        }
        if (detail::paramTrianglesOverlap(ta, tb, eps)) bad[std::size_t(a)] = bad[std::size_t(b)] = 1;
      }
  std::size_t n = 0;
  for (char c : bad) n += c ? 1 : 0;
  return n;
}

namespace detail {

// tan(theta / 2) of the angle between a and b, without trigonometry: |a x b| / (|a| |b| + a.b).
inline double paramHalfAngleTan(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double s = a.cross(b).norm(), c = a.norm() * b.norm() + a.dot(b);
  return c > 1e-300 ? s / c : std::numeric_limits<double>::infinity();
}

// Floater's mean-value embedding (Floater 2003): the outer loop on the unit circle by arc length,
// every other used vertex the mean-value combination of its neighbours. Each hole is first closed
// by a fan to a virtual vertex at the loop's centroid, so every remaining vertex has a full ring;
// with positive weights and a strictly convex boundary the layout is then one-to-one (Tutte,
// Floater). Returns the raw layout (counter-clockwise, unit circle).
inline Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> paramMeanValueLayout(
    const PointMatrix<double>& V, const TriangleMatrix& F, const std::vector<std::vector<std::int32_t>>& loops,
    const std::vector<char>& used, const std::string& what) {
  const Eigen::Index nv = V.rows(), nf = F.rows();
  const Eigen::Index nh = Eigen::Index(loops.size()) - 1;
  PointMatrix<double> P(nv + nh, 3);
  P.topRows(nv) = V;
  std::vector<std::array<std::int32_t, 3>> tris;
  tris.reserve(std::size_t(nf));
  for (Eigen::Index f = 0; f < nf; ++f) tris.push_back({{F(f, 0), F(f, 1), F(f, 2)}});
  for (Eigen::Index h = 0; h < nh; ++h) {
    const auto& loop = loops[std::size_t(h + 1)];
    Eigen::RowVector3d c = Eigen::RowVector3d::Zero();
    for (const std::int32_t v : loop) c += V.row(v);
    P.row(nv + h) = c / double(loop.size());
    for (std::size_t i = 0; i < loop.size(); ++i)
      tris.push_back({{loop[(i + 1) % loop.size()], loop[i], std::int32_t(nv + h)}});
  }
  const Eigen::Index n = nv + nh;
  // Fixed outer loop: angle proportional to arc length (each edge at least 1e-6 of the mean, so
  // coincident boundary points still get distinct positions on the circle).
  const auto& outer = loops.front();
  const std::size_t nb = outer.size();
  std::vector<double> len(nb);
  double total = 0;
  for (std::size_t i = 0; i < nb; ++i) total += len[i] = (V.row(outer[(i + 1) % nb]) - V.row(outer[i])).norm();
  const double floorLen = 1e-6 * total / double(nb);
  total = 0;
  for (double& l : len) total += l = std::max(l, floorLen);
  std::vector<std::int32_t> unk(std::size_t(n), -1);
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> U = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>::Zero(n, 2);
  std::vector<char> fixed(std::size_t(n), 0);
  double arc = 0;
  for (std::size_t i = 0; i < nb; ++i) {
    const double t = 2 * M_PI * arc / total;
    U.row(outer[i]) << std::cos(t), std::sin(t);
    fixed[std::size_t(outer[i])] = 1;
    arc += len[i];
  }
  std::int32_t nu = 0;
  for (Eigen::Index v = 0; v < n; ++v)
    if ((v >= nv || used[std::size_t(v)]) && !fixed[std::size_t(v)]) unk[std::size_t(v)] = nu++;
  // Mean-value weights w_ij = (tan(a/2) + tan(b/2)) / |p_j - p_i|, gathered per corner; a
  // degenerate corner (zero edge or a straight angle) makes its vertex fall back to uniform
  // weights, which keeps every weight positive.
  std::vector<std::vector<std::pair<std::int32_t, double>>> ring(static_cast<std::size_t>(n));
  std::vector<char> uniform(std::size_t(n), 0);
  for (const auto& t : tris)
    for (int k = 0; k < 3; ++k) {
      const std::int32_t i = t[std::size_t(k)], j = t[std::size_t((k + 1) % 3)], l = t[std::size_t((k + 2) % 3)];
      if (unk[std::size_t(i)] < 0) continue;
      const Eigen::Vector3d a = (P.row(j) - P.row(i)).transpose(), b = (P.row(l) - P.row(i)).transpose();
      const double ht = paramHalfAngleTan(a, b), la = a.norm(), lb = b.norm();
      const double wa = ht / la, wb = ht / lb;
      if (!(std::isfinite(wa) && std::isfinite(wb) && ht > 0)) uniform[std::size_t(i)] = 1;
      ring[std::size_t(i)].emplace_back(j, std::isfinite(wa) ? wa : 0.0);
      ring[std::size_t(i)].emplace_back(l, std::isfinite(wb) ? wb : 0.0);
    }
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(nu, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::int32_t r = unk[std::size_t(i)];
    if (r < 0) continue;
    auto& nbrs = ring[std::size_t(i)];
    if (uniform[std::size_t(i)])
      for (auto& e : nbrs) e.second = 1.0;
    double sum = 0;
    for (const auto& e : nbrs) sum += e.second;
    if (!(sum > 0)) throw NumericalError(what + ": mean-value weights of vertex " + std::to_string(i) + " vanish");
    trip.emplace_back(r, r, sum);
    for (const auto& e : nbrs) {
      if (unk[std::size_t(e.first)] >= 0)
        trip.emplace_back(r, unk[std::size_t(e.first)], -e.second);
      else
        rhs.row(r) += e.second * U.row(e.first);
    }
  }
  if (nu > 0) {
    Eigen::SparseMatrix<double> A(nu, nu);
    A.setFromTriplets(trip.begin(), trip.end());
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
    lu.compute(A);
    if (lu.info() != Eigen::Success) throw NumericalError(what + ": the mean-value system could not be factorised");
    const Eigen::MatrixXd x = lu.solve(rhs);
    if (lu.info() != Eigen::Success || !x.allFinite()) throw NumericalError(what + ": the mean-value solve failed");
    for (Eigen::Index v = 0; v < n; ++v)
      if (unk[std::size_t(v)] >= 0) U.row(v) = x.row(unk[std::size_t(v)]);
  }
  // Counter-clockwise: mirror if the real triangles come out clockwise on the whole.
  double signedArea = 0;
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Eigen::Vector2d a = U.row(F(f, 0)).transpose(), b = U.row(F(f, 1)).transpose(), c = U.row(F(f, 2)).transpose();
    signedArea += (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
  }
  if (signedArea < 0) U.col(0) = -U.col(0);
  return U.topRows(nv);
}

// Rotates the raw layout as `orientation` asks and scales it uniformly into [0, 1]^2.
inline void paramOrientAndNormalise(const PointMatrix<double>& V, const std::vector<char>& used, LSCMOrientation orientation,
                                    Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>& U) {
  const Eigen::Index nv = V.rows();
  if (orientation == LSCMOrientation::WorldXY) {
    // The 2D rotation that best maps the layout onto the vertices' world (x, y) (Procrustes).
    Eigen::Vector2d cu = Eigen::Vector2d::Zero(), cx = Eigen::Vector2d::Zero();
    double n = 0;
    for (Eigen::Index v = 0; v < nv; ++v)
      if (used[std::size_t(v)]) {
        cu += U.row(v).transpose();
        cx += V.row(v).head<2>().transpose();
        n += 1;
      }
    cu /= n;
    cx /= n;
    double sdot = 0, scross = 0, norm = 0;
    for (Eigen::Index v = 0; v < nv; ++v)
      if (used[std::size_t(v)]) {
        const Eigen::Vector2d a = U.row(v).transpose() - cu, b = V.row(v).head<2>().transpose() - cx;
        sdot += a.dot(b);
        scross += a.x() * b.y() - a.y() * b.x();
        norm += a.norm() * b.norm();
      }
    if (std::hypot(sdot, scross) > 1e-6 * norm) {
      const double th = std::atan2(scross, sdot), c = std::cos(th), sn = std::sin(th);
      for (Eigen::Index v = 0; v < nv; ++v) {
        const double x = U(v, 0), y = U(v, 1);
        U(v, 0) = c * x - sn * y;
        U(v, 1) = sn * x + c * y;
      }
    }
  }
  // Normalise into [0, 1]^2: uniform scale, translation only.
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (Eigen::Index v = 0; v < nv; ++v)
    if (used[std::size_t(v)]) {
      lo = lo.cwiseMin(U.row(v).transpose());
      hi = hi.cwiseMax(U.row(v).transpose());
    }
  const Eigen::Vector2d ext = hi - lo;
  const double s = 1.0 / std::max(ext.maxCoeff(), 1e-300);
  const Eigen::Vector2d pad = 0.5 * (Eigen::Vector2d::Ones() - ext * s);
  for (Eigen::Index v = 0; v < nv; ++v)
    if (used[std::size_t(v)])
      U.row(v) = ((U.row(v).transpose() - lo) * s + pad).cwiseMax(0.0).cwiseMin(1.0).transpose();
    else
      U.row(v).setZero();
}

inline std::vector<char> paramUsedVertices(Eigen::Index nv, const TriangleMatrix& F) {
  std::vector<char> used(std::size_t(nv), 0);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) used[std::size_t(F(f, k))] = 1;
  return used;
}

}  // namespace detail

/// Least-squares conformal map of a disk-like mesh (V: #V x 3, F: #F x 3) into [0, 1]^2; see the
/// file comment. Sparse normal equations solved by Eigen's SimplicialLDLT. Throws
/// InvalidArgument for meshes that are not disk-like or bad pinned vertices, NumericalError when
/// the factorisation fails (e.g. all triangles degenerate).
template <class DV, class DF>
LSCMResult lscmParameterization(const Eigen::MatrixBase<DV>& V, const Eigen::MatrixBase<DF>& F,
                                const LSCMOptions& options = {}) {
  const std::string what = "lscmParameterization";
  const PointMatrix<double> Vd = validatedPoints(V, what).template cast<double>();
  const TriangleMatrix Fi = validatedTriangles(F, Vd.rows(), what);
  const Eigen::Index nv = Vd.rows(), nf = Fi.rows();
  reportProgress(options.progress, "LSCM check", 0, 3);
  LSCMResult res;
  const auto loops = detail::paramCheckDiskLike(Vd, Fi, res.unreferencedVertices, what);
  res.boundaryLoops = loops.size();
  // Pinned vertices.
  std::int32_t pa = options.pinned[0], pb = options.pinned[1];
  if (pa < 0 && pb < 0) {
    const auto& outer = loops.front();
    auto farthest = [&](std::int32_t from) {
      std::int32_t best = outer.front();
      double bd = -1;
      for (const std::int32_t v : outer) {
        const double d = (Vd.row(v) - Vd.row(from)).squaredNorm();
        if (d > bd) {
          bd = d;
          best = v;
        }
      }
      return best;
    };
    pa = farthest(outer.front());
    pb = farthest(pa);
  } else {
    requireIndexInRange(pa, nv, what + ": pinned vertex 0");
    requireIndexInRange(pb, nv, what + ": pinned vertex 1");
  }
  require(pa != pb && (Vd.row(pa) - Vd.row(pb)).norm() > 0,
          what + ": the pinned vertices must be two distinct points, got " + std::to_string(pa) + " and " + std::to_string(pb));
  // Unknown index of each vertex (pinned and unreferenced ones are not unknowns).
  const std::vector<char> used = detail::paramUsedVertices(nv, Fi);
  require(used[std::size_t(pa)] && used[std::size_t(pb)], what + ": a pinned vertex is not used by any triangle");
  std::vector<std::int32_t> unk(std::size_t(nv), -1);
  std::int32_t nu = 0;
  for (Eigen::Index v = 0; v < nv; ++v)
    if (used[std::size_t(v)] && v != pa && v != pb) unk[std::size_t(v)] = nu++;
  // Pinned at (0, 0) and (L, 0), L the 3D distance, so the solve works at the mesh's own scale.
  const double L = (Vd.row(pa) - Vd.row(pb)).norm();
  auto pinnedUV = [&](std::int32_t v) { return v == pa ? Eigen::Vector2d(0, 0) : Eigen::Vector2d(L, 0); };
  // Rows 2f, 2f+1: real and imaginary part of w_f sum_j W_j U_j / sqrt(A_f), W_j = z_k - z_l.
  // w_f = 1 (plain LSCM); triangles that come out flipped (folds of the surface, e.g. the corners
  // of a closed mouth) get their weight and their neighbours' raised and the system is solved
  // again, up to options.flipRepairRounds times.
  std::vector<Eigen::Vector2d> frames(static_cast<std::size_t>(3 * nf));
  std::vector<double> areas(static_cast<std::size_t>(nf));
  for (Eigen::Index f = 0; f < nf; ++f) detail::paramLocalFrame(Vd, Fi, f, &frames[std::size_t(3 * f)], areas[std::size_t(f)]);
  std::vector<double> weight(static_cast<std::size_t>(nf), 1.0);
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> U = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>::Zero(nv, 2);
  std::vector<std::int32_t> vfOff, vfList;  // vertex -> faces, built on the first repair
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> bestU;
  std::size_t bestFlipped = 0;
  int stale = 0;
  double maxWeight = 1;
  for (int round = 0;; ++round) {
    reportProgress(options.progress, "LSCM assemble", 1, 3);
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(std::size_t(nf) * 12);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(2 * nf);
    for (Eigen::Index f = 0; f < nf; ++f) {
      const Eigen::Vector2d* z = &frames[std::size_t(3 * f)];
      const double area = areas[std::size_t(f)];
      if (!(area > 0)) continue;  // degenerate triangles carry no angle information
      const double w = weight[std::size_t(f)] / std::sqrt(area);
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector2d W = (z[(j + 1) % 3] - z[(j + 2) % 3]) * w;
        const std::int32_t v = Fi(f, j);
        const Eigen::Index re = 2 * f, im = 2 * f + 1;
        if (unk[std::size_t(v)] >= 0) {
          const Eigen::Index cu = 2 * Eigen::Index(unk[std::size_t(v)]), cv = cu + 1;
          trip.emplace_back(re, cu, W.x());
          trip.emplace_back(re, cv, -W.y());
          trip.emplace_back(im, cu, W.y());
          trip.emplace_back(im, cv, W.x());
        } else {
          const Eigen::Vector2d p = pinnedUV(v);
          rhs(re) -= W.x() * p.x() - W.y() * p.y();
          rhs(im) -= W.y() * p.x() + W.x() * p.y();
        }
      }
    }
    Eigen::SparseMatrix<double> A(2 * nf, 2 * Eigen::Index(nu));
    A.setFromTriplets(trip.begin(), trip.end());
    const Eigen::SparseMatrix<double> AtA = A.transpose() * A;
    const Eigen::VectorXd Atb = A.transpose() * rhs;
    reportProgress(options.progress, "LSCM solve", 2, 3);
    if (round == 0) solver.analyzePattern(AtA);
    solver.factorize(AtA);
    if (solver.info() != Eigen::Success)
      throw NumericalError(what + ": the LSCM system could not be factorised (degenerate triangles?)");
    const Eigen::VectorXd x = solver.solve(Atb);
    if (solver.info() != Eigen::Success || !x.allFinite())
      throw NumericalError(what + ": the LSCM solve failed (non-finite result)");
    for (Eigen::Index v = 0; v < nv; ++v) {
      if (!used[std::size_t(v)]) continue;
      if (unk[std::size_t(v)] >= 0)
        U.row(v) << x(2 * unk[std::size_t(v)]), x(2 * unk[std::size_t(v)] + 1);
      else
        U.row(v) = pinnedUV(std::int32_t(v)).transpose();
    }
    std::vector<std::int32_t> flippedFaces;
    for (Eigen::Index f = 0; f < nf; ++f) {
      if (!(areas[std::size_t(f)] > 0)) continue;
      const Eigen::Vector2d a = U.row(Fi(f, 0)).transpose(), b = U.row(Fi(f, 1)).transpose(), c = U.row(Fi(f, 2)).transpose();
      if (!((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x() > 0)) flippedFaces.push_back(std::int32_t(f));
    }
    // Keep the layout with the fewest flipped triangles; stop when three rounds in a row do not
    // improve on it (repair cannot unfold every layout) or the weights grow too uneven.
    if (round == 0 || flippedFaces.size() < bestFlipped) {
      bestFlipped = flippedFaces.size();
      bestU = U;
      res.repairRounds = round;
      stale = 0;
    } else {
      ++stale;
    }
    if (flippedFaces.empty() || round >= options.flipRepairRounds || stale >= 3 || maxWeight > 1e6) break;
    if (vfOff.empty()) {
      vfOff.assign(std::size_t(nv) + 1, 0);
      for (Eigen::Index f = 0; f < nf; ++f)
        for (int k = 0; k < 3; ++k) ++vfOff[std::size_t(Fi(f, k)) + 1];
      for (Eigen::Index v = 0; v < nv; ++v) vfOff[std::size_t(v) + 1] += vfOff[std::size_t(v)];
      vfList.resize(std::size_t(vfOff.back()));
      std::vector<std::int32_t> fill(vfOff.begin(), vfOff.end() - 1);
      for (Eigen::Index f = 0; f < nf; ++f)
        for (int k = 0; k < 3; ++k) vfList[std::size_t(fill[std::size_t(Fi(f, k))]++)] = std::int32_t(f);
    }
    for (const std::int32_t f : flippedFaces) {
      weight[std::size_t(f)] *= 4.0;
      maxWeight = std::max(maxWeight, weight[std::size_t(f)]);
      for (int k = 0; k < 3; ++k) {
        const std::int32_t v = Fi(f, k);
        for (std::int32_t j = vfOff[std::size_t(v)]; j < vfOff[std::size_t(v) + 1]; ++j)
          if (vfList[std::size_t(j)] != f) weight[std::size_t(vfList[std::size_t(j)])] *= 1.5;
      }
    }
  }
  U = bestU;
  reportProgress(options.progress, "LSCM solve", 3, 3);
  detail::paramOrientAndNormalise(Vd, used, options.orientation, U);
  res.lscmFlipped = bestFlipped;
  res.lscmOverlapping = countUVOverlaps(Fi, U);
  res.overlapping = res.lscmOverlapping;
  if (options.bijectiveFallback && (res.lscmFlipped > 0 || res.lscmOverlapping > 0)) {
    // LSCM folded: the mean-value embedding is one-to-one by construction. Keep it unless (in
    // floating point, on a nearly degenerate mesh) it is no better.
    Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> M = detail::paramMeanValueLayout(Vd, Fi, loops, used, what);
    detail::paramOrientAndNormalise(Vd, used, options.orientation, M);
    const UVDistortion dm = uvDistortion(Vd, Fi, M);
    const std::size_t om = countUVOverlaps(Fi, M);
    if (dm.flipped + om < res.lscmFlipped + res.lscmOverlapping) {
      U = M;
      res.method = UVMethod::MeanValue;
      res.overlapping = om;
    }
  }
  res.uv = U;
  res.pinned = {{pa, pb}};
  res.distortion = uvDistortion(Vd, Fi, U);
  return res;
}

/// Floater's mean-value embedding of a disk-like mesh into [0, 1]^2: the outer boundary loop on a
/// circle (by arc length), holes closed by virtual fans, every other vertex the mean-value
/// combination of its neighbours (one sparse LU solve). One-to-one by construction (convex
/// boundary, positive weights), but not conformal: use it when LSCM folds (lscmParameterization
/// does so itself unless told not to). Only `orientation` and `progress` of the options apply;
/// the result's `method` is MeanValue, `pinned` and `repairRounds` are unused.
template <class DV, class DF>
LSCMResult meanValueParameterization(const Eigen::MatrixBase<DV>& V, const Eigen::MatrixBase<DF>& F,
                                     const LSCMOptions& options = {}) {
  const std::string what = "meanValueParameterization";
  const PointMatrix<double> Vd = validatedPoints(V, what).template cast<double>();
  const TriangleMatrix Fi = validatedTriangles(F, Vd.rows(), what);
  reportProgress(options.progress, "mean-value check", 0, 2);
  LSCMResult res;
  const auto loops = detail::paramCheckDiskLike(Vd, Fi, res.unreferencedVertices, what);
  res.boundaryLoops = loops.size();
  const std::vector<char> used = detail::paramUsedVertices(Vd.rows(), Fi);
  reportProgress(options.progress, "mean-value solve", 1, 2);
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> U = detail::paramMeanValueLayout(Vd, Fi, loops, used, what);
  detail::paramOrientAndNormalise(Vd, used, options.orientation, U);
  reportProgress(options.progress, "mean-value solve", 2, 2);
  res.uv = U;
  res.method = UVMethod::MeanValue;
  res.distortion = uvDistortion(Vd, Fi, U);
  res.overlapping = countUVOverlaps(Fi, U);
  return res;
}

/// The same for any adapted mesh.
template <class M, std::enable_if_t<!is_eigen_dense_v<M>, int> = 0>
LSCMResult lscmParameterization(const M& mesh, const LSCMOptions& options = {}) {
  const auto V = validatedVertices(mesh, "lscmParameterization");
  const auto F = validatedFaces(mesh, std::size_t(V.rows()), "lscmParameterization");
  return lscmParameterization(V, F, options);
}

/// The same for any adapted mesh.
template <class M, std::enable_if_t<!is_eigen_dense_v<M>, int> = 0>
LSCMResult meanValueParameterization(const M& mesh, const LSCMOptions& options = {}) {
  const auto V = validatedVertices(mesh, "meanValueParameterization");
  const auto F = validatedFaces(mesh, std::size_t(V.rows()), "meanValueParameterization");
  return meanValueParameterization(V, F, options);
}

}  // namespace morphage
