"""Fig. 4: interaction force f over v_o^d for each k_p (closed form; full-model solve as markers)."""
import os

import numpy as np

from plotting import figure, read, save, study_dir

d = study_dir()
meta, t = read(os.path.join(d, "force.csv"))
fig, ax = figure()
for i, kp in enumerate(np.unique(t["k_p"])):
    m = t["k_p"] == kp
    line, = ax.plot(t["v_o"][m], t["f_closed"][m], label=f"$k_{{p,i}}$ = {kp:g} m/(N s)")
    ax.plot(t["v_o"][m][::4], t["f_full"][m][::4], "o", ms=4, mfc="none", color=line.get_color())
ax.plot([], [], "ko", ms=4, mfc="none", label="full model, numerical constraint solve")
ax.axhline(0, color="k", lw=0.6)
ax.set_xlabel(r"desired translational velocity $v_o^d$ [m/s]")
ax.set_ylabel(r"interaction force $f$ [N]  (f > 0: compression)")
ax.set_title(r"Fig. 4: $\varepsilon_1$ = %s°, $\varepsilon_2$ = %s°, $f^d$ = 0, $\dot\varphi_o^d$ = 0"
             % (meta["eps1_deg"], meta["eps2_deg"]))
ax.annotate("squeezes the object", xy=(0.03, 2.0), fontsize=9)
ax.annotate("pulls the object", xy=(-0.048, -2.8), fontsize=9)
ax.legend(loc="upper left")
save(fig, d, "fig4")
