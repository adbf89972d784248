#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with clang (no CMake needed) and runs each one for
# the given number of seconds (default 60) on a small seed corpus it writes itself.
#   scripts/fuzz.sh [seconds] [target...]      targets: obj ply off npy image json inr libsvm landmarks
#                                              cameras lights scene hdr curves model_dirs (default: all)
# Each target also starts from its corpus kept in the tree, tests/fuzz/corpus/<target>/ (a crash
# found is added there as a test case).
# Crashes, leaks and timeouts make the script fail; reproducers land in build/fuzz/<target>/.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
SECONDS_PER_TARGET=${1:-60}
shift || true
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(obj ply off npy image json inr libsvm landmarks cameras lights scene hdr curves model_dirs)
CXX=${FUZZ_CXX:-}
if [ -z "$CXX" ]; then
  for c in clang++ clang++-16 clang++-15 clang++-14; do
    if command -v "$c" >/dev/null 2>&1; then CXX=$c; break; fi
  done
fi
[ -n "$CXX" ] || { echo "fuzz.sh: clang++ not found (Debian: clang)" >&2; exit 2; }
OUT=$ROOT/build/fuzz
mkdir -p "$OUT"
EIGEN=$(pkg-config --cflags-only-I eigen3 2>/dev/null | sed 's/-I//' | awk '{print $1}')
[ -n "$EIGEN" ] || EIGEN=/usr/include/eigen3
STB=/usr/include/stb
[ -f "$STB/stb_image.h" ] || STB=/usr/include

seed() {  # seed corpus per target, small valid and near-valid files
  local t=$1 d=$OUT/$t/seeds
  mkdir -p "$d"
  case $t in
    obj)
      printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' > "$d/tri.obj"
      printf 'mtllib a.mtl\nv 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 1 1 0 0 0 1\nv 0 1 0 1 1 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nusemtl m\nf 1/1/1 2/2/1 3/3/1 4/4/1\nf -1/-1/-1 -2/-2/-1 -3/-3/-1\n' > "$d/quad.obj"
      printf 'v 1e-3 -2.5E+2 .5\nv 0 0 \\\n 1\nv 3 3 3\nvt 0.5\nf 1/1 2/1 3/1\nf 1//1 2 3\ng x\ns off\n# c\n' > "$d/misc.obj" ;;
    ply)
      printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n3 0 1 2\n' > "$d/ascii.ply"
      { printf 'ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty float u\nproperty float v\nelement face 1\nproperty list uchar uint vertex_indices\nproperty list uchar float texcoord\nend_header\n'
        printf '\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00'
        printf '\x00\x00\x80\x3f\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x80\x3f\x00\x00\x00\x00'
        printf '\x00\x00\x00\x00\x00\x00\x80\x3f\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x80\x3f'
        printf '\x03\x00\x00\x00\x00\x01\x00\x00\x00\x02\x00\x00\x00'
        printf '\x06\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x80\x3f\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x80\x3f'; } > "$d/binary.ply"
      { printf 'ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nelement edge 1\nproperty int a\nelement face 1\nproperty list int short vertex_index\nend_header\n'
        head -c 72 /dev/zero; printf '\x00\x00\x00\x07\x00\x00\x00\x03\x00\x00\x00\x01\x00\x02'; } > "$d/be.ply" ;;
    off)
      printf 'OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' > "$d/tri.off"
      printf '# c\nCOFF 4 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255\n0 1 0 9 9 9 255\n4 0 1 2 3\n' > "$d/coff.off"
      printf 'STCNOFF\n3 1 0\n0 0 0 0 0 1 1 0 0 0 0\n1 0 0 0 0 1 0 1 0 1 0\n0 1 0 0 0 1 0 0 1 0 1\n3 0 1 2 1 1 1\n' > "$d/stcnoff.off" ;;
    npy)
      if command -v python3 >/dev/null && python3 -c 'import numpy' 2>/dev/null; then
        python3 - "$d" <<'PY'
