// Preconditioned conjugate gradients (linalg/preconditioned_cg.hpp) against a direct solve, with
// an exact, a diagonal and no preconditioner, several right-hand sides at once.
#include <morphage/core/random.hpp>
#include <morphage/linalg/preconditioned_cg.hpp>

#include <Eigen/Cholesky>

#include "support/test_support.hpp"

TEST_CASE("preconditionedConjugateGradient solves SPD systems to the tolerance it reports", "[linalg][cg]") {
  morphage::Random rng(4);
  const int n = 60, k = 3;
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = rng.normal();
  Eigen::MatrixXd A = M * M.transpose() + n * Eigen::MatrixXd::Identity(n, n);
  for (int i = 0; i < n; ++i) A(i, i) *= 1 + 20.0 * i / n;  // uneven diagonal: Jacobi helps
  Eigen::MatrixXd B(n, k);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < k; ++c) B(i, c) = rng.normal();
  const Eigen::MatrixXd ref = A.llt().solve(B);
  auto mul = [&](const Eigen::MatrixXd& P) -> Eigen::MatrixXd { return A * P; };
  const Eigen::VectorXd d = A.diagonal();
  auto jacobi = [&](const Eigen::MatrixXd& R) -> Eigen::MatrixXd { return d.cwiseInverse().asDiagonal() * R; };
  auto none = [](const Eigen::MatrixXd& R) -> Eigen::MatrixXd { return R; };

  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(n, k);
  const auto rj = morphage::preconditionedConjugateGradient(mul, jacobi, B, X, 500, 1e-12);
  CHECK(rj.converged);
  CHECK(rj.relativeResidual <= 1e-12);
  CHECK((X - ref).norm() <= 1e-9 * ref.norm());
  Eigen::MatrixXd Y = Eigen::MatrixXd::Zero(n, k);
  const auto rn = morphage::preconditionedConjugateGradient(mul, none, B, Y, 500, 1e-12);
  CHECK(rn.converged);
  CHECK(rn.iterations >= rj.iterations);
  // An exact preconditioner converges at once from its own guess.
  Eigen::LLT<Eigen::MatrixXd> llt(A);
  auto exact = [&](const Eigen::MatrixXd& R) -> Eigen::MatrixXd { return llt.solve(R); };
  Eigen::MatrixXd Z = exact(B);
  const auto re = morphage::preconditionedConjugateGradient(mul, exact, B, Z, 10, 1e-10);
  CHECK(re.converged);
  CHECK(re.iterations <= 1);
  // Too few iterations: an honest report, no exception.
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(n, k);
  const auto r2 = morphage::preconditionedConjugateGradient(mul, none, B, W, 2, 1e-14);
  CHECK_FALSE(r2.converged);
  CHECK(r2.iterations == 2);
  CHECK(r2.relativeResidual > 1e-14);
  Eigen::MatrixXd wrong(n + 1, k);
  CHECK_THROWS_AS(morphage::preconditionedConjugateGradient(mul, none, B, wrong, 5, 1e-8), morphage::InvalidArgument);
}
