/// \file surface_sampling.hpp
/// Uniform random points on a mesh surface: a face is drawn with probability proportional to its
/// area, then a point uniformly inside it. Deterministic for a seed on every platform
/// (morphage::Random), independent of thread count (runs serially: O(#F + N log #F)).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "morphage/core/random.hpp"
#include "morphage/geometry/mesh_arrays.hpp"

namespace morphage {

/// N samples on a surface.
template <class S>
struct SurfaceSamples {
  PointMatrix<S> points;  ///< N by 3 positions
  /// N by 3 barycentric weights (w0, w1, w2) of the face's corners: points.row(i) =
  /// sum_k barycentric(i,k) * V(F(faces(i), k)).
  Eigen::Matrix<S, Eigen::Dynamic, 3, Eigen::RowMajor> barycentric;
  IndexVector faces;  ///< N face indices
};

/// Draws `count` points uniformly by area from `mesh` using `rng` (advanced by 3 draws per
/// sample). Zero-area faces are never chosen. Throws InvalidArgument when count > 0 and the
/// surface has no area, or for bad indices/non-finite vertices.
template <class M>
SurfaceSamples<mesh_scalar_t<M>> sampleSurface(const M& mesh, std::size_t count, Random& rng) {
  using S = mesh_scalar_t<M>;
  const auto V = validatedVertices(mesh, "sampleSurface");
  const auto F = validatedFaces(mesh, std::size_t(V.rows()), "sampleSurface");
  // Cumulative areas in double so the CDF of a float mesh with many faces stays monotone/exact.
  std::vector<double> cdf(std::size_t(F.rows()));
  double total = 0.0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)).transpose().template cast<double>();
    const Eigen::Vector3d b = V.row(F(f, 1)).transpose().template cast<double>();
    const Eigen::Vector3d c = V.row(F(f, 2)).transpose().template cast<double>();
    total += 0.5 * (b - a).cross(c - a).norm();
    cdf[std::size_t(f)] = total;
  }
  if (count > 0 && !(total > 0.0))
    throw InvalidArgument("sampleSurface: the mesh has zero surface area (" + std::to_string(F.rows()) +
                          " faces), cannot draw " + std::to_string(count) + " samples");
  SurfaceSamples<S> out;
  out.points.resize(Eigen::Index(count), 3);
  out.barycentric.resize(Eigen::Index(count), 3);
  out.faces.resize(Eigen::Index(count));
  for (std::size_t i = 0; i < count; ++i) {
    const double u = rng.uniform() * total;
    // First face whose cumulative area exceeds u: zero-area faces (equal cdf) are skipped.
    auto it = std::upper_bound(cdf.begin(), cdf.end(), u);
    if (it == cdf.end()) --it;
    const Eigen::Index f = Eigen::Index(it - cdf.begin());
    // Uniform in a triangle: sqrt warp of one uniform (Osada et al. 2002).
    const double r1 = std::sqrt(rng.uniform()), r2 = rng.uniform();
    const double w0 = 1.0 - r1, w1 = r1 * (1.0 - r2), w2 = r1 * r2;
    const Eigen::Index r = Eigen::Index(i);
    out.faces(r) = std::int32_t(f);
    out.barycentric.row(r) << S(w0), S(w1), S(w2);
    const Eigen::Vector3d p = w0 * V.row(F(f, 0)).transpose().template cast<double>() +
                              w1 * V.row(F(f, 1)).transpose().template cast<double>() +
                              w2 * V.row(F(f, 2)).transpose().template cast<double>();
    out.points.row(r) = p.cast<S>().transpose();
  }
  return out;
}

/// As above with a fresh generator seeded by `seed`.
template <class M>
SurfaceSamples<mesh_scalar_t<M>> sampleSurface(const M& mesh, std::size_t count, std::uint64_t seed) {
  Random rng(seed);
  return sampleSurface(mesh, count, rng);
}

}  // namespace morphage
