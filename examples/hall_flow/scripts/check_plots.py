#!/usr/bin/env python3
"""The plots a run makes of itself (plots.hpp): a failing plot is reported and leaves the exit
status alone; a missing Python or matplotlib gives one line with the commands to make them later;
--no-plots and a stopped run attempt none; with /usr/bin/python3 and matplotlib, the run's own
plots are PNG files listed in summary.json (that part is skipped, not failed, without matplotlib).
Usage: check_plots.py /path/to/hall_flow OUTDIR"""
import json
import os
import shutil
import stat
import subprocess
import sys

exe, work = sys.argv[1], sys.argv[2]
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
bad = 0


def check(name, ok, p=None):
    global bad
    detail = "" if p is None else " -> status %d: %s" % (p.returncode, " | ".join(
        l for l in p.stderr.splitlines() if l.strip())[:600])
    print(("ok  " if ok else "BAD ") + name + detail, flush=True)
    bad += not ok


def fake_python(name, body):
    """A stand-in for Python: a shell script (marker file: it was run)."""
    path = os.path.join(work, name)
    with open(path, "w") as f:
        f.write("#!/bin/sh\necho \"$@\" >> %s.called\n%s\n" % (path, body))
    os.chmod(path, os.stat(path).st_mode | stat.S_IEXEC)
    return path


# passes the import probe (-c ...), fails every plotting script with a message
failing = fake_python("failing_python", 'case "$1" in -c) exit 0;; esac\necho "Traceback: boom" >&2\nexit 3')
no_mpl = fake_python("no_matplotlib_python", 'echo "ModuleNotFoundError: No module named matplotlib" >&2\nexit 1')


def run(args, python=None, timeout=600):
    env = dict(os.environ)
    env.pop("GRANULE_PYTHON", None)
    if python is not None:
        env["GRANULE_PYTHON"] = python
    return subprocess.run([exe] + args, capture_output=True, text=True, timeout=timeout, env=env)


def summary(d):
    return json.load(open(os.path.join(d, "summary.json")))


# a small complete run (plug removal, discharge, a short heap phase) whose plots all fail
d = os.path.join(work, "run")
SMALL = ["--preset", "default", "--set", "particles=300", "--set", "heap_max_s=0.04",
         "--set", "progress_every_s=0", "--set", "vtk_every_s=0"]
p = run(["--out", d] + SMALL, python=failing)
s = summary(d) if os.path.exists(os.path.join(d, "summary.json")) else {}
failed = s.get("plots_failed", {})
check("a failing plot leaves the exit status 0 and the results", p.returncode == 0 and s.get("status") == "complete"
      and s.get("mass_flow_rate_g_s") is not None, p)
check("each failed plot is recorded with the script's status and last line",
      set(failed) == {"flow", "heap"} and all("exited with status 3: Traceback: boom" in v for v in failed.values())
      and s.get("plots") == {}, p)
check("each failed plot is reported on stderr",
      sum("plot flow.png failed" in l or "plot heap.png failed" in l for l in p.stderr.splitlines()) == 2, p)
check("the summary names the commands that make the plots",
      "plot_flow.py" in s.get("plot_commands", {}).get("flow", "") and
      "plot_heap.py" in s.get("plot_commands", {}).get("heap", ""), p)

# no Python at all, and a Python without matplotlib: one line with the commands, nothing run
for name, py, why in (("no Python", os.path.join(work, "nonexistent", "python3"), "no Python at"),
                      ("no matplotlib", no_mpl, "cannot import matplotlib")):
    p = run(["--reanalyse", d], python=py)
    s = summary(d)
    lines = [l for l in p.stderr.splitlines() if l.strip()]
    check("%s: --reanalyse exits 0 with one line naming the reason and both commands" % name,
          p.returncode == 0 and len(lines) == 1 and why in lines[0] and "plot_flow.py" in lines[0]
          and "plot_heap.py" in lines[0] and "make them later" in lines[0], p)
    check("%s: summary.json records why the plots were skipped" % name,
          all(why in s["plots_skipped"].get(k, "") for k in ("flow", "heap")) and s["plots"] == {}
          and s["plots_failed"] == {}, p)
called = open(no_mpl + ".called").read().split("\n") if os.path.exists(no_mpl + ".called") else []
check("without matplotlib only the import probe ran", [c for c in called if c] == ["-c import matplotlib, numpy"])

# --no-plots: nothing attempted, nothing printed about plots
if os.path.exists(failing + ".called"):
    os.remove(failing + ".called")
p = run(["--reanalyse", d, "--no-plots"], python=failing)
s = summary(d)
check("--no-plots: no plot attempted, recorded as skipped",
      p.returncode == 0 and not os.path.exists(failing + ".called") and "plot" not in p.stderr
      and s["plots_skipped"] == {"flow": "--no-plots", "heap": "--no-plots"}, p)

# a run stopped with --stop-at makes no plots (they are made when it ends)
d2 = os.path.join(work, "stopped")
p = run(["--out", d2, "--stop-at", "0.002"] + SMALL, python=failing)
s = summary(d2)
check("a stopped run attempts no plot and says why",
      p.returncode == 0 and not os.path.exists(failing + ".called")
      and "--stop-at" in s["plots_skipped"].get("flow", "") and "--stop-at" in s["plots_skipped"].get("heap", ""), p)

# the real thing, when /usr/bin/python3 has matplotlib: the run's own PNG files, listed in the
# summary, and --reanalyse remaking them
probe = subprocess.run(["/usr/bin/python3", "-c", "import matplotlib, numpy"], capture_output=True) \
    if os.path.exists("/usr/bin/python3") else None
if probe is None or probe.returncode != 0:
    print("skip: /usr/bin/python3 cannot import matplotlib and numpy: the real plots are not checked")
else:
    def pngs(where):
        return all(os.path.exists(os.path.join(where, f)) and
                   open(os.path.join(where, f), "rb").read(8) == b"\x89PNG\r\n\x1a\n" for f in ("flow.png", "heap.png"))

    d3 = os.path.join(work, "real")
    p = run(["--out", d3] + SMALL + ["--set", "particles=200"])
    s = summary(d3)
    check("with matplotlib: the run writes flow.png and heap.png and lists them",
          p.returncode == 0 and s["plots"] == {"flow": "flow.png", "heap": "heap.png"} and pngs(d3)
          and s["plots_failed"] == {} and s["plots_skipped"] == {} and "plots" in p.stdout, p)
    for f in ("flow.png", "heap.png"):
        if os.path.exists(os.path.join(d, f)):
            os.remove(os.path.join(d, f))
    p = run(["--reanalyse", d])
    s = summary(d)
    check("with matplotlib: --reanalyse writes flow.png and heap.png and lists them",
          p.returncode == 0 and s["plots"] == {"flow": "flow.png", "heap": "heap.png"} and pngs(d)
          and s["plots_failed"] == {} and "plots" in p.stdout, p)
sys.exit(1 if bad else 0)
