#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Where a settle-box step's cache misses are, per particle-step and per function, at N = 10k and
# 200k (the bench_step beds): the profile behind bench/README.md's "what limits it".
#
# Valgrind's cachegrind simulates a first-level data cache (D1) and a last-level cache (LL) and
# counts, per function, the instructions (Ir), data reads and writes (Dr, Dw) and their misses
# (D1mr/D1mw, DLmr/DLmw: an LL miss is a trip to DRAM). Each bed runs twice, for S1 and S2 steps;
# the difference of the two runs, divided by (S2 - S1) N, is the cost of a step without the
# set-up (reading the dump, the first list build). Valgrind 3.19 decodes AVX2 but not AVX-512,
# so this is an x86-64-v3 build (4 doubles per batch instead of 8: more instructions than the
# native build, the same memory traffic). No hardware counters needed (none on the KVM guests
# here).
#
# usage: bench/cachegrind_step.sh [--s1 S1] [--s2 S2] [--ll BYTES] [--build DIR] [--keep DIR] [--lines K]
#   --keep DIR: leaves cachegrind's files there (for cg_annotate)
#   --lines K: also the K source lines with the most LL misses (function, file, line)
#   defaults: S1 = 10, S2 = 40 steps, LL = 8 MiB 16-way (bench/machine_probe: 108 ns from 8 MiB
#   on, 10-18 ns below), D1 = 48 KiB 12-way.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
anchors="$(bash "$here/settle_box_data.sh")"  # the settle-box beds (bench/data/README.md)
s1=10 s2=40 ll=8388608 build="$root/build-cachegrind" keep="" lines=0
while [ $# -gt 0 ]; do
  case "$1" in
    --s1) s1=$2; shift 2 ;;
    --s2) s2=$2; shift 2 ;;
    --ll) ll=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --keep) keep=$2; shift 2 ;;
    --lines) lines=$2; shift 2 ;;
    *) echo "usage: $0 [--s1 S1] [--s2 S2] [--ll BYTES] [--build DIR] [--keep DIR] [--lines K]" >&2; exit 2 ;;
  esac
