// PCAModel (thesis chapter 3): exactness against an Eigen SVD on every entry point and kernel
// set, the thesis's formulas (3.2, 3.9, 3.10, 3.12, 3.15), options, restriction, validation,
// progress and cancellation.
#include <morphage/core/constants.hpp>
#include <morphage/core/error.hpp>
#include <morphage/core/progress.hpp>
#include <morphage/model/pca_model.hpp>

#include <Eigen/SVD>

#include <cmath>
#include <limits>
#include <vector>

#include "model/model_support.hpp"
#include "support/test_support.hpp"

using modeltest::Random;
using modeltest::RowMatrixd;
using modeltest::spectrumData;
using morphage::PCABuildOptions;
using morphage::PCAModel;

namespace {

/// Largest principal-angle sine between span(A) and span(B) (orthonormal columns, same count):
/// || (I - A A^T) B ||_2.
double subspaceDistance(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  const Eigen::MatrixXd R = B - A * (A.transpose() * B);
  return Eigen::JacobiSVD<Eigen::MatrixXd>(R).singularValues()(0);
}

/// Reference: Eigen's Jacobi SVD of the centred data (an independent, slow, accurate route).
struct Reference {
  Eigen::VectorXd mean, s;
  Eigen::MatrixXd U;
};
Reference referenceSvd(const RowMatrixd& X) {
  Reference r;
  r.mean = X.colwise().mean().transpose();
  const Eigen::MatrixXd Xc = X.rowwise() - r.mean.transpose();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Xc, Eigen::ComputeThinV);
  r.s = svd.singularValues();
  r.U = svd.matrixV();
  return r;
}

}  // namespace

TEST_CASE("PCAModel: stddev and subspace equal an SVD of the centred data (Gram and covariance routes)", "[model][pca]") {
  struct Case {
    Eigen::Index m, n;
    double decades;
  };
  // Every entry point and every kernel set (the AVX-512 kernels on processors that have them,
  // BLAS/LAPACK when this test is linked with morphage::blas, Eigen always) must give the SVD's
  // answer: variants 0-2 take the default kernels, 3 Eigen's, 4 the BLAS (or Eigen) without AVX-512.
  const int variant = GENERATE(0, 1, 2, 3, 4);
  for (const Case c : {Case{40, 150, 0.5}, Case{60, 200, 6.0}, Case{120, 50, 5.0}, Case{30, 30, 3.0}}) {
    CAPTURE(variant, c.m, c.n, c.decades);
    const RowMatrixd X = spectrumData(c.m, c.n, c.decades, 11 + std::uint64_t(c.m));
    const Reference ref = referenceSvd(X);
    PCABuildOptions opt;
    opt.useBlas = variant != 3;
    opt.useAvx512 = variant < 3;
    RowMatrixd scratch = X;
    Eigen::MatrixXd columns = X.transpose();
    const PCAModel<double> model = variant == 0 || variant == 4 ? PCAModel<double>::build(X, opt)
                                   : variant == 1 ? PCAModel<double>::buildInPlace(scratch, opt)
                                                  : PCAModel<double>::buildFromColumnsInPlace(columns, opt);
    if (variant == 2 || variant == 3) CHECK(columns.size() == 0);  // its storage became the basis
    const Eigen::Index rank = std::min(c.m - 1, c.n);
    REQUIRE(model.numComponents() == rank);
    REQUIRE(model.mean().isApprox(ref.mean, 1e-14));
    for (Eigen::Index i = 0; i < rank; ++i) {
      CAPTURE(i, ref.s(i) / ref.s(0));
      CHECK(std::abs(model.stddev()(i) - ref.s(i) / std::sqrt(double(c.m))) <= 1e-9 * ref.s(i) / std::sqrt(double(c.m)));
    }
    CHECK((model.basis().transpose() * model.basis() - Eigen::MatrixXd::Identity(rank, rank)).cwiseAbs().maxCoeff() < 1e-7);
    // Subspaces of the leading j components agree wherever there is a spectral gap, and so do
    // the single directions (sign-free) when the singular values are distinct.
    for (Eigen::Index j : {Eigen::Index(1), rank / 2, rank}) {
      CHECK(subspaceDistance(ref.U.leftCols(j), model.basis().leftCols(j)) < 1e-9);
    }
    for (Eigen::Index i = 0; i < rank; ++i)
      CHECK(std::abs(std::abs(ref.U.col(i).dot(model.basis().col(i))) - 1.0) < 1e-9);
  }
}

