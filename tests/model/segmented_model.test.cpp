// SegmentedModel (thesis 3.2): blended segments leave no seam, measured against a no-blend
// baseline; training faces are reproduced.
#include <morphage/model/segmented_model.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "model/model_support.hpp"
#include "support/test_support.hpp"

using modeltest::Random;
using modeltest::RowMatrixd;

namespace {
/// Random smooth z-bump faces (correlation ~6 edges) with in-plane jitter on an nx x ny grid,
/// plus per-vertex noise of the given size (fine detail; 0: none, and no draws for it).
RowMatrixd segmentedBumpFaces(int nx, int ny, int m, std::uint64_t seed, double noise) {
  Random rng(seed);
  RowMatrixd X(m, 3 * nx * ny);
  for (int s = 0; s < m; ++s) {
    std::vector<std::array<double, 4>> bumps;
    for (int b = 0; b < 12; ++b) bumps.push_back({rng.uniform(0, nx), rng.uniform(0, ny), rng.normal(), rng.normal() * 0.2});
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        double z = 0, dx = 0;
        for (const auto& b : bumps) {
          const double r2 = ((i - b[0]) * (i - b[0]) + (j - b[1]) * (j - b[1])) / 36.0;
          z += b[2] * std::exp(-r2);
          dx += b[3] * std::exp(-r2);
        }
        const int v = j * nx + i;
        X(s, 3 * v) = i + dx;
        X(s, 3 * v + 1) = j;
        X(s, 3 * v + 2) = noise > 0 ? z + noise * rng.normal() : z;
      }
  }
  return X;
}
/// A grid mesh of nx x ny vertices in the plane with triangles.
void gridMesh(int nx, int ny, Eigen::Matrix<int, Eigen::Dynamic, 3>& F) {
  F.resize(2 * (nx - 1) * (ny - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      F.row(f++) << a, b, d;
      F.row(f++) << a, d, c;
    }
}
}  // namespace

TEST_CASE("SegmentedModel: blended segments leave no seam", "[model][segmented]") {
  // Population: z-displacements of a 24 x 24 grid, sums of smooth random bumps (correlation
  // length ~6 edges), plus smooth in-plane jitter.
  const int nx = 24, ny = 24, nv = nx * ny, m = 60;
  Eigen::Matrix<int, Eigen::Dynamic, 3> F;
  gridMesh(nx, ny, F);
  const RowMatrixd X = segmentedBumpFaces(nx, ny, m, 8, 0.0);
  // Four segments: quadrants.
  std::vector<int> labels(static_cast<std::size_t>(nv));
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) labels[std::size_t(j * nx + i)] = (i < nx / 2 ? 0 : 1) + (j < ny / 2 ? 0 : 2);
  morphage::SegmentedModelOptions opt;
  opt.blendIterations = 100;
  const auto sm = morphage::SegmentedModel<double>::build(X, F, labels, opt);
  REQUIRE(sm.numSegments() == 4);
  REQUIRE((sm.weights().rowwise().sum().array() - 1.0).abs().maxCoeff() < 1e-12);
  // Measure: for an instance v and its mean v0, the deviation d = v - v0 per vertex; on each
  // mesh edge (a, b) the jump ||d_a - d_b||. "Border" edges join vertices of different labels,
  // "inside" edges join vertices of the same label. Averaged over 100 random coefficient draws,
  // the mean border jump must not exceed the mean inside jump by more than 20% (measured 1.13:
  // the multiresolution blend joins the segments' independent fine detail over a narrow border,
  // by design, see the per-band test below). Without blending (hardInstance: every vertex from
  // its own segment's model) it does by a large factor, which shows the measure detects seams.
  auto jumps = [&](bool blend, double& border, double& inside) {
    double sb = 0, si = 0;
    long nb = 0, ni = 0;
    Random r(99);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(sm.numComponents());
    const Eigen::VectorXd v0 = blend ? sm.instance(zero) : sm.hardInstance(zero);
    for (int t = 0; t < 100; ++t) {
      Eigen::VectorXd a(sm.numComponents());
      for (Eigen::Index i = 0; i < a.size(); ++i) a(i) = r.normal();
      const Eigen::VectorXd d = (blend ? sm.instance(a) : sm.hardInstance(a)) - v0;
      for (Eigen::Index f = 0; f < F.rows(); ++f)
        for (int k = 0; k < 3; ++k) {
          const int u = F(f, k), w = F(f, (k + 1) % 3);
          const double jmp = (d.segment(3 * u, 3) - d.segment(3 * w, 3)).norm();
          if (labels[std::size_t(u)] != labels[std::size_t(w)]) {
            sb += jmp;
            ++nb;
          } else {
            si += jmp;
            ++ni;
          }
        }
    }
    border = sb / double(nb);
    inside = si / double(ni);
  };
  double bBlend, iBlend, bHard, iHard;
  jumps(true, bBlend, iBlend);
  jumps(false, bHard, iHard);
  CAPTURE(bBlend, iBlend, bHard, iHard);
  CHECK(bBlend <= 1.2 * iBlend);
  CHECK(bHard > 2.0 * iHard);
  // Coefficients of a training face reproduce it (each segment's PCA holds all its variation).
  const Eigen::VectorXd face = X.row(3).transpose();
  // Rounding relative to the coordinates' size (up to ~24 here).
  CHECK((sm.instance(sm.coefficients(face)) - face).cwiseAbs().maxCoeff() < 1e-9 * face.cwiseAbs().maxCoeff());
  CHECK(sm.mean().isApprox(Eigen::VectorXd(X.colwise().mean().transpose()), 1e-10));
}

