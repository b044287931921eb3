#!/usr/bin/env bash
# Builds the side-by-side reference for make bench: lbmpy's generated D3Q19 AA
# kernels (the waLBerla project's code generator) in the harness of
# ../shared/peers/lbmpy-bench, with GCC as that harness is meant to be built
# (clang compiles the same kernels to about 60% of GCC's speed here). The
# harness ships AVX-512 kernels; on a machine without AVX-512 the kernels are
# generated for AVX2 with lbmpy from PyPI (tests/bench/lbmpy_avx2.py).
# Prints the directory holding bench_d and bench_f; exits 1 (with a reason on
# stderr) where the harness cannot be had.
set -u
BUILD=${BUILD:-build}
HARNESS=${LBMPY_HARNESS:-../shared/peers/lbmpy-bench}
OUT="$BUILD/lbmpy"
here=$(cd "$(dirname "$0")" && pwd)
if [ ! -f "$HARNESS/bench.c" ]; then
  echo "lbmpy.sh: no lbmpy harness at $HARNESS (set LBMPY_HARNESS)" >&2
  exit 1
fi
if [ -x "$OUT/bench_d" ] && [ -x "$OUT/bench_f" ]; then
  echo "$OUT"
  exit 0
fi
rm -rf "$OUT" && mkdir -p "$OUT" && cp "$HARNESS"/*.c "$HARNESS"/*.h "$HARNESS"/build.sh "$OUT"/ || exit 1
CF="-O3 -march=native -fopenmp"
if grep -qw avx512f /proc/cpuinfo; then
  (cd "$OUT" && sh build.sh) >"$OUT/build.log" 2>&1 || { echo "lbmpy.sh: build failed, see $OUT/build.log" >&2; exit 1; }
else
  (
    python3 -m venv "$OUT/venv" &&
      "$OUT/venv/bin/pip" install -q "lbmpy==2.0" "pystencils==2.0" &&
      "$OUT/venv/bin/python" "$here/lbmpy_avx2.py" "$HARNESS" "$OUT" &&
      cd "$OUT" &&
      gcc $CF -c lbmpy_avx2.c -o lbmpy_avx2.o &&
      gcc $CF -c cref_kernel.c -o cref_d.o &&
      gcc $CF -DUSE_FLOAT -c cref_kernel.c -o cref_f.o &&
      gcc $CF -I. bench_avx2.c cref_d.o lbmpy_avx2.o -lm -o bench_d &&
      gcc $CF -I. -DUSE_FLOAT bench_avx2.c cref_f.o lbmpy_avx2.o -lm -o bench_f
  ) >"$OUT/build.log" 2>&1 || { echo "lbmpy.sh: AVX2 kernels failed, see $OUT/build.log" >&2; exit 1; }
fi
echo "$OUT"
