// LSCM parameterization: planar disks are reproduced up to a similarity (closed form); a sphere
// cap and a cap with a hole map without flips or overlaps (checked by brute-force point sampling,
// independent of the header's grid test) and with near-conformal triangles (singular values by
// Eigen's JacobiSVD, independent of the header's closed form); non-disk meshes are rejected.
#include <catch2/catch.hpp>

#include <Eigen/SVD>
#include <morphage/geometry/parameterization.hpp>
#include <morphage/io/mesh_io.hpp>

#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "support/test_support.hpp"

namespace {

using ParamTestV = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using ParamTestF = Eigen::Matrix<std::int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;
using ParamTestUV = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

// Ring triangulation of the disk of radius `radius` in the xy plane: ring k has 6k vertices at
// radius k / K; rings below `firstRing` are left out (a hole). Counter-clockwise seen from +z.
void paramTestDisk(int K, double radius, int firstRing, ParamTestV& V, ParamTestF& F) {
  std::vector<Eigen::Vector3d> pts;
  std::vector<std::vector<std::int32_t>> ring(std::size_t(K) + 1);
  for (int k = firstRing; k <= K; ++k) {
    const int n = k == 0 ? 1 : 6 * k;
    const double r = radius * k / K, phase = 0.37 * k;  // phase: rings not aligned
    for (int j = 0; j < n; ++j) {
      const double a = phase + 2 * M_PI * j / n;
      ring[std::size_t(k)].push_back(std::int32_t(pts.size()));
      pts.emplace_back(r * std::cos(a), r * std::sin(a), 0);
    }
  }
  std::vector<Eigen::Vector3i> tris;
  for (int k = std::max(1, firstRing + 1); k <= K; ++k) {
    const auto& in = ring[std::size_t(k - 1)];
    const auto& out = ring[std::size_t(k)];
    if (in.size() == 1) {
      for (std::size_t o = 0; o < out.size(); ++o) tris.emplace_back(in[0], out[o], out[(o + 1) % out.size()]);
      continue;
    }
    const double pin = 0.37 * (k - 1), pout = 0.37 * k;
    auto angIn = [&](std::size_t i) { return pin + 2 * M_PI * double(i) / double(in.size()); };
    auto angOut = [&](std::size_t o) { return pout + 2 * M_PI * double(o) / double(out.size()); };
    // Start the outer walk at the outer vertex nearest in angle to inner vertex 0.
    std::size_t o0 = 0;
    double best = 1e9;
    for (std::size_t o = 0; o < out.size(); ++o) {
      const double d = std::abs(std::remainder(angOut(o) - angIn(0), 2 * M_PI));
      if (d < best) {
        best = d;
        o0 = o;
      }
    }
    std::size_t i = 0, o = 0;
    while (i < in.size() || o < out.size()) {
      const double nextIn = angIn(0) + 2 * M_PI * double(i + 1) / double(in.size());
      const double nextOut = angIn(0) + std::remainder(angOut(o0) - angIn(0), 2 * M_PI) +
                             2 * M_PI * double(o + 1) / double(out.size());
      const bool advanceOuter = o < out.size() && (i == in.size() || nextOut <= nextIn);
      if (advanceOuter) {
        tris.emplace_back(in[i % in.size()], out[(o0 + o) % out.size()], out[(o0 + o + 1) % out.size()]);
        ++o;
      } else {
        tris.emplace_back(in[i % in.size()], out[(o0 + o) % out.size()], in[(i + 1) % in.size()]);
        ++i;
      }
    }
  }
  V.resize(Eigen::Index(pts.size()), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) V.row(Eigen::Index(i)) = pts[i].transpose();
  F.resize(Eigen::Index(tris.size()), 3);
  for (std::size_t i = 0; i < tris.size(); ++i) F.row(Eigen::Index(i)) = tris[i].transpose().cast<std::int32_t>();
}

// Inverse stereographic projection onto the unit sphere (the disk of radius tan(theta/2) maps to
// the cap of polar angle theta around +z).
ParamTestV paramTestToSphere(const ParamTestV& D) {
  ParamTestV S(D.rows(), 3);
  for (Eigen::Index i = 0; i < D.rows(); ++i) {
    const double x = D(i, 0), y = D(i, 1), r2 = x * x + y * y, d = 1 + r2;
    S.row(i) << 2 * x / d, 2 * y / d, (1 - r2) / d;
  }
  return S;
}

struct ParamTestCheck {
  std::size_t flipped = 0, overlappingPoints = 0;
  double meanConformal = 0;
};

ParamTestCheck paramTestIndependent(const ParamTestV& V, const ParamTestF& F, const ParamTestUV& UV) {
  ParamTestCheck c;
  const Eigen::Index nf = F.rows();
  double wsum = 0;
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Eigen::Vector2d a = UV.row(F(f, 0)).transpose(), b = UV.row(F(f, 1)).transpose(), d = UV.row(F(f, 2)).transpose();
    const double su = (b - a).x() * (d - a).y() - (b - a).y() * (d - a).x();
    if (!(su > 0)) ++c.flipped;
    Eigen::Matrix<double, 3, 2> E;
    E.col(0) = (V.row(F(f, 1)) - V.row(F(f, 0))).transpose();
    E.col(1) = (V.row(F(f, 2)) - V.row(F(f, 0))).transpose();
    Eigen::Matrix2d U;
    U.col(0) = b - a;
    U.col(1) = d - a;
    const Eigen::Matrix<double, 2, 3> J = U * (E.transpose() * E).inverse() * E.transpose();
    const Eigen::Vector2d sv = Eigen::JacobiSVD<Eigen::Matrix<double, 2, 3>>(J).singularValues();
    const double area = 0.5 * E.col(0).cross(E.col(1)).norm();
    c.meanConformal += area * sv(0) / sv(1);
    wsum += area;
  }
  c.meanConformal /= wsum;
  // Brute force: sample points strictly inside each UV triangle and count the triangles that
  // contain each point in their interior.
  const double w[4][3] = {{1.0 / 3, 1.0 / 3, 1.0 / 3}, {0.8, 0.1, 0.1}, {0.1, 0.8, 0.1}, {0.1, 0.1, 0.8}};
  for (Eigen::Index f = 0; f < nf; ++f)
    for (const auto& ww : w) {
      const Eigen::Vector2d p = ww[0] * UV.row(F(f, 0)).transpose() + ww[1] * UV.row(F(f, 1)).transpose() +
                                ww[2] * UV.row(F(f, 2)).transpose();
      int inside = 0;
      for (Eigen::Index g = 0; g < nf; ++g) {
        const Eigen::Vector2d a = UV.row(F(g, 0)).transpose(), b = UV.row(F(g, 1)).transpose(),
                              d = UV.row(F(g, 2)).transpose();
        auto cr = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v, const Eigen::Vector2d& q) {
          return (v - u).x() * (q - u).y() - (v - u).y() * (q - u).x();
        };
        const double c0 = cr(a, b, p), c1 = cr(b, d, p), c2 = cr(d, a, p);
        const double tol = 1e-14;
        if ((c0 > tol && c1 > tol && c2 > tol) || (c0 < -tol && c1 < -tol && c2 < -tol)) ++inside;
      }
      if (inside != 1) ++c.overlappingPoints;
    }
  return c;
}

