#!/usr/bin/env python3
"""Bad input to hall_flow must give exit status 2 (< 128) and one line naming the bad key or value;
hostile input files, a second run on the same directory, a stale or foreign checkpoint, write errors
and signals must each get the answer the README's reliability table gives them.
Usage: check_cli.py /path/to/hall_flow OUTDIR"""
import fcntl
import json
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import time

exe, out = sys.argv[1], sys.argv[2]
work = out + "_work"  # hostile inputs and the runs of the checks below
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
deep = os.path.join(work, "deep.json")
with open(deep, "w") as f:
    f.write("[" * 100000 + "]" * 100000)
empty = os.path.join(work, "empty.json")
open(empty, "w").close()
stl_empty = os.path.join(work, "stl_empty")
os.makedirs(stl_empty)
for n in ("funnel.stl", "plug.stl"):
    open(os.path.join(stl_empty, n), "w").close()
cases = [
    (["--set", "slidng=0.3"], "slidng"),
    (["--set", "d50_m=-2e-5"], "d50_m"),
    (["--set", "d10_m=3e-5"], "d10_m"),
    (["--set", "orifice_diameter_m=1e-3"], "orifice_diameter_m"),
    (["--set", "dt_s=1e-4"], "dt_s"),
    (["--set", "particles=abc"], "particles"),
    (["--preset", "nope"], "preset"),
    (["--case", "/nonexistent/case.json"], "--case"),
    (["--set", "novalue"], "--set"),
    (["--bogus-option"], "bogus"),
    # hostile files: nesting deep enough to exhaust the stack, a directory, devices, empty files
    (["--case", deep], "nested deeper than"),
    (["--case", work], "is a directory"),
    (["--case", "/dev/null"], "is empty"),
    (["--case", "/dev/zero"], "larger than the limit"),
    (["--case", empty], "is empty"),
    (["--set", "cloud_file=" + work], "cloud_file = %s: is a directory" % work),
    (["--set", "cloud_file=/dev/null"], "cloud_file = /dev/null: is empty"),
    (["--set", "geometry=stl", "--set", "stl_dir=" + stl_empty], "funnel.stl: is empty"),
    # values whose allocations the machine could not make
    (["--set", "aor_bin_d50=1e-7"], "aor_bin_d50"),
    (["--set", "flow_interval_s=1e-9"], "flow_interval_s"),
    (["--set", "vtk_every_s=1e-7"], "vtk_every_s"),
]
bad = 0
for args, word in cases:
    p = subprocess.run([exe, "--out", out] + args + ["--set", "particles=200", "--set", "stop_at_s=1e-4"] if "particles=abc" not in args else [exe, "--out", out] + args,
                       capture_output=True, text=True, timeout=120)
    lines = [l for l in p.stderr.splitlines() if l.strip()]
    ok = p.returncode == 2 and len(lines) == 1 and word in lines[0]
    print(("ok  " if ok else "BAD ") + " ".join(args) + " -> status %d: %s" % (p.returncode, " | ".join(lines)))
    bad += not ok
# a warning (not an error) for dt between the warning and error fractions of the Rayleigh time
p = subprocess.run([exe, "--out", out, "--set", "particles=200", "--set", "stop_at_s=1e-4", "--set", "dt_s=1e-5",
                    "--set", "progress_every_s=0", "--set", "vtk_every_s=0"], capture_output=True, text=True, timeout=120)
ok = p.returncode == 0 and "warning" in p.stderr and "dt_s" in p.stderr
print(("ok  " if ok else "BAD ") + "dt warning -> status %d: %s" % (p.returncode, p.stderr.strip()))
bad += not ok

TINY = ["--set", "particles=200", "--set", "progress_every_s=0", "--set", "vtk_every_s=0"]


def run(args, timeout=300, **kw):
    return subprocess.run([exe] + args, capture_output=True, text=True, timeout=timeout, **kw)


def check(name, ok, p=None):
    global bad
    detail = "" if p is None else " -> status %d: %s" % (p.returncode, " | ".join(
        l for l in p.stderr.splitlines() if l.strip())[:400])
    print(("ok  " if ok else "BAD ") + name + detail)
    bad += not ok


def one_line_error(p, word, status=2):
    lines = [l for l in p.stderr.splitlines() if l.strip()]
    return p.returncode == status and len(lines) == 1 and word in lines[0]


# a fresh run into a directory holding a checkpoint refuses (it would orphan it); --force restarts
d1 = os.path.join(work, "fresh")
p = run(["--out", d1] + TINY + ["--stop-at", "0.002"])
check("stopped run leaves a checkpoint", p.returncode == 0 and os.path.exists(d1 + "/checkpoint.bin"), p)
p = run(["--out", d1] + TINY + ["--set", "sliding=0.3", "--stop-at", "0.002"])
check("fresh run into a directory with checkpoint.bin refuses", one_line_error(p, "--force"), p)
p = run(["--out", d1, "--force"] + TINY + ["--stop-at", "0.002"])
check("--force starts afresh", p.returncode == 0 and os.path.exists(d1 + "/checkpoint.bin"), p)
# --resume refuses a checkpoint bound to other inputs, threads or an empty case.json
with open(d1 + "/case.json") as f:
    case_text = f.read()
