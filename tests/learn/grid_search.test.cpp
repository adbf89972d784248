// Cross-validation and grid search: deterministic, balanced k-fold assignment, grid.py's
// inclusive ranges, and a grid search that picks a good cell reproducibly.
#include <morphage/core/error.hpp>
#include <morphage/learn/grid_search.hpp>

#include <algorithm>
#include <vector>

#include "learn/learn_support.hpp"
#include "support/test_support.hpp"

using namespace morphage;
using learntest::makeData;
using learntest::RowMatrix;

TEST_CASE("k-fold assignment is deterministic and balanced; ranges follow grid.py", "[learn][cv]") {
  const auto a = kFoldAssignment(103, 10, 7), b = kFoldAssignment(103, 10, 7);
  const auto c = kFoldAssignment(103, 10, 8);
  REQUIRE(a == b);
  REQUIRE(a != c);
  std::vector<int> count(10, 0);
  for (int f : a) ++count[std::size_t(f)];
  for (int k : count) REQUIRE((k == 10 || k == 11));
  REQUIRE(rangeInclusive(-5, 15, 2).size() == 11);
  REQUIRE(rangeInclusive(3, -15, -2).back() == -15);
  REQUIRE(rangeInclusive(0, 1, 0.25).size() == 5);
  CHECK_THROWS_AS(rangeInclusive(0, 1, -1), InvalidArgument);
}

TEST_CASE("grid search with cross-validation picks a good cell, reproducibly", "[learn][cv]") {
  RowMatrix X;
  Eigen::VectorXd y;
  makeData(160, 6, 31, X, y, 0.3);
  const auto res = gridSearchNuSVR(X, y, {-1, 3, 7}, {-7, -3, 1}, {0.5}, 5, 1);
  REQUIRE(res.cells.size() == 9);
  // The best cell explains the signal far better than the worst.
  double worst = 0;
  for (const auto& c : res.cells) worst = std::max(worst, c.mse);
  REQUIRE(res.cells[res.best].mse < 0.5 * worst);
  REQUIRE(res.cells[res.best].correlation > 0.8);
  // Same seed, same numbers (thread count does not matter: cells are independent).
  const auto again = gridSearchNuSVR(X, y, {-1, 3, 7}, {-7, -3, 1}, {0.5}, 5, 1);
  for (std::size_t i = 0; i < res.cells.size(); ++i) REQUIRE(again.cells[i].mse == res.cells[i].mse);
}
