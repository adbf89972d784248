// Randomized truncated PCA against the exact PCAModel::build (Gram route + refinement) on
// matrices with a known decaying spectrum.
#include <catch2/catch.hpp>

#include <Eigen/QR>
#include <Eigen/SVD>

#include <cmath>
#include <functional>

#include "morphage/core/random.hpp"
#include "morphage/model/randomized_pca.hpp"

namespace {

using RpcaRowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

Eigen::MatrixXd rpcaRandomOrthonormal(Eigen::Index rows, Eigen::Index cols, morphage::Random& rng) {
  Eigen::MatrixXd G(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) G(i, j) = rng.normal();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(G);
  return qr.householderQ() * Eigen::MatrixXd::Identity(rows, cols);
}

/// m x n samples U diag(s) V^T + a non-zero offset row, s_i = sigma(i).
RpcaRowMatrix rpcaSpectrumMatrix(Eigen::Index m, Eigen::Index n, const std::function<double(Eigen::Index)>& sigma,
                                 std::uint64_t seed) {
  morphage::Random rng(seed);
  const Eigen::Index r = std::min(m, n);
  const Eigen::MatrixXd U = rpcaRandomOrthonormal(m, r, rng), V = rpcaRandomOrthonormal(n, r, rng);
  Eigen::VectorXd s(r);
  for (Eigen::Index i = 0; i < r; ++i) s(i) = sigma(i);
  RpcaRowMatrix X = U * s.asDiagonal() * V.transpose();
  Eigen::RowVectorXd offset(n);
  for (Eigen::Index j = 0; j < n; ++j) offset(j) = 0.5 + rng.normal();
  X.rowwise() += offset;
  return X;
}

/// Largest principal angle (degrees) between the column spans of two orthonormal n x k bases.
double rpcaMaxAngleDeg(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  const Eigen::MatrixXd M = A.transpose() * B;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(M);
  const double c = std::min(1.0, svd.singularValues().minCoeff());
  return std::acos(c) * 180.0 / 3.14159265358979323846;
}

double rpcaMaxRelError(const Eigen::VectorXd& exact, const Eigen::VectorXd& approx) {
  return ((approx - exact).cwiseAbs().array() / exact.array()).maxCoeff();
}

}  // namespace

TEST_CASE("randomizedPCA matches the exact build on a 0.9^i spectrum (double and float)", "[model][randomized_pca]") {
  const Eigen::Index m = 600, n = 2000, k = 40;
  const RpcaRowMatrix X = rpcaSpectrumMatrix(m, n, [](Eigen::Index i) { return 10.0 * std::pow(0.9, double(i)); }, 7);
  morphage::PCABuildOptions eo;
  eo.maxComponents = k;
  eo.normalization = morphage::PCANormalization::Unbiased;
  const auto exact = morphage::PCAModel<double>::build(X, eo);
  REQUIRE(exact.numComponents() == k);

  morphage::RandomizedPCAOptions ro;
  ro.components = k;
  ro.powerIterations = 2;
  ro.seed = 3;
  ro.normalization = morphage::PCANormalization::Unbiased;
  SECTION("double") {
    const auto rnd = morphage::randomizedPCA<double>(X, ro);
    REQUIRE(rnd.numComponents() == k);
    CHECK((rnd.mean() - exact.mean()).norm() <= 1e-12 * exact.mean().norm());
    const double relErr = rpcaMaxRelError(exact.stddev(), rnd.stddev());
    const double angle = rpcaMaxAngleDeg(exact.basis(), rnd.basis());
    INFO("max relative sigma error " << relErr << ", max principal angle " << angle << " deg");
    CHECK(relErr < 1e-3);
    CHECK(angle < 1.0);
    // Orthonormal basis, the exact build's bookkeeping.
    CHECK((rnd.basis().transpose() * rnd.basis() - Eigen::MatrixXd::Identity(k, k)).cwiseAbs().maxCoeff() < 1e-10);
    CHECK(rnd.totalVariance() == Approx(exact.totalVariance()).epsilon(1e-10));
    CHECK(rnd.numSamples() == m);
    CHECK(rnd.noiseVariance() == Approx(exact.noiseVariance()).epsilon(1e-4));
    // Same seed, same model.
    const auto again = morphage::randomizedPCA<double>(X, ro);
    CHECK((again.basis() - rnd.basis()).cwiseAbs().maxCoeff() == 0.0);
  }
  SECTION("float") {
    const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Xf = X.cast<float>();
    const auto rnd = morphage::randomizedPCA<float>(Xf, ro);
    REQUIRE(rnd.numComponents() == k);
    const double relErr = rpcaMaxRelError(exact.stddev(), rnd.stddev().cast<double>());
    const double angle = rpcaMaxAngleDeg(exact.basis(), rnd.basis().cast<double>());
    INFO("max relative sigma error " << relErr << ", max principal angle " << angle << " deg");
    CHECK(relErr < 1e-3);
    CHECK(angle < 1.0);
    CHECK(rnd.noiseVariance() == Approx(exact.noiseVariance()).epsilon(1e-3));
  }
}

