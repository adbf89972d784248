// RidgeMap (thesis 4.23-4.26, B.7) against an independent computation: the closed form written
// out with a generic solver, refits without each pair for the leave-one-out error, the auto
// lambda against a brute-force grid, finite differences of the error.
#include <morphage/model/pca_model.hpp>
#include <morphage/model/ridge_map.hpp>

#include <Eigen/Dense>

#include <array>
#include <cmath>

#include "model/model_support.hpp"
#include "support/test_support.hpp"

using modeltest::gaussian;
using modeltest::pairedData;
using modeltest::Random;
using modeltest::RowMatrixd;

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
