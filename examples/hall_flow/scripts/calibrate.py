#!/usr/bin/python3
"""Calibration of sliding x rolling friction with the virtual Hall flow meter.
  sweep  run hall_flow over a grid of (sliding, rolling) in parallel processes, collect
         DIR/sweep.csv (one row per cell) and draw heat maps (the paper's Fig. 6)
  match  given a target Hall value [s/50 g] and angle of repose [deg], rank the cells of a
         sweep.csv by their relative distance to the target (and refine it bilinearly)
  plot   redraw the heat maps of a sweep.csv
Examples:
  calibrate.py sweep --exe build/examples/hall_flow/hall_flow --preset default --out sweep \
      --sliding 0.1,0.2,0.3,0.4,0.5 --rolling 0.1,0.2,0.3,0.4,0.5 --jobs 2
  calibrate.py match sweep/sweep.csv --hall 29 --aor 32
The sweep needs only the standard library; plots need matplotlib (Debian python3-matplotlib).
A cell whose summary.json exists is not rerun (an interrupted sweep resumes)."""
import argparse
import concurrent.futures as cf
import csv
import json
import math
import os
import subprocess
import sys

COLUMNS = ["sliding", "rolling", "mass_flow_rate_g_s", "hall_s_per_50g", "aor_min_deg", "aor_mean_deg",
           "aor_max_deg", "flow_end_s", "particles", "status", "wall_time_s", "dir", "warnings"]


def cell_dir(out, mu, mur):
    return os.path.join(out, "mu%.3g_mur%.3g" % (mu, mur))


def run_cell(exe, preset, out, mu, mur, sets, fresh=False, plots=True):
    d = cell_dir(out, mu, mur)
    summ = os.path.join(d, "summary.json")
    if fresh and os.path.exists(summ):
        os.remove(summ)
    if not os.path.exists(summ):
        # a cell is rerun from its start: --force discards a checkpoint an interrupted run left
        cmd = [exe, "--preset", preset, "--out", d, "--force", "--set", "sliding=%g" % mu, "--set", "rolling=%g" % mur,
               "--set", "progress_every_s=0", "--set", "vtk_every_s=0"] + ([] if plots else ["--no-plots"])
        for s in sets:
            cmd += ["--set", s]
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, "run.log"), "w") as log:
            rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT).returncode
        if rc not in (0, 3):
            return {"sliding": mu, "rolling": mur, "status": "failed (status %d)" % rc, "dir": d}
    s = json.load(open(summ))
    a = s["aor_deg"]
    return {"sliding": mu, "rolling": mur, "mass_flow_rate_g_s": s["mass_flow_rate_g_s"],
            "hall_s_per_50g": s["hall_s_per_50g"], "aor_min_deg": a["min"], "aor_mean_deg": a["mean"],
            "aor_max_deg": a["max"], "flow_end_s": s["flow_end_s"], "particles": s["particles"],
            "status": s["status"], "wall_time_s": s["wall_time_s"], "dir": d,
            "warnings": len(s.get("warnings", []))}


def read_csv(path):
    rows = []
    for r in csv.DictReader(open(path)):
        for k in COLUMNS:
            if k not in ("status", "dir"):
                r[k] = float(r[k]) if r.get(k) not in (None, "", "None") else None
        rows.append(r)
    return rows