// Least-squares similarity UV = s R (x, y) + t (no mirror) from the plane of orthonormal axes ex,
// ey, in the plane's own 2D coordinates; checks the residual is below 1e-9.
Eigen::Vector4d paramTestSimilarity(const ParamTestV& V, const ParamTestUV& uv, const Eigen::Vector3d& ex,
                                    const Eigen::Vector3d& ey) {
  Eigen::MatrixXd A(2 * V.rows(), 4);
  Eigen::VectorXd b(2 * V.rows());
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const double x = V.row(i).dot(ex), y = V.row(i).dot(ey);
    A.row(2 * i) << x, -y, 1, 0;
    A.row(2 * i + 1) << y, x, 0, 1;
    b(2 * i) = uv(i, 0);
    b(2 * i + 1) = uv(i, 1);
  }
  const Eigen::Vector4d sim = A.colPivHouseholderQr().solve(b);
  CHECK((A * sim - b).cwiseAbs().maxCoeff() < 1e-9);
  return sim;
}

}  // namespace

TEST_CASE("LSCM reproduces a planar disk up to a similarity", "[geometry][parameterization]") {
  ParamTestV V;
  ParamTestF F;
  paramTestDisk(8, 2.0, 0, V, F);
  V.col(2) = 0.3 * V.col(0) - 0.2 * V.col(1);  // a tilted plane: still isometric to a planar disk
  const auto res = morphage::lscmParameterization(V, F);
  REQUIRE(res.uv.rows() == V.rows());
  CHECK(res.boundaryLoops == 1);
  CHECK(res.distortion.flipped == 0);
  CHECK(res.overlapping == 0);
  CHECK(res.distortion.maxConformal < 1 + 1e-8);
  // Fit UV = s R (x, y) + t on the plane's own 2D coordinates and check the residual.
  const Eigen::Vector3d ex = Eigen::Vector3d(1, 0, 0.3).normalized();
  const Eigen::Vector3d ey = (Eigen::Vector3d(1, 0, 0.3).cross(Eigen::Vector3d(0, 1, -0.2))).normalized().cross(ex);
  const Eigen::Vector4d sim = paramTestSimilarity(V, res.uv, ex, ey);
  // Normalised into [0, 1]^2 with the longer side spanning it.
  CHECK(res.uv.minCoeff() >= 0);
  CHECK(res.uv.maxCoeff() <= 1);
  const Eigen::Vector2d ext = res.uv.colwise().maxCoeff() - res.uv.colwise().minCoeff();
  CHECK(ext.maxCoeff() == Approx(1.0).epsilon(1e-12));
  // Default orientation: u and v follow the plane's world x and y (the similarity is a rotation
  // by less than 30 degrees here: the plane is tilted, so x and y are only approximately kept).
  CHECK(sim(0) > 0);
  CHECK(std::abs(std::atan2(sim(1), sim(0))) < 0.5);
  // PinnedAlongU: the pinned pair lies on the same v, first at smaller u.
  morphage::LSCMOptions pinnedU;
  pinnedU.orientation = morphage::LSCMOrientation::PinnedAlongU;
  const auto res2 = morphage::lscmParameterization(V, F, pinnedU);
  CHECK(res2.uv(res2.pinned[0], 1) == Approx(res2.uv(res2.pinned[1], 1)).margin(1e-12));
  CHECK(res2.uv(res2.pinned[0], 0) < res2.uv(res2.pinned[1], 0));
}

