#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer (and LeakSanitizer, part of ASan) build of a
# subset of the unit tests (tests/CMakeLists.txt: GRANULE_SANITIZE_TESTS), each of which
# includes every public header through <granule/granule.hpp>.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${GRANULE_ASAN_DIR:-build-asan}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=None -DGRANULE_BUILD_EXAMPLES=OFF \
  -DGRANULE_BUILD_BENCH=OFF -DGRANULE_UNITY_TESTS=ON \
  -DCMAKE_CXX_FLAGS="-O1 -g1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake --build "$BUILD" -j2 --target granule_sanitize
# Two byte-identity checks of the integrator's fused and deferred paths are left out here
# (165 of the run's ~250 s under ASan: 3000 particles stepped 150 times by three simulations,
# the same kernels the other cases run); the unsanitized and native suites run them.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  "$BUILD"/tests/granule_sanitize \
  --test-case-exclude="deferred kick and drift bound*,fused step: byte-identical*"