def heat_maps(rows, out_png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    mus = sorted({r["sliding"] for r in rows})
    murs = sorted({r["rolling"] for r in rows})
    fields = [("aor_min_deg", "AOR min [deg]"), ("aor_max_deg", "AOR max [deg]"),
              ("mass_flow_rate_g_s", "mass flow [g/s]"), ("hall_s_per_50g", "Hall [s/50 g]")]
    fig, axes = plt.subplots(1, len(fields), figsize=(4.2 * len(fields), 3.8))
    for ax, (key, title) in zip(axes, fields):
        z = np.full((len(murs), len(mus)), np.nan)
        for r in rows:
            if r.get(key) is not None:
                z[murs.index(r["rolling"]), mus.index(r["sliding"])] = r[key]
        im = ax.imshow(z, origin="lower", cmap="viridis", aspect="auto")
        for i in range(len(murs)):
            for j in range(len(mus)):
                if not math.isnan(z[i, j]):
                    ax.text(j, i, "%.1f" % z[i, j], ha="center", va="center", color="w", fontsize=8)
        ax.set_xticks(range(len(mus)), ["%g" % m for m in mus])
        ax.set_yticks(range(len(murs)), ["%g" % m for m in murs])
        ax.set_xlabel("sliding friction")
        ax.set_ylabel("rolling friction")
        ax.set_title(title)
        fig.colorbar(im, ax=ax, shrink=0.8)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    print("wrote", out_png)


def match(rows, hall, aor, w_hall=1.0, w_aor=1.0, top=3):
    """Relative distance sqrt(w_h ((H - H*)/H*)^2 + w_a ((A - A*)/A*)^2) per cell (A = mean AOR)."""
    scored = []
    for r in rows:
        if r["hall_s_per_50g"] is None or r["aor_mean_deg"] is None:
            continue
        dh = (r["hall_s_per_50g"] - hall) / hall
        da = (r["aor_mean_deg"] - aor) / aor
        scored.append((math.sqrt(w_hall * dh * dh + w_aor * da * da), r))
    scored.sort(key=lambda x: x[0])
    return scored[:top]


def refine(rows, hall, aor, w_hall=1.0, w_aor=1.0, n=41):
    """Bilinear interpolation of Hall and AOR over the grid; the best point of an n x n mesh."""
    mus = sorted({r["sliding"] for r in rows})
    murs = sorted({r["rolling"] for r in rows})
    if len(mus) < 2 or len(murs) < 2:
        return None
    grid = {(r["sliding"], r["rolling"]): r for r in rows}

    def val(key, mu, mur):
        i = max(0, min(len(mus) - 2, sum(m <= mu for m in mus) - 1))
        j = max(0, min(len(murs) - 2, sum(m <= mur for m in murs) - 1))
        x0, x1, y0, y1 = mus[i], mus[i + 1], murs[j], murs[j + 1]
        c = [grid.get(p, {}).get(key) for p in ((x0, y0), (x1, y0), (x0, y1), (x1, y1))]
        if any(v is None for v in c):
            return None
        u, v = (mu - x0) / (x1 - x0), (mur - y0) / (y1 - y0)
        return (1 - u) * (1 - v) * c[0] + u * (1 - v) * c[1] + (1 - u) * v * c[2] + u * v * c[3]

    best = None
    for a in range(n):
        for b in range(n):
            mu = mus[0] + (mus[-1] - mus[0]) * a / (n - 1)
            mur = murs[0] + (murs[-1] - murs[0]) * b / (n - 1)
            h, an = val("hall_s_per_50g", mu, mur), val("aor_mean_deg", mu, mur)
            if h is None or an is None:
                continue
            d = math.sqrt(w_hall * ((h - hall) / hall) ** 2 + w_aor * ((an - aor) / aor) ** 2)
            if best is None or d < best[0]:
                best = (d, mu, mur, h, an)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("sweep")
    s.add_argument("--exe", required=True)
    s.add_argument("--preset", default="default")
    s.add_argument("--out", required=True)
    s.add_argument("--sliding", default="0.1,0.2,0.3,0.4,0.5")
    s.add_argument("--rolling", default="0.1,0.2,0.3,0.4,0.5")
    s.add_argument("--jobs", type=int, default=2, help="parallel hall_flow processes")
    s.add_argument("--set", action="append", default=[], help="extra key=value for every cell")
    s.add_argument("--no-plot", action="store_true", help="no heat maps, and no plots of the cells (hall_flow --no-plots)")
    s.add_argument("--fresh", action="store_true", help="rerun cells that already have a summary.json")
    m = sub.add_parser("match")
    m.add_argument("csv")
    m.add_argument("--hall", type=float, required=True, help="target Hall value [s/50 g]")
    m.add_argument("--aor", type=float, required=True, help="target angle of repose [deg]")
    m.add_argument("--w-hall", type=float, default=1.0)
    m.add_argument("--w-aor", type=float, default=1.0)
    m.add_argument("--top", type=int, default=3)
    p = sub.add_parser("plot")
    p.add_argument("csv")
    p.add_argument("-o", "--output")
    a = ap.parse_args()

    if a.cmd == "sweep":
        mus = [float(x) for x in a.sliding.split(",")]
        murs = [float(x) for x in a.rolling.split(",")]
        os.makedirs(a.out, exist_ok=True)
        rows = []
        with cf.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as ex:  # each thread waits on a process
            futs = [ex.submit(run_cell, a.exe, a.preset, a.out, mu, mur, a.set, a.fresh, not a.no_plot)
                    for mu in mus for mur in murs]
            for f in cf.as_completed(futs):
                r = f.result()
                rows.append(r)
                print("mu %.3g mur %.3g: Q %s g/s, Hall %s s, AOR %s-%s deg [%s%s]" % (
                    r["sliding"], r["rolling"], r.get("mass_flow_rate_g_s"), r.get("hall_s_per_50g"),
                    r.get("aor_min_deg"), r.get("aor_max_deg"), r.get("status"),
                    ", %d warning(s) in summary.json" % r["warnings"] if r.get("warnings") else ""), flush=True)
        rows.sort(key=lambda r: (r["sliding"], r["rolling"]))
        path = os.path.join(a.out, "sweep.csv")
        with open(path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=COLUMNS)
            w.writeheader()
            for r in rows:
                w.writerow({k: r.get(k) for k in COLUMNS})
        print("wrote", path)
        if not a.no_plot:
            heat_maps(read_csv(path), os.path.join(a.out, "heatmap.png"))
    elif a.cmd == "match":
        rows = read_csv(a.csv)
        best = match(rows, a.hall, a.aor, a.w_hall, a.w_aor, a.top)
        if not best:
            print("no cell with both a Hall value and an angle of repose")
            return 1
        print("target: Hall %.2f s/50 g, AOR %.2f deg (distance: relative, weights %g/%g)" % (a.hall, a.aor, a.w_hall, a.w_aor))
        for d, r in best:
            print("  sliding %.3g rolling %.3g: Hall %.2f s/50 g, AOR %.2f deg (%.2f-%.2f), distance %.3f" % (
                r["sliding"], r["rolling"], r["hall_s_per_50g"], r["aor_mean_deg"], r["aor_min_deg"], r["aor_max_deg"], d))
        ref = refine(rows, a.hall, a.aor, a.w_hall, a.w_aor)
        if ref:
            print("  interpolated optimum: sliding %.3f rolling %.3f: Hall %.2f, AOR %.2f, distance %.3f"
                  " (bilinear between cells; confirm with a run)" % (ref[1], ref[2], ref[3], ref[4], ref[0]))
    else:
        heat_maps(read_csv(a.csv), a.output or os.path.join(os.path.dirname(a.csv) or ".", "heatmap.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