TEST_CASE("PCAModel: thesis formulas 3.10, 3.12, 3.15 and options", "[model][pca]") {
  const RowMatrixd X = spectrumData(25, 60, 2.0, 3);
  const PCAModel<double> model = PCAModel<double>::build(X);
  const Eigen::Index k = model.numComponents();
  Random rng(7);

  SECTION("coefficients (3.12) invert the reconstruction (3.10) and training data are reproduced") {
    const Eigen::VectorXd alpha = model.sampleCoefficients(rng);
    const Eigen::VectorXd v = model.instance(alpha);
    CHECK(model.coefficients(v).isApprox(alpha, 1e-10));
    for (Eigen::Index r = 0; r < X.rows(); ++r) CHECK(model.project(X.row(r).transpose()).isApprox(X.row(r).transpose(), 1e-10));
    const RowMatrixd C = model.coefficientsOfRows(X.topRows(5));
    for (Eigen::Index r = 0; r < 5; ++r) CHECK(C.row(r).transpose().isApprox(model.coefficients(X.row(r).transpose()), 1e-12));
    // The training coefficients are white: covariance (1/m) sum alpha alpha^T = I (thesis 3.8).
    const RowMatrixd A = model.coefficientsOfRows(X);
    const Eigen::MatrixXd cov = A.transpose() * A / double(X.rows());
    CHECK((cov - Eigen::MatrixXd::Identity(k, k)).cwiseAbs().maxCoeff() < 1e-9);
  }
  SECTION("log prior (3.15), Mahalanobis distance, explained variance, noise variance") {
    const Eigen::VectorXd a = model.sampleCoefficients(rng);
    const double logPrior = -0.5 * a.squaredNorm() - 0.5 * double(k) * std::log(2 * morphage::kPi);
    CHECK(model.logPrior(a) == Approx(logPrior).epsilon(1e-14));
    CHECK(model.mahalanobisDistance(model.instance(a)) == Approx(a.norm()).epsilon(1e-10));
    CHECK(model.explainedVariance().sum() == Approx(1.0).epsilon(1e-12));
    // The full model discards only rounding: its noise variance (total minus kept variance, per
    // discarded direction) is a difference of sums of size totalVariance, so it vanishes only up to
    // eps * totalVariance * dimension, whose exact value depends on the kernels' summation order.
    const double roundoff = std::numeric_limits<double>::epsilon() * model.totalVariance() * double(X.cols());
    CHECK(model.noiseVariance() == Approx(0.0).margin(roundoff));
    // Truncated build: PPCA noise = discarded variance / discarded directions.
    PCABuildOptions o;
    o.maxComponents = 5;
    const PCAModel<double> t = PCAModel<double>::build(X, o);
    REQUIRE(t.numComponents() == 5);
    const double discarded = model.variance().tail(k - 5).sum();
    CHECK(t.noiseVariance() == Approx(discarded / double(X.cols() - 5)).epsilon(1e-10));
    CHECK(t.stddev().isApprox(model.stddev().head(5), 1e-12));
  }
  SECTION("variance fraction and unbiased normalisation") {
    PCABuildOptions o;
    o.varianceFraction = 0.8;
    const PCAModel<double> t = PCAModel<double>::build(X, o);
    const Eigen::VectorXd ev = model.explainedVariance();
    double acc = 0;
    Eigen::Index need = 0;
    while (acc < 0.8) acc += ev(need++);
    CHECK(t.numComponents() == need);
    o = PCABuildOptions();
    o.normalization = morphage::PCANormalization::Unbiased;
    const PCAModel<double> u = PCAModel<double>::build(X, o);
    CHECK(u.stddev().isApprox(model.stddev() * std::sqrt(double(X.rows()) / double(X.rows() - 1)), 1e-12));
  }
  SECTION("sampling: reproducible, and instance covariance matches U diag(sigma^2) U^T") {
    Random r1(42), r2(42);
    CHECK(model.sample(r1) == model.sample(r2));
    const int N = 4000;
    Eigen::VectorXd acc = Eigen::VectorXd::Zero(k);
    for (int i = 0; i < N; ++i) acc += model.coefficients(model.sample(r1)).array().square().matrix();
    acc /= N;
    CHECK((acc.array() - 1.0).abs().maxCoeff() < 0.15);  // chi-square mean 1, sd sqrt(2/N) ~ 0.022
  }
  SECTION("restriction to a vertex subset: rows 3i..3i+2, least-squares coefficients") {
    const std::vector<Eigen::Index> verts{0, 3, 7, 12, 19, 2, 5, 9, 14, 16};  // 30 rows >= k = 24
    const PCAModel<double> r = model.restrictToVertices(verts);
    REQUIRE(r.dimension() == 30);
    CHECK_FALSE(r.isOrthonormal());
    CHECK(r.basis().row(3) == model.basis().row(9));
    const Eigen::VectorXd a = model.sampleCoefficients(rng);
    const Eigen::VectorXd full = model.instance(a);
    Eigen::VectorXd part(30);
    for (std::size_t i = 0; i < verts.size(); ++i) part.segment(Eigen::Index(i) * 3, 3) = full.segment(verts[i] * 3, 3);
    CHECK(r.instance(a).isApprox(part, 1e-12));
    CHECK(r.coefficients(part).isApprox(a, 1e-7));
    CHECK_THROWS_AS(model.restrictToVertices({0, 20}), morphage::InvalidArgument);
  }
  SECTION("float models agree with double to float precision") {
    const PCAModel<float> f = PCAModel<float>::build(X.cast<float>().eval());
    REQUIRE(f.numComponents() >= 10);
    for (Eigen::Index i = 0; i < 10; ++i) CHECK(f.stddev()(i) == Approx(model.stddev()(i)).epsilon(1e-3));
  }
}

