"""Issue 18: estimates of N = 2, 3, 4 arms under one excitation, from the study's CSVs."""
import os

import numpy as np

from plotting import DEG, figure, read, save, study_dir

d = study_dir()
fig, axes = figure(3, 1, sharex=True)
for run, lab in [("n2", "N = 2 (bar)"), ("n3", "N = 3 (triangle)"), ("n4", "N = 4 (square)")]:
    meta, t = read(os.path.join(d, run + ".csv"))
    arms = sum(1 for k in t if k.startswith("eps") and k[3:].isdigit())
    eps = np.max([np.abs(t[f"eps{i}"]) for i in range(1, arms + 1)], axis=0) * DEG
    dhat = np.max([np.abs(t[f"d_hat{i}_err"]) for i in range(1, arms + 1)], axis=0)
    df = np.max([np.hypot(t[f"df{i}"], t[f"dft{i}"]) for i in range(1, arms + 1)], axis=0)
    axes[0].semilogy(t["t"], dhat, label=lab)
    axes[1].semilogy(t["t"], eps, label=lab)
    axes[2].plot(t["t"], df, label=lab)
    scale = float(meta["narm.d"])
axes[0].axhline(0.02 * scale, color="k", lw=0.8, ls=":", label="2 % of d")
axes[0].set_ylabel(r"max$_i$ |$\hat d_i - d$| [m]")
axes[1].axhline(1.0, color="k", lw=0.8, ls=":", label="1°")
axes[1].set_ylabel(r"max$_i$ |$\varepsilon_i$| [deg]")
axes[2].set_ylabel(r"max$_i$ |$\Delta f_i$| [N]")
axes[2].set_xlabel("time t [s]")
axes[0].set_title(r"N arms, $\dot\varphi_o^d$ = 0.06 sin(2πt/20) 1/s, $\hat d(0)$ = 0.7 m, d = 0.485 m, arms know $\varepsilon_i$")
axes[0].legend(fontsize=8, loc="upper right")
save(fig, d, "narm")