TEST_CASE("randomizedPCA with a sparse sign test matrix: the same bounds on a 0.9^i spectrum", "[model][randomized_pca]") {
  const Eigen::Index m = 600, n = 2000, k = 40;
  const RpcaRowMatrix X = rpcaSpectrumMatrix(m, n, [](Eigen::Index i) { return 10.0 * std::pow(0.9, double(i)); }, 7);
  morphage::PCABuildOptions eo;
  eo.maxComponents = k;
  const auto exact = morphage::PCAModel<double>::build(X, eo);
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Xf = X.cast<float>();
  for (const std::uint64_t seed : {1, 2, 3}) {
    morphage::RandomizedPCAOptions ro;
    ro.components = k;
    ro.powerIterations = 2;
    ro.seed = seed;
    ro.sparseNonzeros = 8;
    const auto rnd = morphage::randomizedPCA<double>(X, ro);
    const auto rf = morphage::randomizedPCA<float>(Xf, ro);
    const double relErr = rpcaMaxRelError(exact.stddev(), rnd.stddev()), angle = rpcaMaxAngleDeg(exact.basis(), rnd.basis());
    const double relErrF = rpcaMaxRelError(exact.stddev(), rf.stddev().cast<double>());
    const double angleF = rpcaMaxAngleDeg(exact.basis(), rf.basis().cast<double>());
    INFO("seed " << seed << ": double sigma error " << relErr << ", angle " << angle << " deg; float " << relErrF << ", " << angleF);
    CHECK(relErr < 1e-3);
    CHECK(angle < 1.0);
    CHECK(relErrF < 1e-3);
    CHECK(angleF < 1.0);
    CHECK(rnd.totalVariance() == Approx(exact.totalVariance()).epsilon(1e-10));
    CHECK((rnd.mean() - exact.mean()).norm() <= 1e-12 * exact.mean().norm());
    CHECK((morphage::randomizedPCA<double>(X, ro).basis() - rnd.basis()).cwiseAbs().maxCoeff() == 0.0);
  }
  morphage::RandomizedPCAOptions bad;
  bad.components = k;
  bad.sparseNonzeros = 65;
  CHECK_THROWS_AS(morphage::randomizedPCA<double>(X, bad), morphage::InvalidArgument);
}

TEST_CASE("randomizedPCA: power iterations matter on a slowly decaying spectrum", "[model][randomized_pca]") {
  const Eigen::Index m = 400, n = 1200, k = 20;
  const RpcaRowMatrix X = rpcaSpectrumMatrix(m, n, [](Eigen::Index i) { return 1.0 / std::sqrt(double(i) + 1.0); }, 11);
  morphage::PCABuildOptions eo;
  eo.maxComponents = k;
  const auto exact = morphage::PCAModel<double>::build(X, eo);
  morphage::RandomizedPCAOptions ro;
  ro.components = k;
  ro.seed = 5;
  ro.powerIterations = 0;
  const auto q0 = morphage::randomizedPCA<double>(X, ro);
  ro.powerIterations = 2;
  const auto q2 = morphage::randomizedPCA<double>(X, ro);
  const double e0 = rpcaMaxRelError(exact.stddev(), q0.stddev()), e2 = rpcaMaxRelError(exact.stddev(), q2.stddev());
  const double a0 = rpcaMaxAngleDeg(exact.basis(), q0.basis()), a2 = rpcaMaxAngleDeg(exact.basis(), q2.basis());
  INFO("Q=0: sigma error " << e0 << ", angle " << a0 << " deg; Q=2: sigma error " << e2 << ", angle " << a2 << " deg");
  CHECK(e0 > 3 * e2);
  CHECK(a0 > 2 * a2);
  // Randomized estimates never exceed the true singular values (Q^T A is a compression of A).
  CHECK((q0.stddev().array() <= exact.stddev().array() * (1 + 1e-12)).all());
}

