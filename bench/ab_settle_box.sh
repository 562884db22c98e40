#!/usr/bin/env bash
# Interleaved A/B timing of two settle_box binaries (or two option sets) on the settle-box bed:
# runs A and B alternately N times each and prints the minimum and median us/particle-step of
# each. Interleaving puts both under the same machine noise; the minimum is the least disturbed
# run. Used for the "What changed" table in bench/README.md.
#
# usage: bench/ab_settle_box.sh N STEPS BIN_A [ARGS_A...] -- BIN_B [ARGS_B...]
#   e.g. bench/ab_settle_box.sh 7 1000 /tmp/settle_box_old -- build-bench-native/bench/settle_box
#        bench/ab_settle_box.sh 7 1000 build-bench-native/bench/settle_box --near 0 -- build-bench-native/bench/settle_box
# DATA (environment) is the settle-box bed to read (a LIGGGHTS text dump; default: box10000_settled.txt
# of bench/data/settle-box.tar.xz, unpacked by bench/settle_box_data.sh).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
[[ $# -ge 4 ]] || { sed -n 2,10p "$0"; exit 2; }
n=$1 steps=$2
shift 2
a=()
while [[ $# -gt 0 && "$1" != "--" ]]; do a+=("$1"); shift; done
[[ $# -gt 1 ]] || { echo "ab_settle_box: missing '-- BIN_B'" >&2; exit 2; }
shift
b=("$@")
data="${DATA:-$(bash "$here/settle_box_data.sh")/box10000_settled.txt}"
[[ -f "$data" ]] || { echo "ab_settle_box: no bed at $data (set DATA)" >&2; exit 1; }
run() { "$@" --data "$data" --steps "$steps" 2>/dev/null | sed -n 's/.*us_per_particle_step=\([0-9.]*\).*/\1/p'; }
ra=() rb=()
for ((i = 0; i < n; ++i)); do
  ra+=("$(run "${a[@]}")")
  rb+=("$(run "${b[@]}")")
done
summary() {  # label values...
  local label=$1; shift
  printf '%s\n' "$@" | sort -n | awk -v l="$label" '{v[NR] = $1} END {printf "%s: min %.4f median %.4f (n = %d):", l, v[1], v[int((NR + 1) / 2)], NR; for (i = 1; i <= NR; ++i) printf " %s", v[i]; printf "\n"}'
}
summary A "${ra[@]}"
summary B "${rb[@]}"