TEST_CASE("PCAModel: input validation, progress and cancellation", "[model][pca]") {
  RowMatrixd X = spectrumData(20, 40, 1.0, 5);
  CHECK_THROWS_AS(PCAModel<double>::build(X.topRows(1)), morphage::InvalidArgument);
  RowMatrixd bad = X;
  bad(3, 17) = std::nan("");
  CHECK_THROWS_WITH(PCAModel<double>::build(bad), Catch::Contains("non-finite"));
  PCABuildOptions o;
  o.varianceFraction = 1.5;
  CHECK_THROWS_AS(PCAModel<double>::build(X, o), morphage::InvalidArgument);
  std::size_t calls = 0;
  o = PCABuildOptions();
  o.progress = [&](const morphage::Progress& p) { return ++calls < 3 || p.stage == "never"; };
  CHECK_THROWS_AS(PCAModel<double>::build(X, o), morphage::Cancelled);
  calls = 0;
  o.progress = [&](const morphage::Progress&) { ++calls; return true; };
  CHECK_NOTHROW(PCAModel<double>::build(X, o));
  CHECK(calls > 4);
  CHECK_THROWS_AS(PCAModel<double>(Eigen::VectorXd::Zero(3), Eigen::MatrixXd::Zero(3, 2), Eigen::VectorXd::Ones(3)),
                  morphage::InvalidArgument);
}
