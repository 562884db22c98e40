#!/usr/bin/python3
"""Flow curves in the style of the reference paper's Fig. 8 (A cumulative mass, B mass flow rate,
C cumulative count, D number flow rate) from one or more hall_flow output directories, optionally
with a LIGGGHTS flow record ('time mass_out n_out n_in', as the LIGGGHTS 3.8 hall-small reference case) overlaid.
Time is counted from the plug removal.
  /usr/bin/python3 plot_flow.py OUT1 [OUT2 ...] [--label L1 ...] [--liggghts FILE] -o flow.png"""
import argparse
import csv
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def smooth(y, n):
    if n <= 1 or len(y) < n:
        return y
    return np.convolve(y, np.ones(n) / n, mode="same")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--label", nargs="*")
    ap.add_argument("--liggghts", help="LIGGGHTS flow record to overlay")
    ap.add_argument("--smooth", type=int, default=5, help="moving average of the rates [samples]")
    ap.add_argument("-o", "--output", default="flow.png")
    a = ap.parse_args()
    fig, ax = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    series = []
    for k, d in enumerate(a.dirs):
        rows = list(csv.DictReader(open(os.path.join(d, "flow.csv"))))
        if len(rows) < 2:
            raise SystemExit("plot_flow.py: %s: flow.csv holds %d rows (the flow record starts at the plug removal)"
                             % (d, len(rows)))
        s = json.load(open(os.path.join(d, "summary.json")))
        t = np.array([float(r["time_s"]) for r in rows]) - (s["plug_open_s"] or 0.0)
        m = np.array([float(r["mass_out_kg"]) for r in rows]) * 1e3
        n = np.array([float(r["count_out"]) for r in rows])
        lab = a.label[k] if a.label and k < len(a.label) else os.path.basename(os.path.normpath(d))
        q = s["mass_flow_rate_g_s"]
        series.append((lab + (" (Q = %.1f g/s)" % q if q else ""), t, m, n))
    if a.liggghts:
        d = np.loadtxt(a.liggghts)
        series.append(("LIGGGHTS 3.8", d[:, 0] - d[0, 0] + 1e-3, d[:, 1] * 1e3, d[:, 2]))
    for lab, t, m, n in series:
        dt = np.gradient(t)
        ax[0, 0].plot(t, m, label=lab)
        ax[0, 1].plot(t, smooth(np.gradient(m) / dt, a.smooth), label=lab)
        ax[1, 0].plot(t, n, label=lab)
        ax[1, 1].plot(t, smooth(np.gradient(n) / dt, a.smooth), label=lab)
    titles = [("A: cumulative mass", "mass out [g]"), ("B: mass flow rate", "rate [g/s]"),
              ("C: cumulative count", "particles out"), ("D: number flow rate", "rate [1/s]")]
    for axis, (tt, yl) in zip(ax.flat, titles):
        axis.set_title(tt)
        axis.set_ylabel(yl)
        axis.grid(alpha=0.3)
    for axis in ax[1]:
        axis.set_xlabel("time after plug removal [s]")
    ax[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.output, dpi=120)
    print("wrote", a.output)


if __name__ == "__main__":
    main()
