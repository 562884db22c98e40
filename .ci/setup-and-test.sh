#!/usr/bin/env bash
# Sets everything up on a fresh Debian 12 machine (as root) and runs the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/install-deps.sh
BUILD=${GRANULE_BUILD_DIR:-build}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DGRANULE_WERROR=ON
cmake --build "$BUILD" -j2
ctest --test-dir "$BUILD" -j2 --output-on-failure
# Native fast paths, sanitizers and fuzzers (GRANULE_QUICK=1 skips them)
if [ "${GRANULE_QUICK:-0}" != 1 ]; then
  bash .ci/native-fast-paths.sh
  bash .ci/sanitize.sh
  bash .ci/fuzz.sh
fi
