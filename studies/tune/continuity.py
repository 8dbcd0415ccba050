"""T_2 against k_eps with its jumps marked, from the CSVs of studies/tune/robust.sh only.
usage: /usr/bin/python3 studies/tune/continuity.py OUT_DIR [FIGURE_DIR]
reads OUT_DIR/continuity-wide.csv, OUT_DIR/continuity.csv (k_eps1 = k_eps2 sweeps at k_delta = 1000,
continuous objective) and, if present, OUT_DIR/continuity-emu.csv (the same zoom, emulation objective);
writes FIGURE_DIR/tune-continuity.png (default OUT_DIR) and prints the jumps as a markdown table.

A jump is where the number of band excursions (the `excursions` column: maximal runs of output
samples with |d_hat - d| > 2 % d) changes between neighbouring grid points: the last exit from the
band has moved to another excursion. Nothing here recomputes the physics."""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from plotting import read_text  # noqa: E402

out = sys.argv[1]
figdir = sys.argv[2] if len(sys.argv) > 2 else out


def load(tag):
    path = os.path.join(out, tag + ".csv")
    if not os.path.exists(path):
        return None
    meta, header, rows = read_text(path)
    cols = {c: [] for c in ("k_eps1", "t2", "soft", "objective", "excursions")}
    for r in rows:
        for c in cols:
            cols[c].append(float(r[header.index(c)]))
    return cols


def jumps(d):
    """(k_eps before, k_eps after, T_2 before, T_2 after, excursions before, after, T_soft before, after)."""
    j = []
    for i in range(1, len(d["k_eps1"])):
        if d["excursions"][i] != d["excursions"][i - 1]:
            j.append(tuple(d[c][k] for c in ("k_eps1", "t2", "excursions", "soft") for k in (i - 1, i)))
    return j


wide, zoom, emu = load("continuity-wide"), load("continuity"), load("continuity-emu")
plt.rcParams.update({"font.size": 10, "axes.grid": True, "grid.alpha": 0.3})
fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), dpi=100)
for ax, d, title in ((axes[0], wide, "k_eps = 0.5 .. 5 1/s"), (axes[1], zoom, "zoom: 1.2 .. 2.2 1/s")):
    ax.plot(d["k_eps1"], d["t2"], "-", color="C0", lw=1.4, drawstyle="steps-mid", label="T_2 (continuous, (39))")
    ax.plot(d["k_eps1"], d["soft"], "-", color="C1", lw=1.0, label="T_soft (what the search minimises)")
    for (k0, k1, t0, t1, e0, e1, s0, s1) in jumps(d):
        ax.axvline(0.5 * (k0 + k1), color="C3", ls="--", lw=0.8)
        ax.annotate(f"{int(e0)}->{int(e1)} excursions", (0.5 * (k0 + k1), max(t0, t1)), textcoords="offset points",
                    xytext=(4, 6), fontsize=8, color="C3")
    ax.set_xscale("log")
    ticks = [0.5, 0.7, 1, 1.5, 2, 3, 5] if d is wide else [1.2, 1.4, 1.6, 1.8, 2.0, 2.2]
    ax.xaxis.set_major_locator(matplotlib.ticker.FixedLocator(ticks))
    ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("k_eps1 = k_eps2 [1/s]  (k_delta = 1000)")
    ax.set_ylabel("time [s]")
    ax.set_title(title)
for ax in axes:
    for k, name, c in ((1.638, "nominal optimum", "k"), (1.712, "margin optimum at k_delta = 1000", "C2")):
        ax.axvspan(0.9 * k, 1.1 * k, color=c, alpha=0.07)
        ax.axvline(k, color=c, lw=0.8)
    ax.text(1.638, ax.get_ylim()[1] * 0.98, " nominal", fontsize=8, va="top")
top = 7.0
if emu:
    inside = [(k, t) for k, t in zip(emu["k_eps1"], emu["t2"]) if t < top]
    above = [k for k, t in zip(emu["k_eps1"], emu["t2"]) if not t < top]
    axes[1].plot([k for k, _ in inside], [t for _, t in inside], ".", color="C4", ms=3,
                 label="T_2 emulation (worst of 4 seeds)")
    axes[1].plot(above, [top - 0.08] * len(above), "^", color="C4", ms=3, label=f"emulation T_2 above {top:g} s")
    n_above = len(above)
    print(f"emulation at k_delta = 1000: {n_above} of {len(emu['t2'])} points above {top:g} s, "
          f"max T_2 {max(emu['t2']):.2f} s, T_2 < {top:g} s for k_eps >= {min(k for k, _ in inside) if inside else float('nan'):.4f}",
          file=sys.stderr)
axes[1].set_ylim(3, top)
axes[1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(0.0, 0.94))
fig.suptitle("T_2 jumps where the last band exit moves to another excursion (shaded: +-10 % of each optimum)")
fig.tight_layout()
os.makedirs(figdir, exist_ok=True)
path = os.path.join(figdir, "tune-continuity.png")
fig.savefig(path, dpi=100)
print(f"wrote {path}", file=sys.stderr)

print("| k_eps below -> above [1/s] | T_2 [s] | T_soft [s] | excursions |")
print("|---|---|---|---|")
for d in (wide,):
    for (k0, k1, t0, t1, e0, e1, s0, s1) in jumps(d):
        print(f"| {k0:.4f} -> {k1:.4f} | {t0:.2f} -> {t1:.2f} | {s0:.3f} -> {s1:.3f} | {int(e0)} -> {int(e1)} |")
