#!/usr/bin/env bash
# Interleaved A/B timing of two bench_step binaries: for each case (N/threads, threads 0 = all),
# runs A and B alternately R times each and prints each side's median us/particle-step and the
# ratio of the medians (B/A speed: A's time over B's), then the same for the fastest run of
# each (noise on a shared machine only adds time, so the minima are the second estimate).
# Interleaving puts both under the same machine noise; single runs scatter by +-30 %.
# usage: bench/ab_step.sh R BENCH_STEP_A BENCH_STEP_B [CASE...]   (default cases: 10000/1
#        10000/0 200000/1 200000/0)
set -euo pipefail
[[ $# -ge 3 ]] || { sed -n 2,7p "$0"; exit 2; }
reps=$1 a=$2 b=$3
shift 3
cases=("$@")
[[ ${#cases[@]} -gt 0 ]] || cases=(10000/1 10000/0 200000/1 200000/0)
one() { "$1" --benchmark_filter="^BM_Step/$2/" --benchmark_min_time=0.3 2>/dev/null |
          sed -n 's/.*us_per_particle_step=\([0-9.]*\).*/\1/p' | head -1; }
median() { sort -g | awk '{v[NR]=$1} END {print (NR%2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
minimum() { sort -g | head -1; }
echo "machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name:[[:space:]]*//p')"
for c in "${cases[@]}"; do
  ra=() rb=()
  for ((k = 0; k < reps; ++k)); do ra+=("$(one "$a" "$c")"); rb+=("$(one "$b" "$c")"); done
  ma=$(printf '%s\n' "${ra[@]}" | median) mb=$(printf '%s\n' "${rb[@]}" | median)
  na=$(printf '%s\n' "${ra[@]}" | minimum) nb=$(printf '%s\n' "${rb[@]}" | minimum)
  ratio() { awk -v x="$1" -v y="$2" 'BEGIN{printf "%.3f", x/y}'; }
  echo "$c  A median $ma  B median $mb  B/A speed $(ratio "$ma" "$mb")  | fastest A $na  B $nb  B/A $(ratio "$na" "$nb")  (A: ${ra[*]}; B: ${rb[*]})"
done
