#!/usr/bin/env bash
# Sets everything up on a fresh Debian 12 machine (as root) and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
lap() { echo "== $1: $SECONDS s since the start"; }  # where a CI run's time goes
bash .ci/install-deps.sh
lap "dependencies installed"
BUILD=${GRANULE_BUILD_DIR:-build}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DGRANULE_WERROR=ON -DGRANULE_UNITY_TESTS=ON
cmake --build "$BUILD" -j2
lap "built"
ctest --test-dir "$BUILD" -j2 --output-on-failure
lap "ctest passed"
# Native fast paths, sanitizers and fuzzers (GRANULE_QUICK=1 skips them)
if [ "${GRANULE_QUICK:-0}" != 1 ]; then
  bash .ci/native-fast-paths.sh
  lap "native fast paths passed"
  bash .ci/sanitize.sh
  lap "sanitizer build passed"
  bash .ci/fuzz.sh
  lap "fuzzers clean"
fi
