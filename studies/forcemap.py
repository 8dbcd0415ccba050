"""Plots of `comanip forcemap` output, drawn from its CSVs only (no physics here).

usage: /usr/bin/python3 studies/forcemap.py MAP.csv
reads MAP.csv, MAP_zeroset.csv, MAP_gainsplit.csv; writes MAP_maps.png (f, df1, df2
heat maps with the zero-set polylines, one row per (k_p1, k_p2)) and MAP_gainsplit.png.
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plotting import read_text as read  # noqa: E402

DEG = 180.0 / np.pi
CURVE_STYLE = {"force_deviation": ("k", "-", "e_f = f + f^d = 0"),
               "df1": ("tab:blue", "--", "df1 = 0"),
               "df2": ("tab:red", ":", "df2 = 0")}


def numeric(header, rows, skip=()):
    cols = {}
    for i, c in enumerate(header):
        if c in skip:
            cols[c] = np.array([r[i] for r in rows])
        else:
            cols[c] = np.array([float(r[i]) for r in rows]) if rows else np.zeros(0)
    return cols


def grid(cols, mask, name):
    e1 = np.unique(cols["eps1"][mask])
    e2 = np.unique(cols["eps2"][mask])
    z = cols[name][mask].reshape(len(e1), len(e2))  # long format, eps2 fastest
    return e1 * DEG, e2 * DEG, z


def main():
    if len(sys.argv) != 2:
        sys.exit(f"usage: {sys.argv[0]} MAP.csv")
    path = sys.argv[1]
    stem = os.path.splitext(path)[0]
    meta, header, rows = read(path)
    m = numeric(header, rows)
    zs_path, gs_path = stem + "_zeroset.csv", stem + "_gainsplit.csv"
    zs = numeric(*read(zs_path)[1:], skip=("curve",)) if os.path.exists(zs_path) else None
    title = (f"v_o^d = {meta.get('forcemap.v_o')} m/s, v_omega_hat = {float(meta.get('forcemap.v_omega_hat', 0)):.4g} m/s, "
             f"f^d = {meta.get('forcemap.f_d')} N  (f > 0: compression)")

    pairs = sorted(set(zip(m["k_p1"], m["k_p2"])))
    fig, axes = plt.subplots(len(pairs), 3, figsize=(15, 4.3 * len(pairs)), squeeze=False, constrained_layout=True)
    for row, (k1, k2) in enumerate(pairs):
        mask = (m["k_p1"] == k1) & (m["k_p2"] == k2)
        for col, name in enumerate(["f", "df1", "df2"]):
            ax = axes[row][col]
            e1, e2, z = grid(m, mask, name)
            lim = np.nanmax(np.abs(z)) or 1.0
            im = ax.pcolormesh(e1, e2, z.T, cmap="RdBu_r", vmin=-lim, vmax=lim, shading="auto")
            fig.colorbar(im, ax=ax, label=f"{name} [N]")
            if zs is not None:
                sel = (zs["k_p1"] == k1) & (zs["k_p2"] == k2)
                for curve, (color, ls, label) in CURVE_STYLE.items():
                    cs = sel & (zs["curve"] == curve)
                    first = True
                    for pl in np.unique(zs["polyline"][cs]):
                        p = cs & (zs["polyline"] == pl)
                        ax.plot(zs["eps1"][p] * DEG, zs["eps2"][p] * DEG, color=color, ls=ls, lw=1.3,
                                label=label if first else None)
                        first = False
            ax.set_xlabel("eps1 [deg]")
            ax.set_ylabel("eps2 [deg]")
            ax.set_title(f"{name}, k_p1 = {k1:g}, k_p2 = {k2:g}")
            if row == 0 and col == 0:
                ax.legend(loc="lower right", fontsize=8)
    fig.suptitle(title)
    fig.savefig(stem + "_maps.png", dpi=110)
    plt.close(fig)

    if os.path.exists(gs_path):
        gmeta, gh, grows = read(gs_path)
        g = numeric(gh, grows)
        e1 = np.unique(g["eps1"]) * DEG
        e2 = np.unique(g["eps2"]) * DEG
        share = g["share1"].reshape(len(e1), len(e2))
        dev = np.abs(g["deviation"]).reshape(len(e1), len(e2))
        deq = np.abs(g["deviation_equal"]).reshape(len(e1), len(e2))
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
        im = axes[0].pcolormesh(e1, e2, share.T, cmap="viridis", vmin=0, vmax=1, shading="auto")
        fig.colorbar(im, ax=axes[0], label="k_p1 / K at the optimum")
        axes[0].plot(e1, e1, "w--", lw=0.8)
        axes[0].plot(e1, -e1, "w--", lw=0.8)
        axes[0].set_title(f"optimal split, K = {gmeta.get('gainsplit.k_total')} m/(N s)")
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(deq > 0, dev / deq, np.nan)
        im = axes[1].pcolormesh(e1, e2, ratio.T, cmap="magma", vmin=0, vmax=1, shading="auto")
        fig.colorbar(im, ax=axes[1], label="|e_f| optimal / |e_f| equal split")
        axes[1].set_title("force deviation saved by the split")
        for ax in axes:
            ax.set_xlabel("eps1 [deg]")
            ax.set_ylabel("eps2 [deg]")
        fig.suptitle(title)
        fig.savefig(stem + "_gainsplit.png", dpi=110)
        plt.close(fig)
    print(f"forcemap.py: wrote {stem}_maps.png" + (f", {stem}_gainsplit.png" if os.path.exists(gs_path) else ""))


if __name__ == "__main__":
    main()
