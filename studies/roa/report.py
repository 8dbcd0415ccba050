"""Tables and PNG slices for the region-of-attraction study, from the CSVs only.
usage: /usr/bin/python3 studies/roa/report.py OUT_DIR  (writes OUT_DIR/roa.md, OUT_DIR/roa-slices.png)"""
import glob
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from plotting import read_text  # noqa: E402

out = sys.argv[1]


def load(path):
    meta, _, rows = read_text(path)
    return meta, rows


def stats(rows):
    ok = [r[4] in ("converged", "certified") for r in rows]
    fail = [r[4] in ("singular", "domain_exit", "failure") for r in rows]
    in43 = [r[9] == "1" for r in rows]
    cert = [r[10] == "1" for r in rows]
    n, conv = len(rows), sum(ok)
    return {
        "n": n,
        "conv": 100 * conv / n,
        "in43": 100 * sum(in43) / n,
        "cover": 100 * sum(a and b for a, b in zip(in43, ok)) / max(conv, 1),
        "cex": sum(a and b for a, b in zip(in43, fail)),
        "und43": sum(a and r[4] == "undecided" for a, r in zip(in43, rows)),
        "cert": 100 * sum(cert) / n,
        "cert_roa": 100 * sum(a and b for a, b in zip(cert, ok)) / max(conv, 1),
    }


lines = ["# Region of attraction: measured tables", "",
         "Sobol' samples over eps_i(0) in [-85, 85] deg and d_hat(0) in [0.2 d, 5 d], horizon 200 s, fig8 excitation "
         "(phi_dot^d = 0.06 sin(2 pi t / 20) 1/s), f^d = -5 N, k_p = 0.001, k_eps = 0.5. ROA = converged or certified. "
         "Counterexample = inside (43) and then singular, domain exit or solver failure. "
         "Regenerate: `studies/roa/run.sh`.", "",
         "| d [m] | k_delta | sensing | converged | in (43) | (43) covers of ROA | counterexamples | undecided in (43) | c* | certified (of samples / of ROA) |",
         "|---|---|---|---|---|---|---|---|---|---|"]
for d in ["0.2", "0.485", "1.0", "2.0"]:
    for kd in ["1", "33"]:
        for ideal in ["", "-ideal"]:
            p = os.path.join(out, f"d{d}-k{kd}{ideal}.csv")
            if not os.path.exists(p):
                continue
            meta, rows = load(p)
            s = stats(rows)
            lines.append(f"| {d} | {kd} | {'ideal' if ideal else '(44)'} | {s['conv']:.1f} % | {s['in43']:.1f} % | "
                         f"{s['cover']:.1f} % | {s['cex']} | {s['und43']} | {float(meta['certified.level']):.4g} | "
                         f"{s['cert']:.2f} % / {s['cert_roa']:.2f} % |")
lines += ["", "## Sensitivity at d = 0.485 m, k_delta = 33 (sensing (44))", "",
          "| change | converged | singular | undecided | c* |", "|---|---|---|---|---|"]
ref = os.path.join(out, "d0.485-k33.csv")
cases = [("paper's parameters", ref)] + [
    (label, os.path.join(out, tag + ".csv"))
    for label, tag in [("phi_dot amplitude 0.03", "amp0.03"), ("phi_dot amplitude 0.12", "amp0.12"),
                       ("omega = 2 pi / 40", "omega0.157079632679"), ("omega = 2 pi / 10", "omega0.628318530718"),
                       ("k_eps = 0.25", "keps0.25"), ("k_eps = 2", "keps2.0"),
                       ("k_p = 0.0005", "kp0.0005"), ("k_p = 0.002", "kp0.002"),
                       ("f^d = -2 N", "fd-2"), ("f^d = -10 N", "fd-10")]]
for label, p in cases:
    if not os.path.exists(p):
        continue
    meta, rows = load(p)
    n = len(rows)
    frac = lambda fate: 100 * sum(r[4] == fate for r in rows) / n  # noqa: E731
    lines.append(f"| {label} | {100 * sum(r[4] in ('converged', 'certified') for r in rows) / n:.1f} % | "
                 f"{frac('singular'):.1f} % | {frac('undecided'):.1f} % | {float(meta['certified.level']):.4g} |")

colors = {"converged": "#2ca02c", "certified": "#98df8a", "singular": "#d62728", "domain_exit": "#ff7f0e",
          "failure": "#7f7f7f", "undecided": "#1f77b4"}
slices = sorted(glob.glob(os.path.join(out, "slice-eps2-*.csv")))
if slices:
    fig, axes = plt.subplots(1, len(slices), figsize=(5 * len(slices), 4.2), squeeze=False)
    for ax, p in zip(axes[0], slices):
        meta, rows = load(p)
        e1 = np.array([float(r[1]) for r in rows])
        dh = np.array([float(r[3]) for r in rows])
        fate = [r[4] for r in rows]
        for name, c in colors.items():
            m = np.array([f == name for f in fate])
            if m.any():
                ax.scatter(e1[m], dh[m], s=4, c=c, label=name, marker="s", linewidths=0)
        d = float(meta["plant.d"])
        delta = 1 / d
        t = np.linspace(-np.pi / 2, np.pi / 2, 400)
        e2 = np.radians(float(meta["roa.eps2_deg"].split(":")[0]))
        r2 = (np.pi / 2) ** 2 - t ** 2 - e2 ** 2
        ok = r2 > 0
        for sgn in (+1, -1):
            dd = delta + sgn * np.sqrt(np.where(ok, r2, np.nan))
            ax.plot(np.degrees(t), np.where(dd > 0, 1 / dd, np.nan), "k--", lw=1, label="(43)" if sgn > 0 else None)
        ax.axhline(d, color="k", lw=0.6)
        ax.set_ylim(dh.min(), dh.max())
        ax.set_xlabel(r"$\varepsilon_1(0)$ [deg]")
        ax.set_ylabel(r"$\hat d(0)$ [m]")
        ax.set_title(rf"fate, $\varepsilon_2(0)$ = {np.degrees(e2):.0f} deg, d = {d} m, $k_\delta$ = {meta['adapt.k_delta']}")
    axes[0][0].legend(loc="upper right", fontsize=7, markerscale=3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "roa-slices.png"), dpi=100)
    lines += ["", "![fate slices](roa-slices.png)"]
with open(os.path.join(out, "roa.md"), "w") as f:
    f.write("\n".join(lines) + "\n")
print("\n".join(lines))
