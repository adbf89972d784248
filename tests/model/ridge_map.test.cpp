// RidgeMap (4.23-4.26, B.7), AttributeVector (4.5-4.18), SegmentedModel (3.2) and
// MorphableModel, each against an independent computation (closed forms written out, refits in
// a loop, finite differences, a no-blend baseline).
#include <morphage/model/attribute_vector.hpp>
#include <morphage/model/morphable_model.hpp>
#include <morphage/model/pca_model.hpp>
#include <morphage/model/ridge_map.hpp>
#include <morphage/model/segmented_model.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <vector>

#include "support/test_support.hpp"

using morphage::Random;
using RowMatrixd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

namespace {
Eigen::MatrixXd gaussian(Eigen::Index r, Eigen::Index c, Random& rng) {
  Eigen::MatrixXd G(r, c);
  for (Eigen::Index j = 0; j < c; ++j)
    for (Eigen::Index i = 0; i < r; ++i) G(i, j) = rng.normal();
  return G;
}
/// Paired coefficients: B = T A + noise, columns are samples (thesis notation).
void pairedData(Eigen::Index mf, Eigen::Index ms, Eigen::Index p, std::uint64_t seed, Eigen::MatrixXd& A, Eigen::MatrixXd& B) {
  Random rng(seed);
  A = gaussian(mf, p, rng);
  const Eigen::MatrixXd T = gaussian(ms, mf, rng);
  B = T * A + 0.5 * gaussian(ms, p, rng);
}
}  // namespace

TEST_CASE("RidgeMap equals the closed form (4.25) in both formulations", "[model][ridge]") {
  for (const auto& dims : {std::array<Eigen::Index, 3>{8, 5, 23}, std::array<Eigen::Index, 3>{30, 6, 12}}) {
    Eigen::MatrixXd A, B;
    pairedData(dims[0], dims[1], dims[2], 1 + std::uint64_t(dims[0]), A, B);
    for (double lambda : {0.01, 1.0, 25.0}) {
      CAPTURE(dims[0], dims[2], lambda);
      const auto map = morphage::RidgeMap<double>::fit(A, B, lambda);
      const Eigen::Index p = A.cols();
      // Written exactly as eq. 4.25 with a generic solver.
      const Eigen::MatrixXd K = A.transpose() * A + lambda * Eigen::MatrixXd::Identity(p, p);
      const Eigen::MatrixXd Mref = B * K.fullPivLu().inverse() * A.transpose();
      REQUIRE(map.matrix().rows() == dims[1]);
      REQUIRE(map.matrix().cols() == dims[0]);
      CHECK((map.matrix() - Mref).norm() <= 1e-9 * Mref.norm());
      // 4.26: gradient of ||MA - B||^2 + lambda ||M||^2 vanishes at M.
      const Eigen::MatrixXd grad = 2 * (map.matrix() * A - B) * A.transpose() + 2 * lambda * map.matrix();
      CHECK(grad.norm() <= 1e-9 * (B.norm() * A.norm()));
      // float instantiation agrees.
      const auto mf = morphage::RidgeMap<float>::fit(A.cast<float>(), B.cast<float>(), lambda);
      CHECK((mf.matrix().cast<double>() - Mref).norm() <= 1e-4 * Mref.norm());
    }
  }
  Eigen::MatrixXd A, B;
  pairedData(4, 3, 10, 9, A, B);
  // lambda = 0: least squares B A^+.
  const auto ls = morphage::RidgeMap<double>::fit(A, B, 0.0);
  const Eigen::MatrixXd pinv = A.completeOrthogonalDecomposition().pseudoInverse();
  CHECK((ls.matrix() - B * pinv).norm() < 1e-10 * B.norm());
  CHECK_THROWS_AS(morphage::RidgeMap<double>::fit(A, B.leftCols(9), 1.0), morphage::InvalidArgument);
  CHECK_THROWS_AS(morphage::RidgeMap<double>::fit(A, B, -1.0), morphage::InvalidArgument);
}

