"""Fig. 7: eps1, eps2 over time; reduced model lines, full model dashed."""
import os

from plotting import DEG, figure, read, save, study_dir

d = study_dir()
fig, ax = figure()
for name, style, lab in [("reduced", "-", "reduced model"), ("full", "--", "full model")]:
    _, t = read(os.path.join(d, name + ".csv"))
    ax.plot(t["t"], t["eps1"] * DEG, style, color="C0", label=rf"$\varepsilon_1$, {lab}")
    ax.plot(t["t"], t["eps2"] * DEG, style, color="C1", label=rf"$\varepsilon_2$, {lab}")
ax.axvline(1.0, color="k", lw=0.6, ls=":")
ax.annotate("adaptive law on", (1.0, 25), textcoords="offset points", xytext=(5, 0), fontsize=9)
ax.set_xlabel("time t [s]")
ax.set_ylabel(r"angular error $\varepsilon_i$ [deg]")
ax.set_title(r"Fig. 7: $\varepsilon(0)$ = (30, -15) deg, $\dot x_o^d$ = 0, $f^d$ = -5 N, "
             r"$k_p$ = 0.001 m/(N s), $k_\varepsilon$ = 0.5 1/s")
ax.legend()
save(fig, d, "fig7")