TEST_CASE("LSCM of a sphere cap: no flips, no overlaps, near-conformal", "[geometry][parameterization]") {
  ParamTestV D;
  ParamTestF F;
  paramTestDisk(14, std::tan(M_PI / 6), 0, D, F);  // cap of polar angle 60 degrees
  const ParamTestV V = paramTestToSphere(D);
  const auto res = morphage::lscmParameterization(V, F);
  const ParamTestCheck c = paramTestIndependent(V, F, res.uv);
  INFO("mean conformal distortion " << c.meanConformal << " (header: " << res.distortion.meanConformal << ")");
  CHECK(c.flipped == 0);
  CHECK(c.overlappingPoints == 0);
  CHECK(res.distortion.flipped == 0);
  CHECK(res.overlapping == 0);
  CHECK(std::abs(c.meanConformal - 1) < 0.05);
  CHECK(res.distortion.meanConformal == Approx(c.meanConformal).epsilon(1e-9));
  // LSCM is a discrete conformal map: the layout is close to the stereographic disk (a circle).
  CHECK(res.distortion.meanAreaDistortion < 1.5);
}

TEST_CASE("LSCM of a cap with a hole (two boundary loops)", "[geometry][parameterization]") {
  ParamTestV D;
  ParamTestF F;
  paramTestDisk(12, std::tan(M_PI / 5), 4, D, F);
  const ParamTestV V = paramTestToSphere(D);
  const auto res = morphage::lscmParameterization(V, F);
  CHECK(res.boundaryLoops == 2);
  const ParamTestCheck c = paramTestIndependent(V, F, res.uv);
  CHECK(c.flipped == 0);
  CHECK(c.overlappingPoints == 0);
  CHECK(res.overlapping == 0);
  CHECK(std::abs(c.meanConformal - 1) < 0.05);
}

