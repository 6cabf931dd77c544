#!/usr/bin/env python3
"""Fig. 14 of examples/validate with error bars: E, nu, sigma_c, sigma_t against time, per rock.

Usage:
    tools/plot_validation.py OUT [--output PREFIX]

OUT is the output folder of validate (runs.csv, analytic_<rock>.csv). For each rock in
runs.csv it draws the four panels of Fig. 14: Eqs. (1)-(4) (analytic_<rock>.csv) as a line, the
DEM as the mean over the seeds at each time with error bars of one standard deviation over the
seeds (sample sd, n - 1; no bar with one seed), and the measured data of Tables 1 and 2 where
runs.csv has them. Writes PREFIX_<rock>.png and PREFIX_<rock>.svg (default PREFIX:
OUT/fig14_validation). Needs matplotlib (Debian: python3-matplotlib).
"""

import argparse
import csv
import math
import os
import statistics

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# (column stem, panel title, axis label, scale from SI, equation)
PROPS = [
    ("E", "(a) elastic modulus", "E (GPa)", 1e-9, "Eq. (3)", "_Pa"),
    ("nu", "(b) Poisson's ratio", "nu", 1.0, "Eq. (4)", ""),
    ("sigma_c", "(c) uniaxial compressive strength", "sigma_c (MPa)", 1e-6, "Eq. (1)", "_Pa"),
    ("sigma_t", "(d) tensile strength", "sigma_t (MPa)", 1e-6, "Eq. (2)", "_Pa"),
]


def number(text):
    """A float of a CSV field, None for an empty one (no measurement)."""
    return float(text) if text != "" else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", help="validate's output folder")
    ap.add_argument("--output", default=None, help="file prefix (default OUT/fig14_validation)")
    a = ap.parse_args()
    prefix = a.output or os.path.join(a.out, "fig14_validation")
    with open(os.path.join(a.out, "runs.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{a.out}/runs.csv has no runs")
    rocks = list(dict.fromkeys(r["rock"] for r in rows))
    for rock in rocks:
        rr = [r for r in rows if r["rock"] == rock]
        seeds = sorted({int(r["seed"]) for r in rr})
        times = sorted({float(r["time_ka"]) for r in rr})
        with open(os.path.join(a.out, f"analytic_{rock}.csv"), newline="") as f:
            an = list(csv.DictReader(f))
        fig, axes = plt.subplots(2, 2, figsize=(10, 7.5))
        for ax, (stem, title, label, scale, eq, unit) in zip(axes.flat, PROPS):
            ax.plot([float(x["time_ka"]) for x in an],
                    [float(x[stem + unit]) * scale for x in an], color="#1f77b4", label=eq)
            mean, sd, tt = [], [], []
            for t in times:
                v = [float(r[f"{stem}_dem{unit}"]) * scale for r in rr
                     if float(r["time_ka"]) == t]
                v = [x for x in v if math.isfinite(x)]
                if not v:
                    continue
                tt.append(t)
                mean.append(statistics.mean(v))
                sd.append(statistics.stdev(v) if len(v) > 1 else 0.0)
            ax.errorbar(tt, mean, yerr=sd, fmt="o", color="#d62728", ms=4, capsize=3,
                        label=f"DEM, mean ± sd over {len(seeds)} seed(s)")
            tab = {}
            for r in rr:
                x = number(r[f"{stem}_table{unit}"])
                if x is not None:
                    tab[float(r["time_ka"])] = (x * scale, r["table_row"].split(" ")[0:2])
            if tab:
                name = " ".join(next(iter(tab.values()))[1])
                ax.plot(list(tab.keys()), [v[0] for v in tab.values()], "s", mfc="none",
                        color="black", ms=7, label=f"measured ({name})")
            ax.set_title(title)
            ax.set_xlabel("weathering time t (ka)")
            ax.set_ylabel(label)
            ax.legend(fontsize=8)
            ax.grid(alpha=0.3)
        word = "seed" if len(seeds) == 1 else "seeds"
        fig.suptitle(f"{rock}: out-of-sample validation, {word} {', '.join(map(str, seeds))}")
        fig.tight_layout()
        for ext in ("png", "svg"):
            fig.savefig(f"{prefix}_{rock}.{ext}", dpi=120)
        plt.close(fig)
        print(f"{prefix}_{rock}.png, {prefix}_{rock}.svg")


if __name__ == "__main__":
    main()