edited = json.loads(case_text)
edited["sliding"] = 0.25
with open(d1 + "/case.json", "w") as f:
    json.dump(edited, f)
p = run(["--resume", d1, "--stop-at", "0.003"])
check("--resume with changed inputs refuses, naming the key", one_line_error(p, "sliding"), p)
open(d1 + "/case.json", "w").close()
p = run(["--resume", d1, "--stop-at", "0.003"])
check("--resume with an empty case.json refuses", one_line_error(p, "is empty"), p)
with open(d1 + "/case.json", "w") as f:
    f.write(case_text)
p = run(["--resume", d1, "--threads", "2", "--stop-at", "0.003"])
check("--resume with another thread count refuses, offering the option",
      one_line_error(p, "--accept-thread-change"), p)
p = run(["--resume", d1, "--threads", "2", "--accept-thread-change", "--stop-at", "0.003"])
check("--accept-thread-change continues", p.returncode == 0 and "stopped at" in p.stdout, p)

# a failed resume leaves the outputs as they were (no snapshot 0 rewritten before the load)
d2 = os.path.join(work, "failed_resume")
p = run(["--out", d2] + TINY + ["--set", "vtk_every_s=0.0005", "--stop-at", "0.002"])
pvd = open(d2 + "/particles.pvd", "rb").read()
vtu0 = open(d2 + "/vtk/particles_00000.vtu", "rb").read()
ck = bytearray(open(d2 + "/checkpoint.bin", "rb").read())
ck[len(ck) // 2] ^= 0xFF
open(d2 + "/checkpoint.bin", "wb").write(bytes(ck))
p = run(["--resume", d2])
check("resume of a corrupted checkpoint fails and leaves particles.pvd and snapshot 0 untouched",
      p.returncode in (1, 2) and open(d2 + "/particles.pvd", "rb").read() == pvd
      and open(d2 + "/vtk/particles_00000.vtu", "rb").read() == vtu0 and pvd.count(b"<DataSet") > 1, p)

# a checkpoint whose run state holds a crafted phase (checksum recomputed) is refused, not run
# forever: the run state opens the user section, which ends with the run binding
def fnv1a64(data):
    h = 14695981039346656037
    for b in data:
        h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


d2c = os.path.join(work, "crafted_phase")
p = run(["--out", d2c] + TINY + ["--stop-at", "0.002"])
ck = bytearray(open(d2c + "/checkpoint.bin", "rb").read())
end = len(ck) - 8  # the user section ends where the checksum begins
assert ck[end - 8:end] == b"HALLBND1"
user_start = None
for length in range(16, end - 8):  # the user section is preceded by its u64 length
    if int.from_bytes(ck[end - length - 8:end - length], "little") == length:
        user_start = end - length
        break
ck[user_start:user_start + 4] = (7).to_bytes(4, "little")
ck[end:] = fnv1a64(bytes(ck[:end])).to_bytes(8, "little")
open(d2c + "/checkpoint.bin", "wb").write(bytes(ck))
try:
    p = run(["--resume", d2c], timeout=60)
    check("checkpoint with a crafted phase is refused", p.returncode == 1 and "phase 7" in p.stderr, p)
except subprocess.TimeoutExpired:
    check("checkpoint with a crafted phase is refused (the run did not end)", False)

# a second run on a locked directory stops at once
d3 = os.path.join(work, "locked")
os.makedirs(d3)
with open(d3 + "/.lock", "w") as lock:
    fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    t0 = time.time()
    p = run(["--out", d3] + TINY + ["--set", "stop_at_s=0.002"])
    check("second run on a locked --out exits 2 at once",
          one_line_error(p, "another hall_flow run") and time.time() - t0 < 30, p)

# disk full while the outputs are written (a file-size limit gives the same write errors): exit 1
# naming the file, and the complete final_particles.csv of the previous run is left in place
d4 = os.path.join(work, "disk_full")
p = run(["--out", d4] + TINY + ["--set", "stop_at_s=0.002"])
before = open(d4 + "/final_particles.csv", "rb").read()
check("complete run for the write-error check", p.returncode == 0 and len(before) > 20000, p)


def small_files():
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # inherited: writes fail with EFBIG instead
    resource.setrlimit(resource.RLIMIT_FSIZE, (20000, 20000))


p = run(["--out", d4] + TINY + ["--set", "stop_at_s=0.002"], preexec_fn=small_files)
left = [n for n in os.listdir(d4) if n.endswith(".tmp")]
check("write error: exit 1 naming final_particles.csv, previous file intact, no temporary left",
      p.returncode == 1 and "final_particles.csv" in p.stderr
      and open(d4 + "/final_particles.csv", "rb").read() == before and not left, p)
p = run(["--reanalyse", d4, "--set", "aor_bin_d50=1e-7"])
check("--reanalyse with an out-of-range aor_bin_d50 refuses", one_line_error(p, "aor_bin_d50"), p)

# SIGHUP and SIGPIPE stop the run like SIGTERM: a final checkpoint, status interrupted
for sig in (signal.SIGHUP, signal.SIGPIPE):
    d = os.path.join(work, "signal_%d" % sig)
    proc = subprocess.Popen([exe, "--out", d] + TINY, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    for _ in range(600):
        if os.path.exists(d + "/case.json"):
            break
        time.sleep(0.05)
    time.sleep(0.2)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=300)
    status = ""
    if os.path.exists(d + "/summary.json"):
        status = json.load(open(d + "/summary.json")).get("status", "")
    ok = proc.returncode == 128 + sig and os.path.exists(d + "/checkpoint.bin") and status == "interrupted"
    print(("ok  " if ok else "BAD ") + "signal %d -> status %d, summary status %r: %s" % (
        sig, proc.returncode, status, err.strip()[:300]))
    bad += not ok
# a cloud file of overlapping spheres is refused before the run (it would explode on the first
# step and lose every sphere); nothing is written
cloud = os.path.join(work, "overlapping_cloud.txt")
with open(cloud, "w") as f:
    for k in range(200):
        # radius 0.2 mm, 0.3 mm apart: a third of a radius into each neighbour
        f.write("%d %.9g %.9g %.9g 2e-4\n" % (k + 1, 3e-4 * (k % 5 - 2), 3e-4 * (k // 5 % 5 - 2), 0.01 + 3e-4 * (k // 25)))
d5 = os.path.join(work, "overlap")
p = run(["--out", d5, "--set", "cloud_file=" + cloud, "--set", "progress_every_s=0", "--set", "vtk_every_s=0"])
check("a cloud file of overlapping spheres is refused with status 2 before any output",
      one_line_error(p, "cloud_file = " + cloud) and "cloud_overlap_max" in p.stderr
      and "495 overlap(s)" in p.stderr and not os.path.exists(d5 + "/case.json"), p)

# a run that blows up (10x the Rayleigh time) is stopped by the core's derived speed bound
p = run(["--out", os.path.join(work, "blowup")] + TINY + ["--set", "particles=1000", "--set", "dt_error_fraction=10",
        "--set", "dt_warn_fraction=10", "--set", "dt_s=5e-5", "--set", "stop_at_s=0.05"])
check("a run 10x above the Rayleigh time stops with status 1 at the speed bound",
      p.returncode == 1 and "above the speed bound" in p.stderr, p)

# a signal during the cloud generation of a large case ends it at once (status 128 + signal,
# nothing written), with progress lines from the first second
d6 = os.path.join(work, "signal_generation")
proc = subprocess.Popen([exe, "--out", d6, "--set", "particles=1000000", "--set", "vtk_every_s=0"],
                        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
time.sleep(2.5)
t0 = time.time()
proc.send_signal(signal.SIGTERM)
_, err = proc.communicate(timeout=60)
ok = (proc.returncode == 128 + signal.SIGTERM and time.time() - t0 < 10 and "placing particles" in err
      and "interrupted during the cloud generation" in err and not os.path.exists(d6 + "/case.json"))
print(("ok  " if ok else "BAD ") + "SIGTERM during the cloud generation -> status %d in %.1f s: %s" % (
    proc.returncode, time.time() - t0, err.strip()[-300:]))
bad += not ok
# the README's option table lists every option of --help, and its key table every key (with the
# default and range --help prints)
readme = open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "README.md")).read()
help_text = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=60).stdout
options = set(re.findall(r"^\s+(?:-\w,)?(--[a-z][a-z-]*)", help_text.split("Keys for --set")[0], re.M))
documented = set(re.findall(r"^\| `(?:-\w`, `)?(--[a-z][a-z-]*)[ `]", readme, re.M))
check("the README's option table lists every option of --help (missing: %s; not in --help: %s)" % (
    sorted(options - documented), sorted(documented - options)), options == documented and "--no-plots" in options)
keys_help = {}
for line in help_text.split("Keys for --set")[1].split("Presets:")[0].splitlines()[1:]:
    m = re.match(r"^  (\S+)\s+\[[^\]]*\] .* \(default: (.*?)(?:; range (.*))?\)$", line)
    if m:
        keys_help[m.group(1)] = (m.group(2), m.group(3) or "-")
key_section = readme.split("\n## Keys")[1].split("\n## Tests")[0]
keys_readme = {}
for m in re.finditer(r"^\| `([a-z0-9_]+)` \|[^|]*\|.*\| ([^|]*) \| ([^|]*) \|$", key_section, re.M):
    keys_readme[m.group(1)] = (m.group(2), m.group(3))
wrong = [k for k, (d, r) in keys_help.items()
         if k not in keys_readme or keys_readme[k][1] != r or (k != "stl_dir" and keys_readme[k][0] != d)]
check("the README's key table lists every key with the default and range of --help (differ: %s; not in "
      "--help: %s)" % (wrong, sorted(set(keys_readme) - set(keys_help))),
      len(keys_help) > 60 and not wrong and set(keys_readme) == set(keys_help))
sys.exit(1 if bad else 0)
