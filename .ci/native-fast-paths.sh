#!/usr/bin/env bash
# The ISA-specific fast paths (AVX-512 narrow phase, gathers, transposed accumulation) are only
# compiled with -march=native; the portable build above never sees them. On a machine that has
# AVX-512 (or AVX2), build the unit tests natively and run the fast-path and exactness tests.
# Elsewhere this step says so and passes: CI never depends on the machine's ISA.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! grep -qwE 'avx512f|avx2' /proc/cpuinfo; then
  echo "native-fast-paths: no AVX2/AVX-512 on this machine; skipped"
  exit 0
fi
BUILD=${GRANULE_NATIVE_BUILD_DIR:-build-native-tests}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DGRANULE_WERROR=ON -DGRANULE_NATIVE=ON \
  -DGRANULE_BUILD_EXAMPLES=OFF -DGRANULE_BUILD_BENCH=OFF
cmake --build "$BUILD" -j2 --target granule_unit
"$BUILD/tests/granule_unit" --test-case='*fast rcp*,*batched*,*accumulate_batch*,*near list*,*threads*,*Morton*,*narrow*,*plane pre-test*,*checkpoint*,*fused*,*deferred*,*motion bound*,*max_squared*,*pre-test*,*set_and_drain*,*PairContactStore*,*packed kernel*,*CellGrid*,*revolved walls*,*state transposes*,*kernel_in_use*,*without a batched form*'