done
command -v valgrind > /dev/null || { echo "cachegrind_step: needs valgrind (apt-get install -y valgrind)" >&2; exit 1; }
[ -f "$anchors/box50000_settled.txt" ] || { echo "cachegrind_step: no $anchors" >&2; exit 1; }
# (g++ 12 warns about its own AVX2 gather intrinsics in this build: the log keeps the noise)
mkdir -p "$build"
if [ ! -x "$build/bench/settle_box" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS="-march=x86-64-v3 -g" \
        -DGRANULE_BUILD_TESTS=OFF -DGRANULE_BUILD_EXAMPLES=OFF > "$build/cachegrind_build.log" 2>&1 ||
    { cat "$build/cachegrind_build.log" >&2; exit 1; }
fi
cmake --build "$build" -j2 --target settle_box >> "$build/cachegrind_build.log" 2>&1 ||
  { tail -50 "$build/cachegrind_build.log" >&2; exit 1; }
if [ -n "$keep" ]; then out=$keep; mkdir -p "$out"
else out=$(mktemp -d); trap 'rm -rf "$out"' EXIT; fi

run() {  # name steps args...
  local name=$1 steps=$2; shift 2
  valgrind --tool=cachegrind --cache-sim=yes --D1=49152,12,64 --LL="$ll",16,64 \
           --cachegrind-out-file="$out/$name.$steps" \
           "$build/bench/settle_box" --steps "$steps" --threads 1 "$@" > "$out/$name.$steps.txt" 2>&1
}
for bed in 10k 200k; do
  if [ $bed = 10k ]; then args=(--data "$anchors/box10000_settled.txt"); n=10000
  else args=(--data "$anchors/box50000_settled.txt" --tile); n=200000; fi
  run $bed "$s1" "${args[@]}"
  run $bed "$s2" "${args[@]}"
  grep -h "particles=" "$out/$bed.$s1.txt" "$out/$bed.$s2.txt" | sed 's/^/  /'
  grep -ho "list_builds=[0-9]*" "$out/$bed.$s1.txt" "$out/$bed.$s2.txt" | tr '\n' ' ' | sed 's/^/  /'; echo
  # per function: (run s2 - run s1) / ((s2 - s1) n), for the functions with >= 1 % of the LL misses
  /usr/bin/python3 - "$out/$bed.$s1" "$out/$bed.$s2" "$n" "$s1" "$s2" "$bed" "$lines" <<'EOF'
import re, sys
def load(path):  # per function, and per (function, source file of the line, line)
    events, acc, per_line, fn, fl = None, {}, {}, None, None
    for line in open(path):
        if line.startswith('events:'):
            events = line.split()[1:]
        elif line.startswith('fn='):
            fn = line[3:].strip()
        elif line[:3] in ('fl=', 'fi=', 'fe='):
            fl = line[3:].strip()
        elif line[:1].isdigit() and fn is not None:
            p = line.split()
            v = [int(x) for x in p[1:]]
            for d, key in ((acc, fn), (per_line, (fn, fl, int(p[0])))):
                a = d.setdefault(key, [0] * len(events))
                for k, x in enumerate(v): a[k] += x
    return events, acc, per_line
ev, a, la = load(sys.argv[1])
_, b, lb = load(sys.argv[2])
n, s1, s2, bed = int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5]), sys.argv[6]
scale = 1.0 / ((s2 - s1) * n)
diff = {f: [(b[f][k] - a.get(f, [0] * len(ev))[k]) * scale for k in range(len(ev))] for f in b}
ix = {e: k for k, e in enumerate(ev)}
def strip_templates(f):  # "void ns::A<B<C> >::f<true>(int)" -> "ns::A::f"
    out, depth = [], 0
    for ch in f:
        if ch == '<': depth += 1
        elif ch == '>': depth -= 1
        elif depth == 0: out.append(ch)
    name = ''.join(out).split('(')[0].strip()
    return name.split(' ')[-1]
def ll(v): return v[ix['DLmr']] + v[ix['DLmw']]
def d1(v): return v[ix['D1mr']] + v[ix['D1mw']]
tot = [sum(v[k] for v in diff.values()) for k in range(len(ev))]
print(f"  {bed}: per particle-step, all functions: Ir {tot[ix['Ir']]:.0f}  D refs {tot[ix['Dr']] + tot[ix['Dw']]:.0f}"
      f"  D1 misses {d1(tot):.2f}  LL misses {ll(tot):.3f} ({64 * ll(tot):.0f} bytes from DRAM)")
print(f"  {'LL miss':>8} {'D1 miss':>8} {'Ir':>7}  function")
rows = sorted(diff.items(), key=lambda kv: -ll(kv[1]))
for f, v in rows:
    if ll(v) < 0.01 * ll(tot) and d1(v) < 0.02 * d1(tot): continue
    name = strip_templates(f)[:110]
    print(f"  {ll(v):8.3f} {d1(v):8.2f} {v[ix['Ir']]:7.0f}  {name}")
top = int(sys.argv[7])
if top > 0:
    zero = [0] * len(ev)
    dl = {k: [(lb[k][e] - la.get(k, zero)[e]) * scale for e in range(len(ev))] for k in lb}
    print(f"  {'LL read':>8} {'LL write':>8}  function, file:line")
    for (f, fl, no), v in [kv for kv in sorted(dl.items(), key=lambda kv: -ll(kv[1])) if ll(kv[1]) >= 0.0005][:top]:
        fname = strip_templates(f).split('::')[-1]
        print(f"  {v[ix['DLmr']]:8.3f} {v[ix['DLmw']]:8.3f}  {fname}, {fl.split('/')[-1]}:{no}")
EOF
done
