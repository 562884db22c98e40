#!/usr/bin/env bash
# Restart test of hall_flow: a run stopped twice with --stop-at (before and after the plug
# removal) and resumed with --resume, and a run killed by SIGTERM and resumed, must end with
# final_particles.csv and flow.csv byte-identical to those of the uninterrupted run; and the
# summary's wall_time_s must be the sum of every segment's wall_time_this_segment_s (the cost of
# the whole run), wall_time_segments their number.
# Usage: check_restart.sh HALL_FLOW_BINARY WORKDIR
set -euo pipefail
H=$1
W=$2
rm -rf "$W" && mkdir -p "$W" && cd "$W"
S=(--preset default --set particles=400 --set vtk_every_s=0.05 --set progress_every_s=0 --threads 1 --no-plots)
"$H" "${S[@]}" --out full > full.log
"$H" "${S[@]}" --out part --stop-at 0.1 --checkpoint-every 0.03 > p1.log
grep -q '"status": "stopped"' part/summary.json
cp part/summary.json p1.json
plug=$(/usr/bin/python3 -c 'import json;print(json.load(open("full/summary.json"))["plug_open_s"])')
second=$(/usr/bin/python3 -c "print(max(0.15, $plug + 0.05))")
"$H" --resume part --stop-at "$second" --no-plots > p2.log
cp part/summary.json p2.json
"$H" --resume part --no-plots > p3.log
cmp full/final_particles.csv part/final_particles.csv
cmp full/flow.csv part/flow.csv
# the cost over the segments: total = sum of the segments' own (each checkpoint stores the wall
# time its summary reports); 1e-6 s covers the JSON round trip of the numbers
wall_sum() {
  /usr/bin/python3 - "$@" <<'PY'
import json, sys
*segs, final = [json.load(open(f)) for f in sys.argv[1:]]
parts = [s["wall_time_this_segment_s"] for s in segs] + [final["wall_time_this_segment_s"]]
ok = (final["wall_time_segments"] == len(parts) and abs(final["wall_time_s"] - sum(parts)) < 1e-6
      and min(parts) > 0 and final["cpu_time_s"] > final["cpu_time_this_segment_s"]
      and all(s["wall_time_segments"] == k + 1 for k, s in enumerate(segs)))
print("wall time %.3f s over %d segments (%s): %s" % (final["wall_time_s"], final["wall_time_segments"],
      " + ".join("%.3f" % x for x in parts), "ok" if ok else "WRONG"))
sys.exit(0 if ok else 1)
PY
}
wall_sum p1.json p2.json part/summary.json
# killed mid-run: exit status 143, then resumed to the identical end state
"$H" "${S[@]}" --out kill > k1.log 2>&1 &
pid=$!
for _ in $(seq 1 200); do [ -s kill/case.json ] && break; sleep 0.05; done
sleep 1.0
kill -TERM "$pid"
set +e
wait "$pid"
rc=$?
set -e
if [ "$rc" = 0 ]; then
  echo "run finished before the signal: machine too fast for this check's timing"; exit 1
fi
[ "$rc" = 143 ] || { echo "killed run exited with $rc, expected 143"; exit 1; }
cp kill/summary.json k1.json
"$H" --resume kill --no-plots > k2.log
cmp full/final_particles.csv kill/final_particles.csv
cmp full/flow.csv kill/flow.csv
wall_sum k1.json kill/summary.json
echo "restart: byte-identical after 2 stops and after SIGTERM (plug opened at $plug s); wall_time_s summed over the segments"
