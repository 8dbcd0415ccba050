"""Fig. 5: f(t) under pure rotation for each d_hat; a run that reaches the singular set ends at the stop."""
import os

from plotting import figure, read, save, study_dir

d = study_dir()
fig, ax = figure()
for name in ["d040", "d045", "d050", "d055", "d060"]:
    meta, t = read(os.path.join(d, name + ".csv"))
    line, = ax.plot(t["t"], t["f"], label=r"$\hat d$ = %s m" % meta["initial.d_hat"])
    if meta["status"] != "completed":
        ax.plot(t["t"][-1:], [max(t["f"][-1], -10.0)], "x", ms=8, color=line.get_color())
        ax.annotate(f"singular set at {t['t'][-1]:.1f} s", (t["t"][-1], max(t["f"][-1], -10.0)),
                    textcoords="offset points", xytext=(-100, 5), fontsize=8, color=line.get_color())
ax.set_ylim(-10, 5)
ax.set_xlabel("time t [s]")
ax.set_ylabel(r"interaction force $f$ [N]  (f > 0: compression)")
ax.set_title(r"Fig. 5: $\dot\varphi_o^d$ = 0.1 1/s, $d$ = 0.5 m, $\varepsilon(0)$ = 0, $f^d$ = 0, "
             r"$k_p$ = 0.005 m/(N s), adaptive law off")
ax.legend(loc="lower left")
save(fig, d, "fig5")