TEST_CASE("countUVOverlaps finds folded and stacked triangles", "[geometry][parameterization]") {
  ParamTestUV UV(6, 2);
  UV << 0, 0, 1, 0, 0, 1, 0.2, 0.2, 1.2, 0.2, 0.2, 1.2;
  ParamTestF F(2, 3);
  F << 0, 1, 2, 3, 4, 5;
  CHECK(morphage::countUVOverlaps(F, UV) == 2);
  UV.row(3) << 2, 2;
  UV.row(4) << 3, 2;
  UV.row(5) << 2, 3;
  CHECK(morphage::countUVOverlaps(F, UV) == 0);
  // Two triangles sharing an edge, one folded over onto the other.
  ParamTestUV U2(4, 2);
  U2 << 0, 0, 1, 0, 0, 1, 0.3, 0.3;
  ParamTestF F2(2, 3);
  F2 << 0, 1, 2, 1, 2, 3;  // 3 lies on the same side as 0: fold
  CHECK(morphage::countUVOverlaps(F2, U2) == 2);
  U2.row(3) << 1, 1;
  CHECK(morphage::countUVOverlaps(F2, U2) == 0);
}

TEST_CASE("LSCM rejects meshes that are not disk-like", "[geometry][parameterization]") {
  // Closed: an octahedron.
  ParamTestV O(6, 3);
  O << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  ParamTestF OF(8, 3);
  OF << 0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5;
  CHECK_THROWS_WITH(morphage::lscmParameterization(O, OF), Catch::Contains("closed"));
  // Two components.
  ParamTestV V;
  ParamTestF F;
  paramTestDisk(3, 1.0, 0, V, F);
  ParamTestV V2(2 * V.rows(), 3);
  V2 << V, (V.rowwise() + Eigen::RowVector3d(5, 0, 0));
  ParamTestF F2(2 * F.rows(), 3);
  F2 << F, (F.array() + std::int32_t(V.rows())).matrix();
  CHECK_THROWS_WITH(morphage::lscmParameterization(V2, F2), Catch::Contains("more than one connected component"));
  // Non-manifold edge: a third triangle on edge (0, 1).
  ParamTestV N(5, 3);
  N << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1;
  ParamTestF NF(3, 3);
  NF << 0, 1, 2, 1, 0, 3, 0, 1, 4;
  CHECK_THROWS_WITH(morphage::lscmParameterization(N, NF), Catch::Contains("non-manifold edge (0, 1)"));
  // Non-manifold vertex: two triangles touching at vertex 0 only (a bow tie).
  ParamTestV B(5, 3);
  B << 0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 0, 0, -1, -1, 0;
  ParamTestF BF(2, 3);
  BF << 0, 1, 2, 0, 3, 4;
  CHECK_THROWS_WITH(morphage::lscmParameterization(B, BF), Catch::Contains("non-manifold vertex 0"));
  // Inconsistent orientation.
  ParamTestF FI = F;
  std::swap(FI(3, 1), FI(3, 2));
  CHECK_THROWS_WITH(morphage::lscmParameterization(V, FI), Catch::Contains("opposite orientations"));
  // Genus 1: a torus with one triangle removed.
  const int n = 8, m = 6;
  ParamTestV T(n * m, 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double a = 2 * M_PI * i / n, b = 2 * M_PI * j / m;
      T.row(i * m + j) << (2 + std::cos(b)) * std::cos(a), (2 + std::cos(b)) * std::sin(a), std::sin(b);
    }
  ParamTestF TF(2 * n * m - 1, 3);
  Eigen::Index r = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const int a = i * m + j, b = ((i + 1) % n) * m + j, c = ((i + 1) % n) * m + (j + 1) % m, d = i * m + (j + 1) % m;
      if (r < TF.rows()) TF.row(r++) << a, b, c;
      if (r < TF.rows()) TF.row(r++) << a, c, d;
    }
  CHECK_THROWS_WITH(morphage::lscmParameterization(T, TF), Catch::Contains("genus 1"));
  // Bad pinned vertices.
  morphage::LSCMOptions opt;
  opt.pinned = {{2, 2}};
  CHECK_THROWS_WITH(morphage::lscmParameterization(V, F, opt), Catch::Contains("pinned"));
}

