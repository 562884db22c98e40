#!/usr/bin/env bash
# The ISA-specific fast paths (AVX-512 narrow phase, gathers, transposed accumulation) are only
# compiled with -march=native; the portable build above never sees them. On a machine that has
# AVX-512 (or AVX2), build the tests of those paths natively (tests/CMakeLists.txt:
# GRANULE_NATIVE_TESTS, plus the extension suite) and run them; on an AVX-512 machine also an
# x86-64-v3 build of the kernel tests (the AVX2 paths). Elsewhere this step says so and
# passes: CI never depends on the machine's ISA.
set -euo pipefail
cd "$(dirname "$0")/.."
isa=$(grep -owE 'avx512f|avx2' /proc/cpuinfo | sort -u | tr '\n' ' ' || true)
if [ -z "$isa" ]; then
  echo "native-fast-paths: no AVX2/AVX-512 on this machine; skipped (SSE2 paths only: the portable build)"
  exit 0
fi
echo "native-fast-paths: this machine has: $isa"
BUILD=${GRANULE_NATIVE_BUILD_DIR:-build-native-tests}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DGRANULE_WERROR=ON -DGRANULE_NATIVE=ON -DGRANULE_UNITY_TESTS=ON \
  -DGRANULE_BUILD_EXAMPLES=OFF -DGRANULE_BUILD_BENCH=OFF
cmake --build "$BUILD" -j2 --target granule_native
"$BUILD/tests/granule_native"
if grep -qw avx512f /proc/cpuinfo; then
  echo "native-fast-paths: AVX-512 paths run (the native build above)"
  if grep -qw avx2 /proc/cpuinfo; then
    # the AVX2 paths too (4-wide batches, AVX2 gathers): an x86-64-v3 build of the kernel tests
    AVX2_BUILD=${GRANULE_AVX2_BUILD_DIR:-build-avx2-tests}
    cmake -S . -B "$AVX2_BUILD" -DCMAKE_BUILD_TYPE=Release -DGRANULE_WERROR=ON -DGRANULE_UNITY_TESTS=ON \
      -DCMAKE_CXX_FLAGS=-march=x86-64-v3 -DGRANULE_BUILD_EXAMPLES=OFF -DGRANULE_BUILD_BENCH=OFF
    cmake --build "$AVX2_BUILD" -j2 --target granule_avx2
    "$AVX2_BUILD/tests/granule_avx2"
    echo "native-fast-paths: AVX2 paths run (x86-64-v3 build of the kernel tests)"
  fi
else
  echo "native-fast-paths: AVX2 paths run (the native build above); AVX-512 paths NOT run (no avx512f here)"
fi
# An unoptimised native build must compile too (users' Debug builds): every stock composition
# batched, at -O0 (g++ defines some AVX-512 intrinsics as macros without optimisation).
g++ -std=c++20 -O0 -march=native -Iinclude -Itests -isystem /usr/include/eigen3 -fopenmp \
  -c tests/unit/test_batched_laws.cpp -o /dev/null
echo "native-fast-paths: -O0 -march=native build of the batched laws compiles"
