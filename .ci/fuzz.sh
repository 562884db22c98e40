#!/usr/bin/env bash
# Builds the libFuzzer targets in tests/fuzz with clang (ASan + UBSan), replays the committed
# corpus (every crash once found is kept there as a regression input), then fuzzes each target
# for FUZZ_RUNS inputs (default 300 000) from the fixed FUZZ_SEED (default 1), so a CI run is
# reproducible, within FUZZ_SECONDS (default 30, or the seconds in tests/fuzz/<target>.seconds).
# Longer local runs: FUZZ_SEED=0 (random) FUZZ_RUNS=-1 FUZZ_SECONDS=600. Needs Debian's clang
# and libclang-rt-14-dev.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${GRANULE_FUZZ_DIR:-build-fuzz}
mkdir -p "$OUT"
CXX=${FUZZ_CXX:-clang++}
FLAGS=(-std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
       -Iinclude -isystem /usr/include/eigen3)
for src in tests/fuzz/fuzz_*.cpp; do
  name=$(basename "$src" .cpp)
  target=${name#fuzz_}
  extra=()
  [ -f "tests/fuzz/${target}.flags" ] && read -r -a extra < "tests/fuzz/${target}.flags"
  seconds=30
  [ -f "tests/fuzz/${target}.seconds" ] && read -r seconds < "tests/fuzz/${target}.seconds"
  seconds=${FUZZ_SECONDS:-$seconds}
  echo "== building $name"
  "$CXX" "${FLAGS[@]}" "${extra[@]}" "$src" -o "$OUT/$name"
  corpus="tests/fuzz/corpus/$target"
  mkdir -p "$corpus"
  work="$OUT/corpus_$target"
  rm -rf "$work" && mkdir -p "$work" && cp -r "$corpus"/. "$work"/ 2>/dev/null || true
  echo "== replaying $(ls "$corpus" | wc -l) corpus inputs of $name"
  "$OUT/$name" -runs=0 "$corpus" > "$OUT/$name.replay.log" 2>&1 || { cat "$OUT/$name.replay.log"; exit 1; }
  echo "== fuzzing $name for ${seconds}s"
  "$OUT/$name" -seed="${FUZZ_SEED:-1}" -runs="${FUZZ_RUNS:-300000}" -max_total_time="$seconds" \
      -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
      -artifact_prefix="$OUT/$name-" "$work" > "$OUT/$name.log" 2>&1 || {
    tail -50 "$OUT/$name.log"; echo "fuzzer $name found a failure: see $OUT/$name-*"; exit 1; }
  tail -2 "$OUT/$name.log"
done
echo "fuzz: all targets clean"