TEST_CASE("SegmentedModel: multiresolution blend leaves no step in any frequency band", "[model][segmented]") {
  // Independent band split of the deviation field: plain Jacobi-style 1-ring averaging on the
  // grid graph at 2, 8, 32 and 128 steps; band b = blur_b - blur_{b+1}. For each band, the mean
  // jump over edges joining two segments must not exceed the mean jump over edges inside one
  // segment by more than 30%, for every blend configuration (bands up to half its widest mask); the unblended combination fails
  // this in the finest band (shows the measure sees seams).
  const int nx = 32, ny = 32, nv = nx * ny;
  Eigen::Matrix<int, Eigen::Dynamic, 3> F;
  gridMesh(nx, ny, F);
  const RowMatrixd X = segmentedBumpFaces(nx, ny, 80, 21, 0.05);
  std::vector<int> labels(static_cast<std::size_t>(nv));
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) labels[std::size_t(j * nx + i)] = (i < nx / 2 ? 0 : 1) + (j < ny / 2 ? 0 : 2);
  std::vector<std::vector<int>> ring(static_cast<std::size_t>(nv));
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      ring[std::size_t(F(f, k))].push_back(F(f, (k + 1) % 3));
      ring[std::size_t(F(f, (k + 1) % 3))].push_back(F(f, k));
    }
  for (auto& r : ring) {
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
  }
  auto blurSteps = [&](const Eigen::VectorXd& d, int steps) {
    Eigen::VectorXd a = d, b(d.size());
    for (int t = 0; t < steps; ++t) {
      for (int v = 0; v < nv; ++v) {
        Eigen::Vector3d acc = a.segment<3>(3 * v);
        for (int u : ring[std::size_t(v)]) acc += a.segment<3>(3 * u);
        b.segment<3>(3 * v) = acc / double(1 + ring[std::size_t(v)].size());
      }
      a.swap(b);
    }
    return a;
  };
  const std::vector<int> scales{0, 2, 8, 32, 128};
  // ratio[b] = mean border jump / mean inside jump of band b, over 10 random coefficient draws
  auto bandRatios = [&](const morphage::SegmentedModel<double>& sm, bool blend) {
    std::vector<double> border(scales.size() - 1, 0.0), inside(scales.size() - 1, 0.0);
    Random r(5);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(sm.numComponents());
    const Eigen::VectorXd v0 = blend ? sm.instance(zero) : sm.hardInstance(zero);
    for (int t = 0; t < 10; ++t) {
      Eigen::VectorXd a(sm.numComponents());
      for (Eigen::Index i = 0; i < a.size(); ++i) a(i) = r.normal();
      const Eigen::VectorXd d = (blend ? sm.instance(a) : sm.hardInstance(a)) - v0;
      std::vector<Eigen::VectorXd> g;
      for (int sc : scales) g.push_back(blurSteps(d, sc));
      for (std::size_t b = 0; b + 1 < scales.size(); ++b) {
        const Eigen::VectorXd band = g[b] - g[b + 1];
        for (Eigen::Index f = 0; f < F.rows(); ++f)
          for (int k = 0; k < 3; ++k) {
            const int u = F(f, k), w = F(f, (k + 1) % 3);
            const double jmp = (band.segment<3>(3 * u) - band.segment<3>(3 * w)).norm();
            (labels[std::size_t(u)] != labels[std::size_t(w)] ? border[b] : inside[b]) += jmp;
          }
      }
    }
    long nb = 0, ni = 0;
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int k = 0; k < 3; ++k) (labels[std::size_t(F(f, k))] != labels[std::size_t(F(f, (k + 1) % 3))] ? nb : ni) += 1;
    std::vector<double> ratio;
    for (std::size_t b = 0; b < border.size(); ++b) ratio.push_back((border[b] / double(nb)) / (inside[b] / double(ni)));
    return ratio;
  };
  for (int levels : {1, 2, 3, 4})
    for (int iterations : {8, 32, 100}) {
      morphage::SegmentedModelOptions opt;
      opt.blendLevels = levels;
      opt.blendIterations = iterations;
      const auto sm = morphage::SegmentedModel<double>::build(X, F, labels, opt);
      REQUIRE(sm.numBands() == levels);
      for (int k = 0; k < levels; ++k)
        REQUIRE((sm.bandWeights(k).rowwise().sum().array() - 1.0).abs().maxCoeff() < 1e-12);
      const auto ratio = bandRatios(sm, true);
      for (std::size_t b = 0; b < ratio.size(); ++b) {
        CAPTURE(levels, iterations, b, ratio[b]);
        // Bands finer than half the widest mask's scale are joined without a step (content
        // coarser than the widest transition cannot be joined without a kink: choose
        // blendIterations at least the population's correlation length, see the header).
        if (2 * scales[b + 1] <= iterations) CHECK(ratio[b] <= 1.3);
      }
      // A training face is reproduced exactly by every configuration.
      const Eigen::VectorXd face = X.row(7).transpose();
      CHECK((sm.instance(sm.coefficients(face)) - face).cwiseAbs().maxCoeff() < 1e-9 * face.cwiseAbs().maxCoeff());
    }
  const auto sm = morphage::SegmentedModel<double>::build(X, F, labels, {});
  const auto hard = bandRatios(sm, false);
  CAPTURE(hard[0]);
  CHECK(hard[0] > 2.0);
  // Band masks widen from fine to coarse: the finest band's transition is the narrowest.
  const auto& fine = sm.bandWeights(0);
  const auto& coarse = sm.bandWeights(sm.numBands() - 1);
  int fineMixed = 0, coarseMixed = 0;
  for (int v = 0; v < nv; ++v) {
    fineMixed += fine.row(v).maxCoeff() < 0.99 ? 1 : 0;
    coarseMixed += coarse.row(v).maxCoeff() < 0.99 ? 1 : 0;
  }
  CHECK(fineMixed < coarseMixed);
}