TEST_CASE("RidgeMap: closed-form leave-one-out equals refitting without each pair", "[model][ridge]") {
  for (const auto& dims : {std::array<Eigen::Index, 3>{6, 4, 23}, std::array<Eigen::Index, 3>{25, 5, 14}}) {
    Eigen::MatrixXd A, B;
    pairedData(dims[0], dims[1], dims[2], 77 + std::uint64_t(dims[0]), A, B);
    const Eigen::Index p = A.cols();
    auto brute = [&](double lambda, Eigen::MatrixXd* preds) {
      double e = 0;
      for (Eigen::Index i = 0; i < p; ++i) {
        Eigen::MatrixXd Ai(A.rows(), p - 1), Bi(B.rows(), p - 1);
        for (Eigen::Index j = 0, c = 0; j < p; ++j)
          if (j != i) {
            Ai.col(c) = A.col(j);
            Bi.col(c++) = B.col(j);
          }
        const Eigen::MatrixXd K = Ai.transpose() * Ai + lambda * Eigen::MatrixXd::Identity(p - 1, p - 1);
        const Eigen::VectorXd pred = Bi * K.ldlt().solve(Ai.transpose() * A.col(i));
        if (preds) preds->col(i) = pred;
        e += (B.col(i) - pred).squaredNorm();
      }
      return e / double(p);
    };
    for (double lambda : {0.05, 2.0, 40.0}) {
      Eigen::MatrixXd P(B.rows(), p);
      const double eb = brute(lambda, &P);
      CHECK(morphage::RidgeMap<double>::looError(A, B, lambda) == Approx(eb).epsilon(1e-10));
      CHECK((morphage::RidgeMap<double>::looPredictions(A, B, lambda) - P).norm() <= 1e-10 * P.norm());
    }
    // Auto lambda: the brute-force LOO error at the chosen lambda is no worse than at any point of
    // a fine brute-force grid (it is the minimiser up to the grid's resolution), and its
    // neighbours at +-1% are not better.
    const auto autoMap = morphage::RidgeMap<double>::fitAuto(A, B);
    const double lam = autoMap.lambda();
    const double eAuto = brute(lam, nullptr);
    double bestGrid = 1e300, bestLam = 0;
    for (int i = 0; i <= 200; ++i) {
      const double l = std::pow(10.0, -4.0 + 8.0 * i / 200.0);
      const double e = brute(l, nullptr);
      if (e < bestGrid) {
        bestGrid = e;
        bestLam = l;
      }
    }
    CAPTURE(lam, bestLam, eAuto, bestGrid);
    CHECK(eAuto <= bestGrid * (1 + 1e-9));
    CHECK(std::abs(std::log10(lam) - std::log10(bestLam)) <= 8.0 / 200.0 + 1e-9);
    CHECK(eAuto <= brute(lam * 1.01, nullptr) * (1 + 1e-12));
    CHECK(eAuto <= brute(lam / 1.01, nullptr) * (1 + 1e-12));
    CHECK((autoMap.matrix() - morphage::RidgeMap<double>::fit(A, B, lam).matrix()).norm() < 1e-12 * autoMap.matrix().norm());
  }
}

TEST_CASE("RidgeMap: prediction, gradient (B.7) by finite differences, per-vertex LOO error", "[model][ridge]") {
  Eigen::MatrixXd A, B;
  pairedData(7, 4, 20, 5, A, B);
  const auto map = morphage::RidgeMap<double>::fit(A, B, 0.7);
  Random rng(3);
  const Eigen::VectorXd alpha = gaussian(7, 1, rng), beta = gaussian(4, 1, rng);
  CHECK(map.predict(alpha).isApprox(map.matrix() * alpha));
  const Eigen::VectorXd g = map.gradient(alpha, beta);
  for (Eigen::Index i = 0; i < 7; ++i) {
    const double h = 1e-5;
    Eigen::VectorXd ap = alpha, am = alpha;
    ap(i) += h;
    am(i) -= h;
    const double fd = (map.error(ap, beta) - map.error(am, beta)) / (2 * h);
    CHECK(g(i) == Approx(fd).epsilon(1e-7).margin(1e-8));
  }
  // Per-vertex LOO error: compare with the instances of brute-force predictions of a target model.
  RowMatrixd faces(30, 3 * 10);
  for (Eigen::Index r = 0; r < faces.rows(); ++r)
    for (Eigen::Index c = 0; c < faces.cols(); ++c) faces(r, c) = rng.normal() * (1.0 + double(c % 3));
  morphage::PCABuildOptions o;
  o.maxComponents = 4;
  const auto target = morphage::PCAModel<double>::build(faces, o);
  const Eigen::VectorXd err = morphage::RidgeMap<double>::looPerVertexError(A, B, 0.7, target);
  REQUIRE(err.size() == 10);
  const Eigen::MatrixXd P = morphage::RidgeMap<double>::looPredictions(A, B, 0.7);
  Eigen::VectorXd ref = Eigen::VectorXd::Zero(10);
  for (Eigen::Index i = 0; i < 20; ++i) {
    const Eigen::VectorXd d = target.instance(P.col(i)) - target.instance(B.col(i));
    for (Eigen::Index v = 0; v < 10; ++v) ref(v) += d.segment(3 * v, 3).norm() / 20.0;
  }
  CHECK(err.isApprox(ref, 1e-10));
}

