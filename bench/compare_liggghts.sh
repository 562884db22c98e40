#!/usr/bin/env bash
# Side-by-side speed of granule and LIGGGHTS 3.8 on the settle-box anchor case, on this machine,
# in one go: LIGGGHTS 1 MPI rank vs granule 1 thread, then LIGGGHTS 2 ranks vs granule 2 threads.
# Checks that both simulated the same thing (particle count, mean coordination number, kinetic
# energy), prints microseconds per particle-step of each and the ratio LIGGGHTS / granule.
#
# usage: bench/compare_liggghts.sh [--steps M] [--repeat R] [--build DIR] [--anchor DIR]
#   M steps are timed (default 2000); each configuration runs R times (default 3), interleaved,
#   and the medians are compared (the machine may be shared).
#   DIR: a build directory holding bench/settle_box (default build-bench-native, else build-bench).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(dirname "$here")"
steps=2000
repeat=3
build=""
anchor=""  # default: bench/data/settle-box.tar.xz, unpacked (bench/settle_box_data.sh)
while [[ $# -gt 0 ]]; do
  case "$1" in
    --steps) steps="$2"; shift 2 ;;
    --repeat) repeat="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --anchor) anchor="$2"; shift 2 ;;
    *) echo "usage: $0 [--steps M] [--repeat R] [--build DIR] [--anchor DIR]" >&2; exit 2 ;;
  esac
done
if [[ -z "$build" ]]; then
  for d in "$root/build-bench-native" "$root/build-bench"; do
    [[ -x "$d/bench/settle_box" ]] && { build="$d"; break; }
  done
fi
sb="$build/bench/settle_box"
[[ -x "$sb" ]] || { echo "compare_liggghts: no settle_box in '$build' (build the bench first)" >&2; exit 1; }
command -v liggghts >/dev/null || { echo "compare_liggghts: liggghts not found (apt-get install liggghts)" >&2; exit 1; }
[[ -n "$anchor" ]] || anchor="$(bash "$here/settle_box_data.sh")"
[[ -f "$anchor/box10000_settled.txt" ]] || { echo "compare_liggghts: no settle-box case in $anchor" >&2; exit 1; }

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp "$anchor"/in.settle-box* "$anchor"/material.in "$anchor"/box10000.data "$work"/
[[ -f "$anchor/box10000.restart" ]] && cp "$anchor/box10000.restart" "$work"/
chmod u+w "$work"/*
if [[ ! -f "$work/box10000.restart" ]]; then
  # LIGGGHTS' own settled state, once: pour and settle the cloud (about 2.5 minutes), kept
  # beside the unpacked case for the next run
  echo "compare_liggghts: settling box10000.data in LIGGGHTS for its restart file (once)"
  (cd "$work" && liggghts -in in.settle-box -log none -echo none > settle.log 2>&1) ||
    { echo "compare_liggghts: LIGGGHTS settle run failed (see $work/settle.log)" >&2; exit 1; }
  cp "$work/box10000.restart" "$anchor"/ 2>/dev/null || true
fi
data="$anchor/box10000_settled.txt"

echo "machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name:[[:space:]]*//p'), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "granule: $sb   LIGGGHTS: $(command -v liggghts)   steps: $steps   repeats: $repeat"

