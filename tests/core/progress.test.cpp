// Progress callbacks: a callback returning false cancels with Cancelled; no callback is allowed.
#include <morphage/core/error.hpp>
#include <morphage/core/progress.hpp>

#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("progress callback cancels with Cancelled", "[core][progress]") {
  int seen = 0;
  ProgressCallback cb = [&](const Progress& p) { ++seen; return p.done < 3; };
  CHECK_NOTHROW(reportProgress(cb, "stage", 1, 10));
  CHECK_THROWS_AS(reportProgress(cb, "stage", 3, 10), Cancelled);
  CHECK(seen == 2);
  CHECK_NOTHROW(reportProgress(ProgressCallback{}, "none", 1, 1));
}
