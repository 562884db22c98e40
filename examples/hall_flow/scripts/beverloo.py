#!/usr/bin/python3
"""Beverloo check: run hall_flow at several orifice diameters (same powder, same preset) and fit
Q = C rho_b sqrt(g) (D - k d)^2.5. Linearised: Q^(1/2.5) = a D + b, so k = -b / (a d) and
C = a^2.5 / (rho_b sqrt(g)), with rho_b the mean bulk density of the settled fills and d = d50.
Fit quality: r^2 of the linear fit and the rms relative deviation of Q from the fitted law.
  beverloo.py run --exe hall_flow --preset default --out DIR --diameters 7,9,11,13,15 [--set k=v ...]
  beverloo.py fit DIR  (also run by 'run' at the end; writes DIR/beverloo.csv, beverloo.json, beverloo.png)"""
import argparse
import json
import math
import os
import subprocess
import sys


def run(a):
    for dmm in [float(x) for x in a.diameters.split(",")]:
        d = os.path.join(a.out, "D%gmm" % dmm)
        if os.path.exists(os.path.join(d, "summary.json")):
            continue
        cmd = [a.exe, "--preset", a.preset, "--out", d, "--set", "orifice_diameter_m=%g" % (dmm * 1e-3),
               "--set", "progress_every_s=0", "--set", "vtk_every_s=0"]
        for s in a.set:
            cmd += ["--set", s]
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(d, "run.log"), "w") as log:
            rc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT).returncode
        print("D = %g mm: status %d" % (dmm, rc), flush=True)
    return fit(a.out)


def fit(out):
    rows = []
    for name in sorted(os.listdir(out)):
        p = os.path.join(out, name, "summary.json")
        if not os.path.exists(p):
            continue
        s = json.load(open(p))
        if not s["mass_flow_rate_g_s"]:
            continue
        b = s["beverloo"]
        rows.append({"D_m": b["D_sim_m"], "d_m": b["d_sim_m"], "Q_kg_s": s["mass_flow_rate_g_s"] * 1e-3,
                     "rho_b": b["bulk_density_kg_m3"], "samples": s["steady_flow"]["samples"],
                     "r2_window": s["steady_flow"]["r2"], "particles": s["particles"], "g": s["inputs"]["gravity_m_s2"]})
    rows.sort(key=lambda r: r["D_m"])
    if len(rows) < 3:
        print("need at least 3 diameters with a flow rate")
        return 1
    xs = [r["D_m"] for r in rows]
    ys = [r["Q_kg_s"] ** 0.4 for r in rows]
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys))
    syy = sum((y - my) ** 2 for y in ys)
    a_ = sxy / sxx
    b_ = my - a_ * mx
    d = rows[0]["d_m"]
    known = [r["rho_b"] for r in rows if r["rho_b"]]  # null: not measured (summary.json's reasons say why)
    if not known:
        print("no run has a bulk density (summary.json: reasons.beverloo.bulk_density_kg_m3); set bulk_density_kg_m3")
        return 1
    rho = sum(known) / len(known)
    g = rows[0]["g"]
    k = -b_ / (a_ * d)
    C = a_ ** 2.5 / (rho * math.sqrt(g))
    pred = [C * rho * math.sqrt(g) * max(0.0, x - k * d) ** 2.5 for x in xs]
    rel = [(r["Q_kg_s"] - p) / p for r, p in zip(rows, pred)]
    res = {"C": C, "k": k, "d_m": d, "bulk_density_kg_m3": rho, "r2_linearised": sxy * sxy / (sxx * syy),
           "rms_relative_deviation": math.sqrt(sum(e * e for e in rel) / n),
           "points": [{"D_m": r["D_m"], "D_over_d": r["D_m"] / d, "Q_g_s": r["Q_kg_s"] * 1e3, "fit_g_s": p * 1e3,
                       "steady_samples": r["samples"], "particles": r["particles"]} for r, p in zip(rows, pred)]}
    # C at the anchor's fixed k = 1.5 (least squares in Q over the points)
    gk = [rho * math.sqrt(g) * (x - 1.5 * d) ** 2.5 for x in xs]
    res["C_at_k1.5"] = sum(q["Q_kg_s"] * w for q, w in zip(rows, gk)) / sum(w * w for w in gk)
    json.dump(res, open(os.path.join(out, "beverloo.json"), "w"), indent=2)
    with open(os.path.join(out, "beverloo.csv"), "w") as f:
        f.write("D_m,D_over_d50,Q_g_s,fit_g_s,steady_samples\n")
        for p in res["points"]:
            f.write("%g,%g,%g,%g,%d\n" % (p["D_m"], p["D_over_d"], p["Q_g_s"], p["fit_g_s"], p["steady_samples"]))
    print("Beverloo fit: C = %.4f, k = %.3f (d = %.3g m, rho_b = %.0f kg/m3), r2 = %.5f, rms dev %.1f %%; C(k=1.5) = %.4f" % (
        C, k, d, rho, res["r2_linearised"], 100 * res["rms_relative_deviation"], res["C_at_k1.5"]))
    for p in res["points"]:
        print("  D = %.1f mm (D/d50 = %.1f): Q = %.2f g/s, fit %.2f g/s, %d samples in the 20-80 %% window" % (
            p["D_m"] * 1e3, p["D_over_d"], p["Q_g_s"], p["fit_g_s"], p["steady_samples"]))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(5, 4))
        ax.plot([x * 1e3 for x in xs], [r["Q_kg_s"] * 1e3 for r in rows], "o", label="hall_flow")
        xx = [xs[0] + (xs[-1] - xs[0]) * i / 50 for i in range(51)]
        ax.plot([x * 1e3 for x in xx], [C * rho * math.sqrt(g) * max(0, x - k * d) ** 2.5 * 1e3 for x in xx],
                "-", label="Beverloo C = %.3f, k = %.2f" % (C, k))
        ax.set_xlabel("orifice diameter D [mm]")
        ax.set_ylabel("steady mass flow Q [g/s]")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(out, "beverloo.png"), dpi=120)
    except ImportError:
        pass
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--exe", required=True)
    r.add_argument("--preset", default="default")
    r.add_argument("--out", required=True)
    r.add_argument("--diameters", default="7,9,11,13,15", help="orifice diameters [mm]")
    r.add_argument("--set", action="append", default=[])
    f = sub.add_parser("fit")
    f.add_argument("out")
    a = ap.parse_args()
    return run(a) if a.cmd == "run" else fit(a.out)


if __name__ == "__main__":
    sys.exit(main())
