#!/usr/bin/env python3
"""Pareto plot of bench/tradeoff: error against wall time, one point per run.

Usage:
    tools/plot_tradeoff.py OUT/tradeoff.csv [--output FILE]

The error of a run is the largest of its relative errors of E, nu and sigma_c against the
reference run (err_max). Runs that failed (an unstable step, no elastic window) are listed
in the legend title, not plotted. The Pareto front (no other run is both faster and more
accurate) is drawn as a step line. Writes FILE as PNG and beside it the same figure as SVG
(or the other way round for a .svg FILE); the legend sits right of the axes, clear of the
points. Needs matplotlib (Debian: python3-matplotlib; /usr/bin/python3 has it).
"""

import argparse
import csv
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("--output", default="speed-accuracy.png")
    a = ap.parse_args()
    rows = list(csv.DictReader(open(a.csv)))
    ok = [r for r in rows if r["ok"] == "1" and r["group"] != "reference"]
    failed = [f'{r["group"]} {r["setting"]}' for r in rows if r["ok"] != "1"]
    ref = next(r for r in rows if r["group"] == "reference")
    fig, ax = plt.subplots(figsize=(8, 5.5))
    groups = sorted({r["group"] for r in ok})
    markers = "osD^v<>px*"
    for k, g in enumerate(groups):
        pts = [r for r in ok if r["group"] == g]
        xs = [float(r["wall_s"]) for r in pts]
        # An error of exactly 0 (a run identical to the reference) sits at the bottom edge.
        ys = [max(float(r["err_max"]), 1e-5) * 100 for r in pts]
        ax.scatter(xs, ys, marker=markers[k % len(markers)], s=40, label=g)
        for r, x, y in zip(pts, xs, ys):
            ax.annotate(r["setting"], (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7)
    # Pareto front: sorted by time, keep runs more accurate than every faster one. Runs on
    # other samples (group "particles") measure sample scatter, not a setting: left out.
    front, best = [], math.inf
    for r in sorted((r for r in ok if r["group"] != "particles"), key=lambda r: float(r["wall_s"])):
        e = max(float(r["err_max"]), 1e-5) * 100
        if e < best:
            best = e
            front.append((float(r["wall_s"]), e))
    if front:
        ax.step([p[0] for p in front], [p[1] for p in front], where="post", color="k", lw=0.8, alpha=0.6,
                label="Pareto front")
    ax.axvline(float(ref["wall_s"]), color="grey", ls=":", lw=0.8)
    ax.annotate("reference", (float(ref["wall_s"]), ax.get_ylim()[0]), fontsize=7, rotation=90, va="bottom")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time of the test (s)")
    ax.set_ylabel("largest relative error of E, nu, sigma_c (%)")
    title = "lithodem speed-accuracy trade (one bonded sample, uniaxial compression)"
    ax.set_title(title, fontsize=10)
    # Outside the axes, on the right: inside, the legend covered points of the front.
    leg = ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    if failed:
        leg.set_title("failed: " + "; ".join(failed), prop={"size": 7})
    ax.grid(True, which="both", alpha=0.2)
    fig.tight_layout()
    base, ext = os.path.splitext(a.output)
    if ext.lower() not in (".png", ".svg"):
        raise SystemExit(f"--output {a.output}: give a .png or .svg file name")
    for path in (base + ".png", base + ".svg"):
        fig.savefig(path, dpi=120, bbox_inches="tight")
        print("wrote", path)


if __name__ == "__main__":
    main()
