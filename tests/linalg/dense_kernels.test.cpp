// The AVX-512 products behind PCA builds (avx512Gemm, avx512GemmTransposedA and avx512GramLower
// of linalg/dense_kernels.hpp) against a brute-force long-double triple loop: odd sizes that
// exercise every register-tile and block edge, the in-place form, empty dimensions, untouched
// memory around the result, and cancellation.
#include <morphage/core/error.hpp>
#include <morphage/core/random.hpp>
#include <morphage/linalg/dense_kernels.hpp>

#include <Eigen/Core>

#include <cmath>
#include <stdexcept>

#include "support/test_support.hpp"

#if defined(MORPHAGE_HAVE_AVX512_KERNELS)

using morphage::avx512Gemm;
using morphage::avx512GemmTransposedA;
using morphage::avx512GramLower;

namespace {

Eigen::MatrixXd gaussian(Eigen::Index r, Eigen::Index c, morphage::Random& rng) {
  Eigen::MatrixXd M(r, c);
  for (Eigen::Index j = 0; j < c; ++j)
    for (Eigen::Index i = 0; i < r; ++i) M(i, j) = rng.normal();
  return M;
}

/// Largest |C - A B| relative to sum_p |A(i, p) B(p, j)|, in long double. Any summation order
/// keeps this below k u (Higham's gamma_k, u = 2^-53), the bound the checks use.
double productError(const Eigen::MatrixXd& C, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, Eigen::Index m,
                    Eigen::Index n, Eigen::Index k, bool lowerOnly) {
  double worst = 0;
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = lowerOnly ? j : 0; i < m; ++i) {
      long double s = 0, scale = 0;
      for (Eigen::Index p = 0; p < k; ++p) {
        s += (long double)A(i, p) * (long double)B(p, j);
        scale += std::fabs((long double)A(i, p) * (long double)B(p, j));
      }
      const double e = double(std::fabs((long double)C(i, j) - s) / (scale > 0 ? scale : 1.0L));
      worst = std::max(worst, e);
    }
  return worst;
}

/// False (with a warning in the report) on processors without AVX-512F: nothing to check there.
bool processorHasAvx512() {
  if (morphage::avx512KernelsSupported()) return true;
  WARN("this processor has no AVX-512F: nothing to check");
  return false;
}

}  // namespace

