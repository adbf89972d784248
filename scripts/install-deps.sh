#!/usr/bin/env bash
# Installs every Debian package morphage uses. Idempotent: already-installed packages are skipped.
#   scripts/install-deps.sh           build + test dependencies (what scripts/test.sh needs)
#   scripts/install-deps.sh --peers   also the large peer libraries used only by benchmarks (ITK)
set -euo pipefail

core=(
  build-essential cmake ninja-build pkg-config git ccache
  libeigen3-dev libnanoflann-dev libstb-dev      # the library's own dependencies
  catch2 libbenchmark-dev libcli11-dev   # tests, benchmarks, the CLI
  libhdf5-dev libmatio-dev libopenblas-dev liblapacke-dev   # optional backends (statismo HDF5, BFM .mat, BLAS)
  libomp-14-dev clang libclang-rt-14-dev         # OpenMP for clang, libFuzzer and sanitizers
  python3-numpy python3-scipy python3-h5py python3-pil python3-opencv python3-sklearn  # independent references in tests, benchmark peers
  libsvm-tools libtinyobjloader-dev              # peers: LIBSVM (svm-train/svm-predict), tinyobjloader
  inventor-clients                               # ivcat, converts the Cyberware heads (fetch-data.sh)
  doxygen
  chromium                                       # headless browser for the progression page test
)
peers=(libinsighttoolkit5-dev libosmesa6-dev libembree-dev)

want=("${core[@]}")
[[ "${1:-}" == "--peers" ]] && want+=("${peers[@]}")

missing=()
for p in "${want[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
echo "install-deps: all ${#want[@]} packages present"

# puppeteer-core for tests/browser (the progression page test), pinned by its package-lock.json;
# it drives the Debian chromium above and downloads no browser. Only when node and npm are present,
# and only when node_modules is older than the lock file.
browser_dir="$(cd "$(dirname "$0")/.." && pwd)/tests/browser"
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  # Machines here ship Node.js; a bare Debian gets its own (puppeteer-core 24 needs Node >= 18).
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO="sudo"
  echo "install-deps: installing Debian nodejs npm for the browser test"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends nodejs npm || true
fi
if command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1; then
  if [[ "$browser_dir/node_modules/.package-lock.json" -nt "$browser_dir/package-lock.json" ]]; then
    echo "install-deps: tests/browser/node_modules is up to date"
  else
    echo "install-deps: npm ci --prefix tests/browser --no-audit --no-fund (puppeteer-core for the browser test)"
    PUPPETEER_SKIP_DOWNLOAD=1 npm ci --prefix "$browser_dir" --no-audit --no-fund
  fi
else
  echo "install-deps: node/npm not found: tests/browser (progression_page_browser) cannot run"
fi
