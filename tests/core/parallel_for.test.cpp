// parallel_for: every index exactly once, exceptions reach the caller, empty ranges.
#include <morphage/core/error.hpp>
#include <morphage/core/parallel_for.hpp>

#include <algorithm>
#include <vector>

#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("parallel_for visits each index once and rethrows", "[core][parallel]") {
  std::vector<int> hits(10000, 0);
  parallel_for<int>(0, 10000, [&](int i) { hits[std::size_t(i)] += 1; });
  CHECK(std::all_of(hits.begin(), hits.end(), [](int h) { return h == 1; }));
  CHECK_THROWS_AS(parallel_for<int>(0, 100, [](int i) { if (i == 57) throw InvalidArgument("57"); }), InvalidArgument);
  int calls = 0;
  parallel_for<int>(5, 5, [&](int) { ++calls; });
  CHECK(calls == 0);
}