TEST_CASE("randomizedPCA: bad input and cancellation", "[model][randomized_pca]") {
  RpcaRowMatrix X = rpcaSpectrumMatrix(30, 50, [](Eigen::Index i) { return std::pow(0.8, double(i)); }, 2);
  morphage::RandomizedPCAOptions ro;
  ro.components = 0;
  CHECK_THROWS_AS(morphage::randomizedPCA<double>(X, ro), morphage::InvalidArgument);
  ro.components = 31;
  CHECK_THROWS_AS(morphage::randomizedPCA<double>(X, ro), morphage::InvalidArgument);
  ro.components = 5;
  ro.powerIterations = 21;
  CHECK_THROWS_AS(morphage::randomizedPCA<double>(X, ro), morphage::InvalidArgument);
  ro.powerIterations = -1;
  CHECK_THROWS_AS(morphage::randomizedPCA<double>(X, ro), morphage::InvalidArgument);
  ro.powerIterations = 2;
  ro.oversampling = -1;
  CHECK_THROWS_AS(morphage::randomizedPCA<double>(X, ro), morphage::InvalidArgument);
  ro.oversampling = 10;
  CHECK_THROWS_AS(morphage::randomizedPCA<double>(X.topRows(1), ro), morphage::InvalidArgument);
  {
    RpcaRowMatrix Y = X;
    Y(4, 17) = std::nan("");
    CHECK_THROWS_WITH(morphage::randomizedPCA<double>(Y, ro), Catch::Contains("sample 4") && Catch::Contains("index 17"));
  }
  int calls = 0;
  ro.progress = [&](const morphage::Progress& p) { return ++calls < 3 || p.stage == "mean"; };
  CHECK_THROWS_AS(morphage::randomizedPCA<double>(X, ro), morphage::Cancelled);
  // k = min(m, n): the centred data has rank m - 1, the null direction is dropped.
  ro.progress = nullptr;
  ro.components = 30;
  const auto full = morphage::randomizedPCA<double>(X, ro);
  CHECK(full.numComponents() == 29);
  const auto exact = morphage::PCAModel<double>::build(X);
  CHECK(rpcaMaxRelError(exact.stddev(), full.stddev()) < 1e-10);
}

TEST_CASE("randomizedPCA: constant samples give no component (as the exact build), a small real spread is kept",
          "[model][randomized_pca]") {
  morphage::RandomizedPCAOptions ro;
  ro.components = 3;
  // 20 equal samples far from the origin: the centred data is zero; what the sketch would find is
  // the rounding of the centring.
  Eigen::MatrixXd X = Eigen::MatrixXd::Constant(20, 30, 1234.5);
  CHECK(morphage::randomizedPCA<double>(X, ro).numComponents() == 0);
  CHECK(morphage::randomizedPCA<float>(X.cast<float>(), ro).numComponents() == 0);
  // The same offset with a real spread of 1e-6 of it along one direction: one component, found.
  for (Eigen::Index i = 0; i < X.rows(); ++i) X(i, 0) += 1e-3 * double(i % 5);
  const auto m = morphage::randomizedPCA<double>(X, ro);
  REQUIRE(m.numComponents() >= 1);
  CHECK(std::abs(m.basis()(0, 0)) == Approx(1.0).epsilon(1e-9));
}
