"""Shared helpers for the study plot scripts: read comanip CSVs, one figure style.

Plots are drawn from the CSV files only; nothing here recomputes the physics.
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DEG = 180.0 / np.pi


def read_text(path):
    """(metadata dict, header list, rows as lists of strings) of a comanip CSV."""
    meta, header, rows = {}, None, []
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if line.startswith("# "):
                k, _, v = line[2:].partition(": ")
                meta[k] = v
            elif header is None:
                header = line.split(",")
            elif line:
                rows.append(line.split(","))
    return meta, header, rows


def read(path):
    """(metadata dict, {column: numpy array}) of a numeric comanip CSV."""
    meta, header, rows = read_text(path)
    data = np.array([[float(x) for x in r] for r in rows]) if rows else np.zeros((0, len(header)))
    return meta, {c: data[:, i] for i, c in enumerate(header)}


def study_dir():
    if len(sys.argv) != 2:
        sys.exit(f"usage: {sys.argv[0]} STUDY_OUTPUT_DIR")
    return sys.argv[1]


def figure(nrows=1, ncols=1, **kw):
    plt.rcParams.update({"font.size": 10, "axes.grid": True, "grid.alpha": 0.3})
    return plt.subplots(nrows, ncols, figsize=(8, 5), dpi=100, **kw)


def save(fig, directory, name):
    fig.tight_layout()
    out = os.path.join(directory, name + ".png")
    fig.savefig(out, dpi=100)
    print(f"wrote {out}", file=sys.stderr)
