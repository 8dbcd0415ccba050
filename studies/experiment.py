"""Experiment emulation: d_hat(t) for the Fig. 8 and Fig. 9 runs, continuous model against each
hardware effect alone and all together (sensitivity runs are in the CSVs and the report only)."""
import os

import numpy as np

from plotting import figure, read, save, study_dir


def label_line(ax, text, y):
    """Writes text just above or below the horizontal line at y, at the first of
    the axes' right end, left end and middle whose text box covers no plotted
    point and no legend (display coordinates, after the final layout)."""
    fig = ax.figure
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    pts = np.concatenate([ax.transData.transform(np.column_stack([ln.get_xdata(), ln.get_ydata()]))
                          for ln in ax.get_lines() if len(ln.get_xdata()) > 2])
    legend = ax.get_legend()
    x0, x1 = ax.get_xlim()
    for x, ha, dx in [(x1, "right", -4), (x0, "left", 4), ((x0 + x1) / 2, "center", 0)]:
        for dy, va in [(2, "bottom"), (-2, "top")]:
            t = ax.annotate(text, (x, y), xytext=(dx, dy), textcoords="offset points", ha=ha, va=va, fontsize=8)
            box = t.get_window_extent(renderer).padded(2)
            hit = np.any((pts[:, 0] >= box.x0) & (pts[:, 0] <= box.x1) & (pts[:, 1] >= box.y0) & (pts[:, 1] <= box.y1))
            if legend is not None and box.overlaps(legend.get_window_extent(renderer)):
                hit = True
            if not hit:
                return t
            t.remove()
    raise RuntimeError(f"no free place for the label '{text}'")


d = study_dir()
fig, axes = figure(1, 2, sharey=True)
runs = [("continuous", "continuous full model", "k", "-", 2.0),
        ("ideal", "1 kHz, no effect", "C7", "--", 1.2),
        ("lowpass", "125 Hz low-pass", "C0", "-", 1.0),
        ("noise", "0.05 N noise", "C1", "-", 1.0),
        ("delay", "8 ms delay", "C2", "-", 1.0),
        ("backlash", "0.5 mm play", "C3", "-", 1.0),
        ("calibration", "35 mm grasp offset", "C4", "-", 1.0),
        ("all", "all effects", "C5", "-", 2.0)]
for ax, name, d0 in [(axes[0], "fig8", 0.7), (axes[1], "fig9", 0.2)]:
    true_d = None
    for run, label, color, style, lw in runs:
        meta, t = read(os.path.join(d, f"{name}_{run}.csv"))
        true_d = float(meta["plant.d"])
        ax.plot(t["t"], t["d_hat"], style, color=color, lw=lw, label=label)
    ax.axhline(true_d, color="k", lw=0.6, ls=":")
    ax.axhline(0.45, color="C4", lw=0.6, ls=":")
    ax.set_title(rf"Fig. {name[-1]} run: $\hat d(0)$ = {d0} m", fontsize=10)
    ax.set_xlabel("time t [s]")
axes[0].set_ylabel(r"estimated end effector distance $\hat d$ [m]")
axes[1].legend(loc="lower right", fontsize=8)
fig.suptitle(r"Experiment emulation: $T_s$ = 1 ms, $\dot\varphi_o^d$ = 0.06 sin(2πt/20) 1/s, $k_\delta$ = 33, $f^d$ = -5 N",
             fontsize=10)
fig.tight_layout()  # the layout save() draws, so that the labels are placed in it
for ax in axes:
    label_line(ax, f"d = {true_d} m", true_d)
    label_line(ax, "0.45 m (paper's Fig. 9)", 0.45)
save(fig, d, "experiment")
