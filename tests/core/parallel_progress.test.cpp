// ParallelProgress: reports from the calling thread only, strictly increasing, always ends at
// the total (even when the calling thread finished no unit), and a cancel stops every thread.
#include <morphage/core/error.hpp>
#include <morphage/core/parallel_for.hpp>
#include <morphage/core/parallel_progress.hpp>

#include <vector>

#include "support/test_support.hpp"

using namespace morphage;

TEST_CASE("ParallelProgress reports increasing counts from the calling thread and ends at the total",
          "[core][parallel][progress]") {
  std::vector<std::size_t> seen;
  bool offThread = false;
  const ProgressCallback cb = [&](const Progress& p) {
    offThread = offThread || !onCallingThread();
    seen.push_back(p.done);
    CHECK(p.stage == "units");
    CHECK(p.total == 1000);
    return true;
  };
  ParallelProgress prog(cb, "units", 1000);
  parallel_for<int>(0, 1000, [&](int) { prog.tick(); });
  prog.finish();
  CHECK_FALSE(offThread);
  REQUIRE_FALSE(seen.empty());
  CHECK(seen.back() == 1000);
  for (std::size_t i = 1; i < seen.size(); ++i) CHECK(seen[i] > seen[i - 1]);
}

TEST_CASE("ParallelProgress: a cancel is heard when the calling thread did no unit", "[core][parallel][progress]") {
  // Only the other threads tick (with one thread, nobody does): finish() must still ask.
  const ProgressCallback cancelAfterStart = [](const Progress& p) { return p.done == 0; };
  ParallelProgress prog(cancelAfterStart, "units", 64);
  parallel_for<int>(0, 64, [&](int) {
    if (!onCallingThread()) prog.tick();
  });
  CHECK_THROWS_AS(prog.finish(), Cancelled);
}

TEST_CASE("ParallelProgress: after a cancel every tick throws", "[core][parallel][progress]") {
  int calls = 0;
  const ProgressCallback stop = [&](const Progress&) {
    ++calls;
    return false;
  };
  ParallelProgress prog(stop, "units", 10);
  CHECK_THROWS_AS(prog.tick(), Cancelled);
  CHECK_THROWS_AS(prog.tick(), Cancelled);
  CHECK(calls == 1);  // the callback is not asked again once it said stop
  // No callback: ticks and finish are free and never throw.
  ParallelProgress quiet(ProgressCallback{}, "units", 10);
  for (int i = 0; i < 20; ++i) quiet.tick();
  CHECK_NOTHROW(quiet.finish());
}
