#!/usr/bin/env bash
# The demo: installs what it needs, fetches the real data, builds the Release preset and runs the
# most end-to-end jobs the library can do on bundled data, writing pictures and reports to out/.
#   scripts/demo.sh            everything
#   scripts/demo.sh --no-deps  skip scripts/install-deps.sh (dependencies already present)
# Makes the synthetic demo aging model and runs `morphage age` with it (out/progression.png, the
# README's picture), runs `morphage info` on the committed real meshes, then every example program
# (build/release/bin/example_*) with out/ as its argument; examples that do not exist yet are
# simply not run. A build or run failure is reported at the end and makes the exit status 1.
set -uo pipefail
cd "$(dirname "$0")/.."
root=$PWD
deps=1
[[ "${1:-}" == "--no-deps" ]] && deps=0

say() { printf '\n== %s\n' "$*"; }
die() { echo "demo: $*" >&2; exit 1; }
failures=()

if ((deps)); then
  say "dependencies (scripts/install-deps.sh)"
  bash scripts/install-deps.sh || die "installing the dependencies failed"
fi
say "real data (scripts/fetch-data.sh)"
bash scripts/fetch-data.sh || die "scripts/fetch-data.sh failed"

say "configure (cmake --preset release -G Ninja)"
cmake --preset release -G Ninja >/dev/null || die "configuring the release preset failed"
bindir=build/release/bin
jobs=$(nproc 2>/dev/null || echo 2)

# The examples the build system knows about (examples/NNN_name/ -> target example_NNN_name).
mapfile -t examples < <(ninja -C build/release -t targets all 2>/dev/null |
                        sed -n 's/^\(example_[^:]*\): .*/\1/p' | sort -u)
say "build morphage_cli and ${#examples[@]} example(s)"
cmake --build build/release -j "$jobs" --target morphage_cli || die "building the morphage command failed"
if ((${#examples[@]})); then
  if ! cmake --build build/release -j "$jobs" --target "${examples[@]}"; then
    # Build them one by one so one broken example does not hide the others.
    for t in "${examples[@]}"; do
      cmake --build build/release -j "$jobs" --target "$t" >/dev/null 2>&1 || failures+=("build $t")
    done
  fi
fi

mkdir -p out/logs
touch out/.demo-start

say "the main job: morphage age on the SYNTHETIC demo model (scripts/make-demo-model.sh)"
# A synthetic population around the canonical face (documented generators, not measured data),
# the aging model built from it, and one held-out 30-year-old face aged to 45..75.
if MORPHAGE="$bindir/morphage" bash scripts/make-demo-model.sh out/demo-model >out/logs/make-demo-model.log 2>&1; then
  start=$(date +%s)
  if "$bindir/morphage" age --model out/demo-model/model --face out/demo-model/population/demo_face.obj \
       --texture out/demo-model/population/demo_face.png --age 30 --to 45,55,65,75 --seed 0 --size 1024 \
       --out-dir out/age; then
    cp out/age/progression.png out/progression.png
    echo "-- out/progression.png, out/age/progression.html ($(( $(date +%s) - start )) s)"
  else
    failures+=("morphage age")
  fi
else
  echo "FAILED (see out/logs/make-demo-model.log)"
  tail -n 5 out/logs/make-demo-model.log | sed 's/^/     /'
  failures+=("make-demo-model")
fi
say "morphage info on the committed real meshes"
for f in tests/data/canonical_face.obj tests/data/cyberware/{josie,paul,rikk}.obj; do
  name=$(basename "$f" .obj)
  echo "-- morphage info $f"
  if "$bindir/morphage" info "$f" | tee "out/info_$name.txt"; then :; else failures+=("morphage info $f"); fi
done
if [[ -f build/data/meshes/bunny00.off ]]; then
  echo "-- morphage info build/data/meshes/bunny00.off"
  "$bindir/morphage" info build/data/meshes/bunny00.off | tee out/info_bunny00.txt || failures+=("morphage info bunny00.off")
fi

say "examples"
ran=0
for exe in "$bindir"/example_*; do
  [[ -x $exe ]] || continue
  name=$(basename "$exe")
  printf -- '-- %s out/ ... ' "$name"
  start=$(date +%s)
  if "$exe" out/ >"out/logs/$name.log" 2>&1; then
    echo "ok ($(( $(date +%s) - start )) s)"
  else
    echo "FAILED (see out/logs/$name.log)"
    tail -n 5 "out/logs/$name.log" | sed 's/^/     /'
    failures+=("run $name")
  fi
  ran=$((ran + 1))
done
((ran)) || echo "(no example programs built yet)"

say "results in out/"
find out -maxdepth 2 -type f \( -name '*.png' -o -name '*.txt' -o -name '*.json' -o -name '*.obj' \) \
  -newer out/.demo-start -printf '%TT  %8s  %p\n' 2>/dev/null | sort -k3 | sed 's/\.[0-9]*  / /' | head -n 200
if ((${#failures[@]})); then
  echo
  echo "demo: ${#failures[@]} step(s) failed:" >&2
  printf '  - %s\n' "${failures[@]}" >&2
  exit 1
fi
echo
echo "demo: done; pictures and reports are in $root/out/"
