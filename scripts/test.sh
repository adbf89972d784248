#!/usr/bin/env bash
# Installs dependencies, fetches the real data, configures, builds and runs the default test
# suite (everything but [slow]). Usage: scripts/test.sh [preset]   (default preset: "default")
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-default}"
bash scripts/install-deps.sh
bash scripts/fetch-data.sh
jobs="$(nproc)"
# The test build leaves out what no test runs - the benchmarks (scripts/bench.sh builds them), the
# numbered example programs (scripts/demo.sh) and the C++17 header check (CI checks every header
# alone under C++20) - so CI stays within its 45 minutes on 2 cores.
cmake --preset "$preset" -G Ninja -DMORPHAGE_BUILD_BENCHMARKS=OFF -DMORPHAGE_BUILD_EXAMPLE_PROGRAMS=OFF \
  -DMORPHAGE_HEADER_CHECK_IN_ALL=OFF
cmake --build --preset "$preset" -j "$jobs"
ctest --preset "$preset" -j "$jobs"
