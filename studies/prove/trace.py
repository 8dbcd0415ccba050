#!/usr/bin/env python3
"""The enclosures of a validated integration along the way, from `comanip prove --trace`.

Usage: trace.py OUT.png SIM.csv LABEL=TRACE.csv [LABEL=TRACE.csv ...]

SIM.csv is a floating-point run of the same start (`comanip simulate`, its d_hat and
eps1 columns); each TRACE.csv holds the root box's enclosure at every validated step end
(t0, t1, the intervals of eps1, eps2, delta_hat, and width_max, the widest component).
Top: d_hat = 1 / delta_hat, the enclosure's band [1 / delta_hat_hi, 1 / delta_hat_lo] at
every step end (a vertical bar each) over the simulated d_hat(t). Middle: the same for eps1 in degrees. Bottom:
width_max against t (log scale): how wide the proven set is along the way. Prints, per
trace, the number of steps, the last step end and the widest enclosure.
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def main(argv):
    if len(argv) < 4:
        sys.exit(__doc__)
    out, sim_path, traces = argv[1], argv[2], argv[3:]
    sim = rows(sim_path)
    fig, (ax_d, ax_e, ax_w) = plt.subplots(3, 1, figsize=(7.5, 8), sharex=True)
    ts = [float(r["t"]) for r in sim]
    ax_d.plot(ts, [float(r["d_hat"]) for r in sim], color="black", lw=0.8, label="simulated (CVODE)")
    ax_e.plot(ts, [math.degrees(float(r["eps1"])) for r in sim], color="black", lw=0.8, label="simulated (CVODE)")
    for k, item in enumerate(traces):
        label, path = item.split("=", 1)
        tr = rows(path)
        t1 = [float(r["t1"]) for r in tr]
        d_lo = [1 / float(r["delta_hat_hi"]) for r in tr]
        d_hi = [1 / float(r["delta_hat_lo"]) for r in tr]
        e_lo = [math.degrees(float(r["eps1_lo"])) for r in tr]
        e_hi = [math.degrees(float(r["eps1_hi"])) for r in tr]
        w = [float(r["width_max"]) for r in tr]
        color = f"C{k}"
        # the enclosures hold at the step ends (a vertical bar each; a marker where it is too narrow to see)
        ax_d.vlines(t1, d_lo, d_hi, color=color, lw=2.5, alpha=0.6, label=f"{label}: proven enclosure at step ends")
        ax_d.plot(t1, d_lo, ".", color=color, ms=2)
        ax_e.vlines(t1, e_lo, e_hi, color=color, lw=2.5, alpha=0.6, label=f"{label}: proven enclosure at step ends")
        ax_e.plot(t1, e_lo, ".", color=color, ms=2)
        ax_w.semilogy(t1, w, color=color, drawstyle="steps-post", label=label)
        print(f"{label}: {len(tr)} steps, last step end t = {t1[-1]:.6g} s, widest enclosure {max(w):.3g}, "
              f"last {w[-1]:.3g}")
    ax_d.set_ylabel("d̂ [m]")
    ax_d.legend(fontsize=8, loc="lower right")
    ax_e.set_ylabel("ε1 [deg]")
    ax_e.legend(fontsize=8, loc="upper right")
    ax_w.set_ylabel("widest enclosure component\n[rad or 1/m]")
    ax_w.set_xlabel("t [s]")
    ax_w.legend(fontsize=8)
    ax_d.set_title("Validated integration of the Fig. 9 start into {V_w < c_lo}")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(sys.argv)
