"""Gain tuning: the search's best-so-far J and the k_eps sweep, from the reproduce CSVs only."""
import math
import os

from plotting import figure, read, study_dir

out = study_dir()
_, s = read(os.path.join(out, "nominal.csv"))
_, k = read(os.path.join(out, "keps.csv"))
fig, (a1, a2) = figure(1, 2)
best, ys = math.inf, []
for j, f in zip(s["objective"], s["feasible"]):
    if f == 1:
        best = min(best, j)
    ys.append(best)
a1.plot(range(1, len(ys) + 1), ys)
a1.set_yscale("log")
a1.set_xlabel("evaluation")
a1.set_ylabel("best feasible J so far [s]")
a1.set_title("BOBYQA from k_eps = 0.5, k_delta = 33")
t2 = [v if math.isfinite(v) else float("nan") for v in k["t2"]]
a2.plot(k["k_eps1"], t2, "o-", label="T_2 [s]")
a2.plot(k["k_eps1"], 1e3 * k["rms_eps"], "s--", label="rms eps [mrad]")
a2.set_xscale("log")
a2.set_yscale("log")
a2.set_xlabel("k_eps = k_eps1 = k_eps2 [1/s] (k_delta = 33)")
a2.legend()
a2.set_title("large k_eps: small eps, slow d_hat")
fig.tight_layout()
fig.savefig(os.path.join(out, "tune.png"))
