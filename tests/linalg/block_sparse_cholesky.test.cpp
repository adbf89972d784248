// BlockSparseCholesky (4 x 4 blocks on a graph pattern) against a dense Cholesky solve, with
// refactorisation on the same pattern and the float instantiation.
#include <morphage/core/random.hpp>
#include <morphage/linalg/block_sparse_cholesky.hpp>

#include <Eigen/Dense>

#include <utility>
#include <vector>

#include "support/test_support.hpp"

using namespace morphage;

namespace {

template <class S>
BlockSymmetricMatrix<S, 4> randomBlockMatrix(int n, std::vector<std::pair<int, int>>& edges, Random& rng) {
  edges.clear();
  for (int i = 1; i < n; ++i) {
    edges.emplace_back(int(rng.uniformInt(std::uint64_t(i))), i);  // a random tree keeps it connected
    if (i > 2 && rng.uniform() < 0.7) edges.emplace_back(i, int(rng.uniformInt(std::uint64_t(i))));
  }
  BlockSymmetricMatrix<S, 4> A;
  A.edges = edges;
  A.diagonal.assign(std::size_t(n), Eigen::Matrix<S, 4, 4>::Zero());
  for (const auto& e : edges) {
    Eigen::Matrix<S, 4, 4> M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = S(rng.uniform(-1, 1));
    A.offDiagonal.push_back(M);
    // diagonal dominance keeps it SPD: add |M| row sums to both ends
    const S s = M.cwiseAbs().rowwise().sum().maxCoeff() + M.cwiseAbs().colwise().sum().maxCoeff();
    A.diagonal[std::size_t(e.first)].diagonal().array() += s;
    A.diagonal[std::size_t(e.second)].diagonal().array() += s;
  }
  for (int i = 0; i < n; ++i) {
    Eigen::Matrix<S, 4, 4> Q;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) Q(r, c) = S(rng.uniform(-1, 1));
    A.diagonal[std::size_t(i)] += Q * Q.transpose() + Eigen::Matrix<S, 4, 4>::Identity() * S(0.1);
  }
  return A;
}

}  // namespace

TEST_CASE("BlockSparseCholesky matches a dense Cholesky solve", "[linalg][solver]") {
  Random rng(7);
  for (int n : {1, 2, 5, 40, 300}) {
    std::vector<std::pair<int, int>> edges;
    const auto A = randomBlockMatrix<double>(n, edges, rng);
    BlockSparseCholesky<double, 4> chol;
    chol.analyzePattern(n, edges);
    REQUIRE(chol.factorize(A));
    Eigen::MatrixXd B = Eigen::MatrixXd::Random(4 * n, 3);
    const Eigen::MatrixXd X = chol.solve(B);
    const Eigen::MatrixXd D = Eigen::MatrixXd(A.toSparse());
    const Eigen::MatrixXd Xd = D.llt().solve(B);
    CHECK((X - Xd).norm() / Xd.norm() < 1e-10);
    // refactorise with new values on the same pattern
    auto A2 = A;
    for (auto& d : A2.diagonal) d *= 2.0;
    for (auto& o : A2.offDiagonal) o *= 0.5;
    REQUIRE(chol.factorize(A2));
    const Eigen::MatrixXd X2 = chol.solve(B);
    CHECK((A2.multiply(X2) - B).norm() / B.norm() < 1e-10);
  }
  // float version agrees to float precision
  std::vector<std::pair<int, int>> edges;
  const auto Af = randomBlockMatrix<float>(200, edges, rng);
  BlockSparseCholesky<float, 4> cf;
  cf.analyzePattern(200, edges);
  REQUIRE(cf.factorize(Af));
  Eigen::MatrixXf B = Eigen::MatrixXf::Random(800, 2);
  CHECK((Af.multiply(cf.solve(B)) - B).norm() / B.norm() < 1e-4);
  // an indefinite matrix is reported, not returned as garbage
  auto Abad = Af;
  Abad.diagonal[3] = -Abad.diagonal[3];
  CHECK_FALSE(cf.factorize(Abad));
  CHECK(cf.info() == Eigen::NumericalIssue);
  CHECK_THROWS_AS(cf.solve(B), InvalidArgument);
  CHECK_THROWS_AS(cf.analyzePattern(3, {{0, 3}}), InvalidArgument);
}