TEST_CASE("AttributeVector: regression direction, change by lambda, joint changes", "[model][attribute]") {
  Random rng(21);
  const Eigen::Index p = 200, m = 12;
  const Eigen::MatrixXd alphas = gaussian(p, m, rng);
  const Eigen::VectorXd wTrue = gaussian(m, 1, rng), w2True = gaussian(m, 1, rng);
  const Eigen::VectorXd age = (alphas * wTrue).array() + 40.0 + 0.01 * gaussian(p, 1, rng).array();
  const Eigen::VectorXd weight = (alphas * w2True).array() + 70.0;
  const auto a = morphage::AttributeVector<double>::fit(alphas, age);
  // Independent least squares with an explicit intercept column.
  Eigen::MatrixXd D(p, m + 1);
  D << alphas, Eigen::VectorXd::Ones(p);
  const Eigen::VectorXd sol = D.colPivHouseholderQr().solve(age);
  CHECK(a.direction().isApprox(sol.head(m), 1e-10));
  CHECK(a.intercept() == Approx(sol(m)).epsilon(1e-10));
  const Eigen::VectorXd x = gaussian(m, 1, rng);
  const Eigen::VectorXd y = a.change(x, 5.0);
  CHECK(a.value(y) - a.value(x) == Approx(5.0).epsilon(1e-12));            // 4.16
  CHECK((y - x).norm() == Approx(5.0 / a.direction().norm()).epsilon(1e-12));  // least-norm
  // Joint: age +10 with weight held fixed; the change is the minimum-norm one.
  const auto b = morphage::AttributeVector<double>::fit(alphas, weight);
  const Eigen::VectorXd z = morphage::AttributeVector<double>::jointChange({a, b}, x, {10.0, 0.0});
  CHECK(a.value(z) - a.value(x) == Approx(10.0).epsilon(1e-10));
  CHECK(b.value(z) - b.value(x) == Approx(0.0).margin(1e-9));
  Eigen::MatrixXd W(2, m);
  W << a.direction().transpose(), b.direction().transpose();
  const Eigen::VectorXd dz = z - x;
  // Minimum norm <=> dz lies in the row space of W.
  const Eigen::VectorXd inRow = W.transpose() * (W * W.transpose()).ldlt().solve(W * dz);
  CHECK((dz - inRow).norm() < 1e-10 * dz.norm());
  // Underdetermined fit (p < m) returns the minimum-norm solution that interpolates.
  const Eigen::MatrixXd few = alphas.topRows(6);
  const auto u = morphage::AttributeVector<double>::fit(few, age.head(6));
  for (Eigen::Index i = 0; i < 6; ++i) CHECK(u.value(few.row(i).transpose()) == Approx(age(i)).epsilon(1e-10));
  CHECK_THROWS_AS(morphage::AttributeVector<double>::jointChange({a, a}, x, {1.0, 2.0}), morphage::InvalidArgument);
}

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
  CHECK((sm.instance(sm.coefficients(face)) - face).cwiseAbs().maxCoeff() < 1e-8);
  CHECK(sm.mean().isApprox(Eigen::VectorXd(X.colwise().mean().transpose()), 1e-10));
}

TEST_CASE("MorphableModel: meshes to model and back", "[model][morphable]") {
  Random rng(4);
  std::vector<morphage::TriangleMesh<double>> meshes(6);
  for (auto& mesh : meshes) {
    mesh.vertices.resize(5, 3);
    mesh.colors.resize(5, 3);
    for (int v = 0; v < 5; ++v)
      for (int c = 0; c < 3; ++c) {
        mesh.vertices(v, c) = v + c + 0.3 * rng.normal();
        mesh.colors(v, c) = 0.5 + 0.1 * rng.normal();
      }
    mesh.faces.resize(3, 3);
    mesh.faces << 0, 1, 2, 0, 2, 3, 0, 3, 4;
  }
  const auto mm = morphage::MorphableModel<double>::build(meshes);
  REQUIRE(mm.hasColor());
  REQUIRE(mm.numVertices() == 5);
  const auto alpha = mm.shapeCoefficients(meshes[2]);
  const auto beta = mm.colorCoefficients(meshes[2]);
  const auto back = mm.instance(alpha, beta);
  CHECK(back.vertices.isApprox(meshes[2].vertices, 1e-10));
  CHECK(back.colors.isApprox(meshes[2].colors, 1e-10));
  CHECK(back.faces == meshes[0].faces);
  Eigen::MatrixXd meanV = Eigen::MatrixXd::Zero(5, 3);
  for (const auto& m : meshes) meanV += m.vertices / 6.0;
  CHECK(mm.mean().vertices.isApprox(meanV, 1e-12));
  meshes[1].vertices.conservativeResize(4, 3);
  CHECK_THROWS_AS(morphage::MorphableModel<double>::build(meshes), morphage::InvalidArgument);
}
