#!/usr/bin/env python3
"""Proven boxes (comanip prove CSV) over sampled fates (comanip roa CSV), in the
(eps1(0), eps2(0)) plane, in two slices: d_hat(0) at the middle of the lower and of
the upper half of the boxes' d_hat range. Each panel draws the leaf boxes that hold
its slice, coloured by their proven fate, and the samples of its half of the d_hat
range as dots coloured by their sampled fate.

Usage: figure.py PROVE.csv ROA.csv OUT.png
PROVE.csv is the --out CSV of comanip prove or its --timing file (the leaves of a run
stopped early carry their boxes there; the boxes still pending when it stopped are left
blank, and the percentages are of the whole root box).
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.patches as patches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

FATE_COLOUR = {"converges": "#4daf4a", "fails": "#e41a1c", "unresolved": "#bbbbbb"}
SAMPLE_COLOUR = {"converged": "#1b7837", "certified": "#1b7837", "singular": "#b2182b"}


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def main():
    boxes = [b for b in rows(sys.argv[1]) if b.get("eps1_lo")]  # a --timing file's splits have no box
    samples, out = rows(sys.argv[2]), sys.argv[3]
    timing = "volume_fraction" in boxes[0]
    for b in boxes:
        if timing:
            b["volume"] = b["volume_fraction"]
    d_lo = min(float(b["d_hat_lo"]) for b in boxes)
    d_hi = max(float(b["d_hat_hi"]) for b in boxes)
    total = 1.0 if timing else sum(float(b["volume"]) for b in boxes)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.8), sharey=True)
    for panel, ax in enumerate(axes):
        h0, h1 = d_lo + panel * (d_hi - d_lo) / 2, d_lo + (panel + 1) * (d_hi - d_lo) / 2
        cut = 0.5 * (h0 + h1)
        for b in boxes:
            if not float(b["d_hat_lo"]) <= cut <= float(b["d_hat_hi"]):
                continue
            x0, x1 = math.degrees(float(b["eps1_lo"])), math.degrees(float(b["eps1_hi"]))
            y0, y1 = math.degrees(float(b["eps2_lo"])), math.degrees(float(b["eps2_hi"]))
            ax.add_patch(patches.Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor=FATE_COLOUR[b["fate"]],
                                           edgecolor="k", linewidth=0.5))
        part = [s for s in samples if h0 <= float(s["d_hat"]) <= h1]
        for good, colour, name in [(True, "#1b5e20", "converged or certified"), (False, "#b2182b", "other")]:
            pts = [s for s in part if (s["fate"] in ("converged", "certified")) == good]
            ax.scatter([float(s["eps1_deg"]) for s in pts], [float(s["eps2_deg"]) for s in pts], s=7, c=colour,
                       label=f"sampled, d_hat(0) in [{h0:.3g}, {h1:.3g}] m: {name} ({len(pts)})", zorder=3)
        if panel == 0:
            for fate, colour in FATE_COLOUR.items():
                v = sum(float(b["volume"]) for b in boxes if b["fate"] == fate)
                n = sum(1 for b in boxes if b["fate"] == fate)
                ax.add_patch(patches.Rectangle((0, 0), 0, 0, facecolor=colour, edgecolor="k",
                                               label=f"proven {fate}: {n} boxes, {100 * v / total:.1f} % of all"))
        ax.autoscale_view()
        ax.set_xlabel("eps1(0) [deg]")
        if panel == 0:
            ax.set_ylabel("eps2(0) [deg]")
        ax.set_title(f"boxes holding d_hat(0) = {cut:.3g} m", fontsize=9)
        ax.legend(fontsize=6.5, loc="lower left", framealpha=0.9)
    fig.tight_layout()
    fig.savefig(out, dpi=120)


if __name__ == "__main__":
    main()
