#!/usr/bin/env bash
# Builds the Release preset and runs the Google Benchmark programs, each with its naive or peer
# baseline in the same binary (ratios are read within one run; absolute times drift).
#   scripts/bench.sh [module ...]     e.g. scripts/bench.sh io model   (default: all)
# Installs the large peer libraries too (ITK), so peer comparisons are not skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh --peers
bash scripts/fetch-data.sh
cmake --preset release -G Ninja
mods=("$@")
if ((${#mods[@]} == 0)); then
  for f in benchmarks/*.cpp; do mods+=("$(basename "$f" .cpp)"); done
fi
for m in "${mods[@]}"; do
  cmake --build --preset release -j "$(nproc)" --target "bench_$m"
done
mkdir -p out/bench
for m in "${mods[@]}"; do
  echo "== bench_$m"
  "build/release/bin/bench_$m" --benchmark_out="out/bench/$m.json" --benchmark_out_format=json
done
# Whole commands as processes against numpy and LIBSVM (issues 3 and 4).
cmake --build --preset release -j "$(nproc)" --target morphage_cli
/usr/bin/python3 benchmarks/cli_vs_peers.py build/release/bin/morphage | tee out/bench/cli_vs_peers.txt
