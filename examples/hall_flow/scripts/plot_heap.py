#!/usr/bin/python3
"""Re-measures the angle of repose from DIR/final_particles.csv with an independent numpy
implementation of the hall-small anchor method (polar grid around the median x, y; 8 sectors x
1 d50 bins; cell height max(z + r) above the plate; foot = first bin whose median height < 1 d50,
searched from the first bin with every sector filled;
per-sector line over 0.2-0.8 of the foot radius) and plots the per-sector surface profiles.
  /usr/bin/python3 plot_heap.py DIR [-o heap.png]"""
import argparse
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("-o", "--output")
    a = ap.parse_args()
    s = json.load(open(os.path.join(a.dir, "summary.json")))
    inp = s["inputs"]
    d50 = inp["d50_m"] * inp["particle_scale"]
    zp = s["geometry_derived_m"]["plate_z"]
    z_exit = -inp["throat_length_m"] * inp["geometry_scale"]
    p = np.genfromtxt(os.path.join(a.dir, "final_particles.csv"), delimiter=",", names=True)
    keep = p["z"] <= z_exit - d50
    if keep.sum() < 10:
        raise SystemExit("plot_heap.py: %s: only %d particles below the funnel, no heap to plot" % (a.dir, keep.sum()))
    x, y, z, r = p["x"][keep], p["y"][keep], p["z"][keep], p["radius"][keep]
    cx, cy = np.median(x), np.median(y)
    rho = np.hypot(x - cx, y - cy)
    phi = np.mod(np.arctan2(y - cy, x - cx), 2 * np.pi)
    ns = int(inp["aor_sectors"])
    bw = inp["aor_bin_d50"] * d50
    nb = int(rho.max() / bw) + 1
    h = np.full((nb, ns), np.nan)
    b = np.minimum(nb - 1, (rho / bw).astype(int))
    sct = np.minimum(ns - 1, (phi / (2 * np.pi) * ns).astype(int))
    top = z + r - zp
    for bi, si, t in zip(b, sct, top):
        if np.isnan(h[bi, si]) or t > h[bi, si]:
            h[bi, si] = t
    med = np.median(np.nan_to_num(h, nan=0.0), axis=1)
    filled = np.sum(~np.isnan(h), axis=1)
    first = np.nonzero(filled == ns)[0]
    first = first[0] if len(first) else nb
    below = np.nonzero((med < inp["aor_foot_d50"] * d50) & (np.arange(nb) >= first))[0]
    foot = ((below[0] if len(below) else nb - 1) + 0.5) * bw
    rc = (np.arange(nb) + 0.5) * bw
    angles = []
    fig, ax = plt.subplots(figsize=(6, 4))
    for k in range(ns):
        m = (rc >= inp["aor_fit_lo"] * foot) & (rc <= inp["aor_fit_hi"] * foot) & ~np.isnan(h[:, k])
        if m.sum() >= 2:  # as the C++ analysis: a sector needs 2 filled bins in the fit window
            angles.append(np.degrees(np.arctan(-np.polyfit(rc[m], h[m, k], 1)[0])))
            label = "sector %d: %.1f deg" % (k, angles[-1])
        else:
            label = "sector %d: no fit" % k
        ax.plot(rc * 1e3, h[:, k] * 1e3, ".-", lw=0.8, label=label)
    ax.axvspan(inp["aor_fit_lo"] * foot * 1e3, inp["aor_fit_hi"] * foot * 1e3, color="0.9", label="fit window")
    ax.set_xlabel("distance from heap axis [mm]")
    ax.set_ylabel("surface height above plate [mm]")
    mean = s["aor_deg"]["mean"]
    summary = "%.2f" % mean if mean is not None else "none"
    if angles:
        ax.set_title("heap: AOR %.2f deg (%.2f-%.2f); C++ summary %s" % (
            np.mean(angles), min(angles), max(angles), summary))
    else:
        ax.set_title("heap: no sector could be fitted; C++ summary %s" % summary, fontsize=9)
    ax.legend(fontsize=6)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    out = a.output or os.path.join(a.dir, "heap.png")
    fig.savefig(out, dpi=120)
    if angles:
        print("independent re-measurement: AOR mean %.3f deg, min %.3f, max %.3f (summary.json: %s); wrote %s" % (
            np.mean(angles), min(angles), max(angles), s["aor_deg"], out))
    else:
        print("independent re-measurement: no sector could be fitted (summary.json: %s); wrote %s" % (
            s.get("reasons", {}).get("aor_deg", s["aor_deg"]), out))


if __name__ == "__main__":
    main()
