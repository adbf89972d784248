#!/usr/bin/env bash
# Installs dependencies, fetches the real data, configures, builds and runs the default test
# suite (everything but [slow]). Usage: scripts/test.sh [preset]   (default preset: "default")
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-default}"
bash scripts/install-deps.sh
bash scripts/fetch-data.sh
jobs="$(nproc)"
cmake --preset "$preset" -G Ninja
cmake --build --preset "$preset" -j "$jobs"
ctest --preset "$preset" -j "$jobs"