TEST_CASE("avx512::gemm, gemmTransposedA and gramLower equal a brute-force product at every edge", "[linalg][avx512]") {
  if (!processorHasAvx512()) return;
  morphage::Random rng(20261213);
  struct Size {
    Eigen::Index m, n, k;
  };
  // Tile edges (24 x 8), block edges (144 rows, 256/384 deep, 128-column chunks) and degenerate
  // sizes.
  const Size sizes[] = {{1, 1, 1},    {24, 8, 1},   {25, 9, 2},    {23, 7, 255}, {144, 16, 256}, {145, 17, 257},
                        {289, 3, 513}, {7, 40, 769}, {300, 33, 100}, {48, 24, 385}, {50, 200, 400}, {0, 5, 3}, {5, 0, 3}};
  for (const Size s : sizes) {
    CAPTURE(s.m, s.n, s.k);
    // Leading dimensions larger than the sizes, and a guard value around the result.
    const Eigen::MatrixXd A = gaussian(s.m + 3, s.k, rng), B = gaussian(s.k + 2, s.n, rng);
    Eigen::MatrixXd C = Eigen::MatrixXd::Constant(s.m + 5, s.n, 7.0);
    avx512Gemm(long(s.m), long(s.n), long(s.k), A.data(), long(A.rows()), B.data(), long(B.rows()), C.data(),
               long(C.rows()));
    const double bound = double(std::max<Eigen::Index>(s.k, 1)) * 0x1p-53;
    CHECK(productError(C, A, B, s.m, s.n, s.k, false) < bound);
    CHECK((C.bottomRows(5).array() == 7.0).all());

    // The same product from A's transpose (a k x m column-major At, the projection's form).
    const Eigen::MatrixXd At = A.topRows(s.m).transpose();
    Eigen::MatrixXd Ct = Eigen::MatrixXd::Constant(s.m + 5, s.n, 7.0);
    avx512GemmTransposedA(long(s.m), long(s.n), long(s.k), At.data(), long(At.rows()), B.data(), long(B.rows()),
                          Ct.data(), long(Ct.rows()));
    CHECK(productError(Ct, A, B, s.m, s.n, s.k, false) < bound);
    CHECK((Ct.bottomRows(5).array() == 7.0).all());
    // With a row offset subtracted while packing B: bit-identical to centring B first.
    if (s.k > 0) {
      const Eigen::VectorXd offset = gaussian(s.k, 1, rng);
      Eigen::MatrixXd Bc = B;
      Bc.topRows(s.k).colwise() -= offset;
      Eigen::MatrixXd Co(s.m, s.n), Cc(s.m, s.n);
      avx512GemmTransposedA(long(s.m), long(s.n), long(s.k), At.data(), long(At.rows()), B.data(), long(B.rows()),
                            Co.data(), long(s.m), offset.data());
      avx512GemmTransposedA(long(s.m), long(s.n), long(s.k), At.data(), long(At.rows()), Bc.data(),
                            long(Bc.rows()), Cc.data(), long(s.m));
      CHECK(Co == Cc);
    }

    // Gram of a k x m matrix (m columns): lower triangle of A^T A.
    const Eigen::MatrixXd D = gaussian(s.k + 4, s.m, rng);
    Eigen::MatrixXd G = Eigen::MatrixXd::Constant(s.m + 2, s.m, 7.0);
    avx512GramLower(long(s.m), long(s.k), D.data(), long(D.rows()), G.data(), long(G.rows()));
    const Eigen::MatrixXd Dt = D.transpose();
    CHECK(productError(G, Dt, D, s.m, s.m, s.k, true) < bound);
    CHECK((G.bottomRows(2).array() == 7.0).all());
  }
}

TEST_CASE("avx512::gemm: zero depth gives zeros; in place overwrites its input correctly", "[linalg][avx512]") {
  if (!processorHasAvx512()) return;
  morphage::Random rng(5);
  Eigen::MatrixXd C = Eigen::MatrixXd::Constant(10, 4, 3.0);
  avx512Gemm(10, 4, 0, nullptr, 10, nullptr, 1, C.data(), 10);
  CHECK((C.array() == 0.0).all());

  // The PCA basis: U = X V written over the first columns of X (n x m, n = 1000 rows over
  // several 144-row blocks), with progress reported as blocks finish.
  const Eigen::MatrixXd X0 = gaussian(1000, 77, rng), V = gaussian(77, 70, rng);
  Eigen::MatrixXd X = X0;
  long calls = 0, last = -1;
  bool increasing = true;
  avx512Gemm(1000, 70, 77, X.data(), 1000, V.data(), 77, X.data(), 1000, [&](long done, long total) {
    CHECK(total == 1000);
    increasing = increasing && done > last;
    last = done;
    ++calls;
  });
  CHECK(calls >= 1);
  CHECK(increasing);
  CHECK(last == 1000);  // the last report is the whole
  CHECK(productError(X, X0, V, 1000, 70, 77, false) < 77 * 0x1p-53);
  CHECK(X.rightCols(7) == X0.rightCols(7));  // columns past the result are left alone

  // A callback that throws stops the product and the exception reaches the caller.
  Eigen::MatrixXd Y = X0;
  CHECK_THROWS_AS(avx512Gemm(1000, 70, 77, Y.data(), 1000, V.data(), 77, Y.data(), 1000,
                             [](long done, long) {
                               if (done > 0) throw morphage::Cancelled("basis");
                             }),
                  morphage::Cancelled);
}

#endif  // MORPHAGE_HAVE_AVX512_KERNELS