# LIGGGHTS: the loop time of the timed run (the second `run`), atoms, c_cnav and ke of its last
# thermo line, peak RSS (of the largest rank).
run_liggghts() {  # ranks -> "us natoms cn ke rss_mib"
  local ranks="$1" log="$work/lig.$1.log"
  local launcher=()
  [[ "$ranks" -gt 1 ]] && launcher=(mpirun --allow-run-as-root --oversubscribe -np "$ranks")
  (cd "$work" && /usr/bin/time -f "%M" -o "$work/time.$ranks" \
     "${launcher[@]}" liggghts -in in.settle-box-timed -var M "$steps" -log none -echo none \
     > "$log" 2>&1)
  awk -v m="$steps" -v rss="$(tail -1 "$work/time.$ranks")" '
    /^Loop time of/ {loop=$4; for (i = 1; i < NF; ++i) if ($i == "with") natoms=$(i+1)}
    $1 ~ /^[0-9]+$/ && NF == 6 {ke=$4; cn=$6}
    END {printf "%.4f %d %.3f %.4e %.1f\n", loop*1e6/(natoms*m), natoms, cn, ke, rss/1024}' "$log"
}
# OpenMP threads spin between the parallel regions of a step instead of sleeping (MPI ranks
# busy-poll too); on a VM a sleeping thread's wake-up costs more than a short region
# (bench/README.md: 2-thread runs 10-25 % faster and far steadier). A setting the caller made wins.
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-active}"
# granule: the settle_box line and its diagnostics.
run_granule() {  # threads -> "us natoms cn ke rss_mib"
  local out err
  out="$("$sb" --data "$data" --steps "$steps" --threads "$1" 2>"$work/g.err")"
  err="$(cat "$work/g.err")"
  local us n cn ke rss
  us="$(sed -n 's/.*us_per_particle_step=\([^ ]*\).*/\1/p' <<<"$out")"
  n="$(sed -n 's/.*particles=\([^ ]*\).*/\1/p' <<<"$out")"
  cn="$(sed -n 's/.*coordination=\([^ ]*\).*/\1/p' <<<"$out")"
  ke="$(sed -n 's/.* ke=\([^ ]*\).*/\1/p' <<<"$err")"
  rss="$(sed -n 's/.*peak_rss_kib=\([^ ]*\).*/\1/p' <<<"$err")"
  printf "%s %s %s %s %.1f\n" "$us" "$n" "$cn" "$ke" "$(awk -v r="$rss" 'BEGIN{print r/1024}')"
}
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }

status=0
for cores in 1 2; do
  : > "$work/L$cores"; : > "$work/G$cores"
  for ((r = 0; r < repeat; ++r)); do
    run_liggghts "$cores" >> "$work/L$cores"
    run_granule "$cores" >> "$work/G$cores"
  done
  lus="$(cut -d' ' -f1 "$work/L$cores" | median)"
  gus="$(cut -d' ' -f1 "$work/G$cores" | median)"
  read -r _ ln lcn lke lrss < <(tail -1 "$work/L$cores")
  read -r _ gn gcn gke grss < <(tail -1 "$work/G$cores")
  echo
  echo "== $cores core(s): LIGGGHTS $cores MPI rank(s) vs granule $cores thread(s)"
  printf "  %-9s particles %6s  coordination %6s  kinetic energy %10s J  peak RSS %7s MiB%s\n" \
    LIGGGHTS "$ln" "$lcn" "$lke" "$lrss" "$([[ $cores -gt 1 ]] && echo ' (per rank)')"
  printf "  %-9s particles %6s  coordination %6s  kinetic energy %10s J  peak RSS %7s MiB\n" \
    granule "$gn" "$gcn" "$gke" "$grss"
  echo "  runs (us/particle-step): LIGGGHTS $(cut -d' ' -f1 "$work/L$cores" | tr '\n' ' ')| granule $(cut -d' ' -f1 "$work/G$cores" | tr '\n' ' ')"
  # same thing simulated? counts equal, coordination within 5 %, kinetic energy within a factor 3
  # (the bed is settled: KE is the rattling of loose small particles, ~1e-9 J, chaotic in detail;
  # granule starts without the restart's contact history, LIGGGHTS with it)
  check="$(awk -v ln="$ln" -v gn="$gn" -v lc="$lcn" -v gc="$gcn" -v lk="$lke" -v gk="$gke" 'BEGIN {
    ok = (ln == gn) && (gc > 0.95*lc && gc < 1.05*lc) && (gk < 3*lk && gk > lk/3);
    print ok ? "same case: yes" : "same case: NO"}')"
  echo "  $check (particle count equal, coordination within 5 %, kinetic energy within 3x)"
  [[ "$check" == *yes* ]] || status=1
  printf "  median us/particle-step: LIGGGHTS %s  granule %s  ratio LIGGGHTS/granule %.2f\n" \
    "$lus" "$gus" "$(awk -v a="$lus" -v b="$gus" 'BEGIN{print a/b}')"
done
exit $status
