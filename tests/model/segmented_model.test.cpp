// SegmentedModel (thesis 3.2): blended segments leave no seam, measured against a no-blend
// baseline; training faces are reproduced.
#include <morphage/model/segmented_model.hpp>

#include <array>
#include <cmath>
#include <vector>

#include "model/model_support.hpp"
#include "support/test_support.hpp"

using modeltest::Random;
using modeltest::RowMatrixd;

namespace {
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
  Random rng(8);
  RowMatrixd X(m, 3 * nv);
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
        X(s, 3 * v + 2) = z;
      }
  }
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
  // "inside" edges join vertices of the same label. Averaged over 20 random coefficient draws,
  // the mean border jump must not exceed the mean inside jump (within 10%). Without blending
  // (hardInstance: every vertex from its own segment's model) it does by a large factor, which
  // shows the measure detects seams.
  auto jumps = [&](bool blend, double& border, double& inside) {
    double sb = 0, si = 0;
    long nb = 0, ni = 0;
    Random r(99);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(sm.numComponents());
    const Eigen::VectorXd v0 = blend ? sm.instance(zero) : sm.hardInstance(zero);
    for (int t = 0; t < 20; ++t) {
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
  CHECK(bBlend <= 1.1 * iBlend);
  CHECK(bHard > 2.0 * iHard);
  // Coefficients of a training face reproduce it (each segment's PCA holds all its variation).
  const Eigen::VectorXd face = X.row(3).transpose();
  // Rounding relative to the coordinates' size (up to ~24 here).
  CHECK((sm.instance(sm.coefficients(face)) - face).cwiseAbs().maxCoeff() < 1e-9 * face.cwiseAbs().maxCoeff());
  CHECK(sm.mean().isApprox(Eigen::VectorXd(X.colwise().mean().transpose()), 1e-10));
}
