"""Experiment emulation: d_hat(t) for the Fig. 8 and Fig. 9 runs, continuous model against each
hardware effect alone and all together (sensitivity runs are in the CSVs and the report only)."""
import os

from plotting import figure, read, save, study_dir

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
    ax.annotate("d = 0.485 m", (300, true_d), xytext=(-60, 3), textcoords="offset points", fontsize=8)
    ax.annotate("0.45 m (paper's Fig. 9)", (300, 0.45), xytext=(-110, -11), textcoords="offset points", fontsize=8)
    ax.set_title(rf"Fig. {name[-1]} run: $\hat d(0)$ = {d0} m", fontsize=10)
    ax.set_xlabel("time t [s]")
axes[0].set_ylabel(r"estimated end effector distance $\hat d$ [m]")
axes[1].legend(loc="lower right", fontsize=8)
fig.suptitle(r"Experiment emulation: $T_s$ = 1 ms, $\dot\varphi_o^d$ = 0.06 sin(2πt/20) 1/s, $k_\delta$ = 33, $f^d$ = -5 N",
             fontsize=10)
save(fig, d, "experiment")
