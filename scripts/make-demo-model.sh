#!/usr/bin/env bash
# Builds the SYNTHETIC demo aging model (issue 16):
#   scripts/make-demo-model.sh [DIR]        DIR defaults to out/demo-model
# 1. scripts/tools/make_population.py writes a synthetic population (80 registered faces with
#    1024^2 textures, ages 20-85, weights 50-110 kg, wrinkle curves, skin detail, a held-out
#    demo face) to DIR/population. It is generated, not measured (see the script's header).
# 2. `morphage aging build-model` builds the aging model from it into DIR/model.
# MORPHAGE names the morphage binary (default build/release/bin/morphage); it is also used by
# step 1 for `morphage wrinkles synth-curves`. PYTHON names the Python 3 (needs numpy, scipy, PIL).
# Re-running regenerates both steps from scratch (the population is written aside and renamed
# into place; same seed -> same files).
set -euo pipefail
cd "$(dirname "$0")/.."
die() { echo "make-demo-model: $*" >&2; exit 1; }

dir=${1:-out/demo-model}
[[ $# -le 1 ]] || die "usage: scripts/make-demo-model.sh [DIR]"
MORPHAGE=${MORPHAGE:-build/release/bin/morphage}
export MORPHAGE
# PYTHON overrides; else python3 if it has numpy, scipy and PIL, else the system /usr/bin/python3
# (where scripts/install-deps.sh puts them)
has_modules() { "$1" -c 'import numpy, scipy, PIL' >/dev/null 2>&1; }
if [[ -z "${PYTHON:-}" ]]; then
  PYTHON=python3
  if ! has_modules python3 && [[ -x /usr/bin/python3 ]] && has_modules /usr/bin/python3; then PYTHON=/usr/bin/python3; fi
fi

[[ -x "$MORPHAGE" ]] || die "morphage binary '$MORPHAGE' not found; build it (cmake --preset release && cmake --build build/release --target morphage_cli) or set MORPHAGE=/path/to/morphage"
"$MORPHAGE" wrinkles synth-curves --help >/dev/null 2>&1 ||
  die "'$MORPHAGE' has no 'wrinkles synth-curves' command; rebuild it"
"$MORPHAGE" aging build-model --help >/dev/null 2>&1 ||
  die "'$MORPHAGE' has no 'aging build-model' command (an older build?); rebuild morphage_cli or set MORPHAGE"
has_modules "$PYTHON" ||
  die "$PYTHON needs numpy, scipy and PIL (scripts/install-deps.sh installs them)"

mkdir -p "$dir"
echo "== synthetic population -> $dir/population"
"$PYTHON" scripts/tools/make_population.py --out "$dir/population" --faces 80 --seed 1 --texture-size 1024 \
  --morphage "$MORPHAGE"
echo "== aging model -> $dir/model"
"$MORPHAGE" aging build-model --population "$dir/population" --out-dir "$dir/model"
echo "make-demo-model: done ($dir/population, $dir/model)"
