#!/usr/bin/env python3
"""Plot the curves of lithodem laboratory tests (examples/ucs, examples/direct_tension).

Usage:
    tools/plot_stress_strain.py OUT [OUT ...] [--labels A B ...] [--output FILE]

Each OUT is the --out folder of a test run, holding curve.csv and summary.json. The figure
has three panels, like Fig. 15 of the weathering paper:
  (a) axial stress (MPa) against axial strain (%), from the platens or grips (solid) and from
      the gauge bands inside the sample (dashed), with the E fit window and the peak marked;
  (b) lateral strain against axial strain (the slope is -nu);
  (c) bond failure rate (% of the bonds intact when loading began) against axial strain,
      tension against shear-rolling (Fig. 15b).
With one folder the figure is written to OUT/stress_strain.png and OUT/stress_strain.svg, with
several to stress_strain.png and .svg in the working folder (or --output FILE.png / FILE.svg,
and its twin). The legends sit below the panels, outside the axes, so that they cover no curve.
Needs matplotlib (Debian: python3-matplotlib, installed by tools/install-deps; run it with
/usr/bin/python3 when another python3 comes first on PATH).
"""

import argparse
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_curve(folder):
    path = os.path.join(folder, "curve.csv")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no records")
    cols = {k: [float(r[k]) for r in rows] for k in rows[0].keys()}
    return cols


def read_summary(folder):
    path = os.path.join(folder, "summary.json")
    if not os.path.exists(path):
        return {}
    with open(path) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", nargs="+", help="output folders of ucs / direct_tension runs")
    ap.add_argument("--labels", nargs="*", help="legend labels (default: folder names)")
    ap.add_argument("--output", help="image file (default: see above)")
    a = ap.parse_args()
    labels = a.labels if a.labels else [os.path.basename(os.path.normpath(f)) for f in a.folders]
    if len(labels) != len(a.folders):
        sys.exit("--labels: one label per folder")

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6))
    for i, (folder, label) in enumerate(zip(a.folders, labels)):
        c = read_curve(folder)
        s = read_summary(folder)
        colour = f"C{i}"
        eps = [100 * e for e in c["axial_strain"]]
        gauge = [100 * e for e in c["gauge_strain"]]
        sig = [x / 1e6 for x in c["axial_stress_Pa"]]
        ax[0].plot(eps, sig, color=colour, label=f"{label} (platens/grips)")
        ax[0].plot(gauge, sig, color=colour, ls="--", lw=0.9, label=f"{label} (gauge)")
        if s.get("peak_stress_Pa") is not None:
            ax[0].plot([100 * s["strain_at_peak"]], [s["peak_stress_Pa"] / 1e6], "o", color=colour)
        fit = s.get("elastic_fit", {})
        if s.get("E_Pa") and fit:
            lo, hi = fit["stress_low_Pa"], fit["stress_high_Pa"]
            ax[0].axhspan(lo / 1e6, hi / 1e6, color=colour, alpha=0.08)
            ax[0].annotate(f"E = {s['E_Pa'] / 1e9:.1f} GPa, nu = {s['nu']:.3f}",
                           xy=(0.02, 0.95 - 0.07 * i), xycoords="axes fraction", color=colour, fontsize=9)
        ax[1].plot(eps, [100 * e for e in c["lateral_strain"]], color=colour, label=label)
        ax[2].plot(eps, [100 * r for r in c["tension_failure_rate"]], color=colour, label=f"{label}: tension")
        ax[2].plot(eps, [100 * r for r in c["shear_rolling_failure_rate"]], color=colour, ls="--",
                   label=f"{label}: shear-rolling")
    ax[0].set_xlabel("axial strain (%)")
    ax[0].set_ylabel("axial stress (MPa)")
    ax[0].set_title("(a) stress-strain")
    ax[1].set_xlabel("axial strain (%)")
    ax[1].set_ylabel("lateral strain (%)")
    ax[1].set_title("(b) lateral strain")
    ax[2].set_xlabel("axial strain (%)")
    ax[2].set_ylabel("bond failure rate (%)")
    ax[2].set_title("(c) bond failures by mode")
    for x in ax:
        x.grid(alpha=0.3)
        # Below the panel, outside the axes: a legend inside would cover curves that fill it.
        x.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.17), ncol=2, frameon=False)
    fig.tight_layout()
    out = a.output or (os.path.join(a.folders[0], "stress_strain.png") if len(a.folders) == 1 else "stress_strain.png")
    base, ext = os.path.splitext(out)
    if ext.lower() not in (".png", ".svg"):
        sys.exit(f"--output {out}: give a .png or .svg file name (the other one is written beside it)")
    for path in (base + ".png", base + ".svg"):
        # bbox_inches="tight": the legends below the axes stay inside the picture.
        fig.savefig(path, dpi=120, bbox_inches="tight")
        print(path)


if __name__ == "__main__":
    main()
