"""Shared by fig8.py and fig9.py: d_hat(t), reduced and full model, the true d and its 2 % band."""
import os

from plotting import figure, read, save


def plot(d, name, d_hat0):
    fig, ax = figure()
    true_d = None
    for run, style, lab in [("reduced", "-", "simulation, reduced model"), ("full", "--", "simulation, full model")]:
        meta, t = read(os.path.join(d, run + ".csv"))
        true_d = float(meta["plant.d"])
        ax.plot(t["t"], t["d_hat"], style, label=lab)
    ax.axhline(true_d, color="k", lw=0.8, label=f"true d = {true_d:g} m")
    ax.axhspan(0.98 * true_d, 1.02 * true_d, color="k", alpha=0.08, label="±2 % of d")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(r"estimated end effector distance $\hat d$ [m]")
    ax.set_title(rf"Fig. {name[-1]}: $\hat d(0)$ = {d_hat0} m, $\dot\varphi_o^d$ = 0.06 sin(2πt/20) 1/s, "
                 r"$k_\delta$ = 33, $f^d$ = -5 N")
    ax.legend()
    save(fig, d, name)