TEST_CASE("LSCM on the canonical face", "[geometry][parameterization]") {
  const auto mesh = morphage::readMesh<double>(morphage_test::dataPath("canonical_face.obj"));
  const auto res = morphage::lscmParameterization(mesh);
  INFO("canonical face: " << mesh.numVertices() << " vertices, " << res.boundaryLoops << " boundary loops, mean "
                          << res.distortion.meanConformal << ", max " << res.distortion.maxConformal << ", area "
                          << res.distortion.meanAreaDistortion);
  CHECK(res.distortion.flipped == 0);
  CHECK(res.overlapping == 0);
  CHECK(res.distortion.meanConformal < 1.1);
  const ParamTestCheck c = paramTestIndependent(mesh.vertices, mesh.faces, res.uv);
  CHECK(c.flipped == 0);
  CHECK(c.overlappingPoints == 0);
  // Plain LSCM flips the two triangles at the mouth corners, where the surface folds back.
  morphage::LSCMOptions plain;
  plain.flipRepairRounds = 0;
  plain.bijectiveFallback = false;
  const auto raw = morphage::lscmParameterization(mesh, plain);
  CHECK(raw.distortion.flipped == 2);
  CHECK(paramTestIndependent(mesh.vertices, mesh.faces, raw.uv).flipped == 2);
  WARN("canonical face: repair rounds " << res.repairRounds << ", " << mesh.numVertices() << " vertices, " << res.boundaryLoops << " boundary loops, mean conformal "
                          << res.distortion.meanConformal << ", max " << res.distortion.maxConformal
                          << ", mean area distortion " << res.distortion.meanAreaDistortion);
}

TEST_CASE("Mean-value embedding reproduces a planar disk whose boundary lies on a circle", "[geometry][parameterization]") {
  // Mean-value coordinates reproduce linear functions in the plane, and the outer ring of
  // paramTestDisk is evenly spaced on a circle (equal chords, so arc-length placement puts it
  // where it is): the embedding must be the input up to a similarity. (The disk lies in a plane
  // through the z axis, so that its boundary stays a circle.)
  ParamTestV V;
  ParamTestF F;
  paramTestDisk(8, 2.0, 0, V, F);
  const Eigen::Vector3d ex = Eigen::Vector3d(1, 0, 0), ey = Eigen::Vector3d(0, 0.6, 0.8);
  V = (V.leftCols<2>() * (Eigen::Matrix<double, 2, 3>() << ex.transpose(), ey.transpose()).finished()).eval();
  const auto res = morphage::meanValueParameterization(V, F);
  CHECK(res.method == morphage::UVMethod::MeanValue);
  CHECK(res.distortion.flipped == 0);
  CHECK(res.overlapping == 0);
  const Eigen::Vector4d sim = paramTestSimilarity(V, res.uv, ex, ey);
  CHECK(sim.head<2>().norm() > 0);
  CHECK(res.distortion.maxConformal < 1 + 1e-8);
}