import numpy as np, sys
d = sys.argv[1]
np.save(d + '/f4.npy', np.arange(6, dtype=np.float32).reshape(2, 3))
np.save(d + '/f8F.npy', np.asfortranarray(np.arange(6, dtype=np.float64).reshape(3, 2)))
np.save(d + '/be.npy', np.arange(4, dtype='>i8'))
np.save(d + '/u1.npy', np.arange(5, dtype=np.uint8))
np.save(d + '/i4.npy', np.int32(7))
PY
      else
        printf "\x93NUMPY\x01\x00\x76\x00{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }                                                         \n" > "$d/f8.npy"
        head -c 16 /dev/zero >> "$d/f8.npy"
      fi ;;
    image)
      # tiny PNGs (8-bit RGB, 16-bit gray, palette, interlaced) and a JPEG, written by a helper
      "$CXX" -std=c++17 -O1 -I"$ROOT/include" -isystem "$EIGEN" -isystem "$STB" -x c++ - -o "$OUT/make_image_seeds" <<'CPP'
#include <morphage/io/image_io.hpp>
#include <cstdio>
int main(int, char** argv) {
  std::string d = argv[1];
  morphage::Image<std::uint8_t> rgb(7, 5, 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb.data()[i] = std::uint8_t(i * 29);
  morphage::writePNG(d + "/rgb.png", rgb);
  morphage::Image<std::uint16_t> g(4, 3, 1);
  for (std::size_t i = 0; i < g.size(); ++i) g.data()[i] = std::uint16_t(i * 5000);
  morphage::writePNG(d + "/g16.png", g);
  morphage::Image<std::uint8_t> ga(3, 3, 2, 200);
  morphage::writePNG(d + "/ga.png", ga);
  std::string jpg;
  stbi_write_jpg_to_func([](void* c, void* p, int n) { static_cast<std::string*>(c)->append(static_cast<char*>(p), std::size_t(n)); }, &jpg, 8, 8, 3, rgb.data(), 80);
  std::FILE* f = std::fopen((d + "/a.jpg").c_str(), "wb");
  std::fwrite(jpg.data(), 1, jpg.size(), f);
  std::fclose(f);
}
CPP
      "$OUT/make_image_seeds" "$d"
      if command -v python3 >/dev/null && python3 -c 'import PIL' 2>/dev/null; then
        python3 - "$d" <<'PY'
import sys
from PIL import Image
d = sys.argv[1]
im = Image.new('RGB', (9, 6), (10, 200, 30))
im.convert('P', palette=Image.ADAPTIVE, colors=4).save(d + '/pal.png')
im.save(d + '/prog.jpg', quality=50, progressive=True)
Image.new('L', (5, 5), 77).save(d + '/gray.jpg')
PY
      fi ;;
  esac
}

status=0
for t in "${TARGETS[@]}"; do
  src=$ROOT/tests/fuzz/fuzz_$t.cpp
  [ -f "$src" ] || { echo "fuzz.sh: no target $t" >&2; exit 2; }
  echo "== fuzz_$t: building"
  mkdir -p "$OUT/$t/corpus"
  "$CXX" -std=c++17 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
    -I"$ROOT/include" -isystem "$EIGEN" -isystem "$STB" "$src" -o "$OUT/fuzz_$t"
  seed "$t"
  echo "== fuzz_$t: running ${SECONDS_PER_TARGET}s"
  if ! (cd "$OUT/$t" && ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0 \
        "$OUT/fuzz_$t" -max_total_time="$SECONDS_PER_TARGET" -timeout=10 -rss_limit_mb=2048 \
        -max_len=65536 -print_final_stats=1 corpus seeds $( [ -d "$ROOT/tests/fuzz/corpus/$t" ] && echo "$ROOT/tests/fuzz/corpus/$t" ) \
        > "$OUT/$t/log.txt" 2>&1); then
    echo "== fuzz_$t: FAILED (see $OUT/$t/log.txt)"
    tail -n 40 "$OUT/$t/log.txt"
    status=1
  else
    echo "== fuzz_$t: ok ($(grep -E 'stat::number_of_executed_units' "$OUT/$t/log.txt" | awk '{print $2}') runs)"
  fi
done
exit $status
