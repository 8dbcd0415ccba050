#!/usr/bin/env python3
"""Proven fraction of a box against time and against split depth, from the time stamps
that `comanip prove --timing` writes for every node of the bisection as it finishes.

Usage: fraction.py OUT.png LABEL=TIMING.csv [LABEL=TIMING.csv ...]

Left: the volume fraction of the box proven to converge against the wall-clock time
(solid) and the process CPU time (dotted) since the command started (the c_lo proof
included; log scale); dashed, where some box is proven to fail, converge or fail. Right: the same fractions against the split
depth: the bisection proves one depth after another, so the fraction at depth k is that
of the leaves of depth <= k, which is what `--depth k` would report. A run stopped before
its last depth finished (its leaves' volumes do not add up to 1) shows that depth only in
the time curves. Prints the table of docs/prove.md §3 (one row per finished depth).
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    """(c_lo proof wall and CPU seconds, node rows) of a --timing file."""
    proof = (0.0, 0.0)
    with open(path) as f:
        lines = []
        for line in f:
            if line.startswith("# c_lo proof done:"):
                parts = line.split()
                proof = (float(parts[5].rstrip(",")), float(parts[7]))
            elif not line.startswith("#"):
                lines.append(line)
    return proof, list(csv.DictReader(lines))


def curves(nodes):
    """Per finished node: (wall, cpu, converges, proven) cumulative fractions; per finished depth:
    (depth, boxes proved at it, converges, fails, unresolved so far, wall, cpu at its end)."""
    conv = fail = 0.0
    timeline = []
    for n in nodes:
        if n["node"] == "leaf":
            v = float(n["volume_fraction"])
            conv += v if n["fate"] == "converges" else 0.0
            fail += v if n["fate"] == "fails" else 0.0
        timeline.append((float(n["wall_s"]), float(n["cpu_s"]), conv, conv + fail))
    leaves_total = sum(float(n["volume_fraction"]) for n in nodes if n["node"] == "leaf")
    complete = abs(leaves_total - 1.0) < 1e-9
    deepest = max(int(n["depth"]) for n in nodes)
    rows = []
    for k in range(deepest + 1 if complete else deepest):
        upto = [n for n in nodes if int(n["depth"]) <= k]
        leaves = [n for n in upto if n["node"] == "leaf"]
        c = sum(float(n["volume_fraction"]) for n in leaves if n["fate"] == "converges")
        f = sum(float(n["volume_fraction"]) for n in leaves if n["fate"] == "fails")
        at = [n for n in nodes if int(n["depth"]) == k]
        rows.append((k, len(at), c, f, 1.0 - c - f, max(float(n["wall_s"]) for n in at),
                     max(float(n["cpu_s"]) for n in at)))
    return timeline, rows, complete


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out = sys.argv[1]
    plt.rcParams.update({"font.size": 10, "axes.grid": True, "grid.alpha": 0.3})
    fig, (ax_t, ax_d) = plt.subplots(1, 2, figsize=(11, 4.6), dpi=100)
    colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]
    for i, arg in enumerate(sys.argv[2:]):
        label, _, path = arg.partition("=")
        proof, nodes = read(path)
        timeline, rows, complete = curves(nodes)
        colour = colours[i % len(colours)]
        start = [(proof[0], proof[1], 0.0, 0.0)] if proof[1] > 0 else []  # log axes: no zero time
        points = start + timeline
        wall, cpu = [t[0] for t in points], [t[1] for t in points]
        conv, proven = [100 * t[2] for t in points], [100 * t[3] for t in points]
        ax_t.step(wall, conv, where="post", color=colour, label=label)
        ax_t.step(cpu, conv, where="post", color=colour, linewidth=0.8, linestyle=":")
        if any(p != c for p, c in zip(proven, conv)):
            ax_t.step(wall, proven, where="post", color=colour, linestyle="--", label=f"{label}: converges or fails")
        depth = [r[0] for r in rows]
        ax_d.plot(depth, [100 * r[2] for r in rows], "o-", color=colour, markersize=4, label=label)
        if any(r[3] > 0 for r in rows):
            ax_d.plot(depth, [100 * (r[2] + r[3]) for r in rows], "s--", color=colour,
                      label=f"{label}: converges or fails")
        print(f"{label} ({path}): c_lo proof wall {proof[0]:.1f} s, CPU {proof[1]:.1f} s; "
              f"{'finished' if complete else 'stopped before its last depth finished'}")
        print("| depth | boxes proved at it | converges | fails | unresolved | wall at its end | CPU at its end |")
        print("|---|---|---|---|---|---|---|")
        for k, n, c, f, u, w, t in rows:
            print(f"| {k} | {n} | {100 * c:.2f} % | {100 * f:.2f} % | {100 * u:.2f} % | {w:.1f} s | {t:.1f} s |")
        if not complete:
            last = timeline[-1]
            print(f"| (stopped) | | {100 * last[2]:.2f} % | {100 * (last[3] - last[2]):.2f} % | | {last[0]:.1f} s |"
                  f" {last[1]:.1f} s |")
    ax_t.set_xscale("log")
    ax_t.set_xlabel("time since the command started [s]: wall clock (solid), CPU (dotted)")
    ax_t.set_ylabel("volume of the box proven to converge [%]")
    ax_t.set_ylim(0, 100)
    ax_t.legend(fontsize=7, loc="upper left")
    ax_d.set_xlabel("split depth")
    ax_d.set_ylabel("volume of the box proven to converge [%]")
    ax_d.set_ylim(0, 100)
    ax_d.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print(f"wrote {out}", file=sys.stderr)


if __name__ == "__main__":
    main()