TEST_CASE("Mean-value embedding is one-to-one on every disk-like mesh at hand", "[geometry][parameterization]") {
  // The claim (convex boundary, positive weights: one-to-one) over holes, a cap beyond the
  // hemisphere (its boundary curls back), a noisy cap, thin slivers and the real meshes; checked
  // by the independent brute-force test.
  std::vector<std::pair<std::string, std::pair<ParamTestV, ParamTestF>>> cases;
  {
    ParamTestV D;
    ParamTestF F;
    paramTestDisk(10, std::tan(M_PI / 5), 3, D, F);
    cases.push_back({"cap with a hole", {paramTestToSphere(D), F}});
    paramTestDisk(10, std::tan(0.47 * M_PI), 0, D, F);  // polar angle 169 degrees
    cases.push_back({"cap of 169 degrees", {paramTestToSphere(D), F}});
    ParamTestV N = paramTestToSphere(D);
    std::mt19937 rng(7);
    std::normal_distribution<double> g(0, 0.01);
    for (Eigen::Index i = 0; i < N.rows(); ++i)
      for (int k = 0; k < 3; ++k) N(i, k) += g(rng);
    cases.push_back({"noisy cap", {N, F}});
    paramTestDisk(10, 1.0, 0, D, F);
    D.col(1) *= 1e-3;  // slivers: a disk squashed 1000:1
    cases.push_back({"squashed disk", {D, F}});
  }
  for (const char* name : {"canonical_face.obj", "cyberware/josie.obj", "cyberware/paul.obj", "cyberware/rikk.obj"}) {
    const auto mesh = morphage::readMesh<double>(morphage_test::dataPath(name));
    cases.push_back({name, {mesh.vertices, mesh.faces}});
  }
  for (const auto& c : cases) {
    INFO(c.first);
    const ParamTestV& V = c.second.first;
    const ParamTestF& F = c.second.second;
    const auto res = morphage::meanValueParameterization(V, F);
    CHECK(res.distortion.flipped == 0);
    CHECK(res.overlapping == 0);
    const ParamTestCheck chk = paramTestIndependent(V, F, res.uv);
    CHECK(chk.flipped == 0);
    CHECK(chk.overlappingPoints == 0);
    CHECK(res.uv.minCoeff() >= 0);
    CHECK(res.uv.maxCoeff() <= 1);
  }
}

TEST_CASE("LSCM falls back to the mean-value embedding where it folds (josie)", "[geometry][parameterization]") {
  const auto mesh = morphage::readMesh<double>(morphage_test::dataPath("cyberware/josie.obj"));
  const auto res = morphage::lscmParameterization(mesh);
  INFO("josie: LSCM " << res.lscmFlipped << " flipped, " << res.lscmOverlapping << " overlapping; kept layout mean conformal "
                      << res.distortion.meanConformal);
  // josie's coarse grid folds back by more than 120 degrees along 24 edges: LSCM overlaps there.
  CHECK(res.lscmFlipped + res.lscmOverlapping > 0);
  CHECK(res.method == morphage::UVMethod::MeanValue);
  CHECK(res.distortion.flipped == 0);
  CHECK(res.overlapping == 0);
  const ParamTestCheck c = paramTestIndependent(mesh.vertices, mesh.faces, res.uv);
  CHECK(c.flipped == 0);
  CHECK(c.overlappingPoints == 0);
  // Without the fallback the folded LSCM layout is kept and reported as such.
  morphage::LSCMOptions noFallback;
  noFallback.bijectiveFallback = false;
  const auto raw = morphage::lscmParameterization(mesh, noFallback);
  CHECK(raw.method == morphage::UVMethod::LSCM);
  CHECK(raw.overlapping == res.lscmOverlapping);
  CHECK(raw.distortion.flipped == res.lscmFlipped);
  // Meshes LSCM maps cleanly keep the LSCM layout.
  const auto paul = morphage::lscmParameterization(morphage::readMesh<double>(morphage_test::dataPath("cyberware/paul.obj")));
  CHECK(paul.method == morphage::UVMethod::LSCM);
  CHECK(paul.overlapping == 0);
}
