"""tune() gives `comanip tune`'s best gains; forcemap() gives `comanip forcemap`'s
map to the CSV's printed digits."""
import numpy as np

import comanip
from conftest import read_csv, run_cli


def test_tune_best_gains_equal_the_cli(workdir):
    rc, _, err = run_cli(["tune", "--no-certified", "--set", "integrator.horizon=60", "--max-evals", "12",
                          "--no-validate", "--quiet", "--out", "T.csv"], workdir)
    assert rc == 0, err
    _, header, rows = read_csv(workdir / "T-best.csv")
    best = next(r for r in rows if r[0] == "best" and r[1] == "search")
    out = comanip.tune(certified=False, set={"integrator.horizon": 60}, max_evals=12, validate=False)
    g = out["best"]["gains"]
    assert [f"{g[k]:.10g}" for k in ("k_eps1", "k_eps2", "k_delta", "k_p", "excitation")] == best[2:7]
    assert f"{out['best']['measures']['t2']:.10g}" == best[header.index("t2")]
    _, eh, erows = read_csv(workdir / "T.csv")
    ev = out["evaluations"]
    assert len(ev["index"]) == len(erows) == 12
    assert [f"{v:.10g}" for v in ev["objective"]] == [r[eh.index("objective")] for r in erows]


def test_forcemap_equals_the_cli(workdir):
    args = ["forcemap", "--eps1-deg", "-20:20:9", "--eps2-deg", "-10:10:5", "--kp1", "0.001,0.002", "--out", "F.csv"]
    rc, _, err = run_cli(args, workdir)
    assert rc == 0, err
    _, header, rows = read_csv(workdir / "F.csv")
    out = comanip.forcemap(eps1_deg=(-20, 20, 9), eps2_deg="-10:10:5", k_p1=[0.001, 0.002])
    assert out["f"].shape == (2, 1, 9, 5) and out["f"].flags.c_contiguous
    for name in ("f", "df1", "df2"):
        assert [f"{v:.12g}" for v in out[name].ravel()] == [r[header.index(name)] for r in rows], name
    _, zh, zrows = read_csv(workdir / "F_zeroset.csv")
    pts = np.concatenate([z["points"] for z in out["zeroset"]]) if out["zeroset"] else np.zeros((0, 2))
    assert [f"{v:.15g}" for v in pts[:, 0]] == [r[zh.index("eps1")] for r in zrows]
    _, gh, grows = read_csv(workdir / "F_gainsplit.csv")
    assert [f"{v:.12g}" for v in out["gainsplit"]["k_p1"].ravel()] == [r[gh.index("k_p1")] for r in grows]
    assert all(c["holds"] for c in out["special_cases"])


def test_forcemap_no_zeroset_writes_no_zeroset_file(workdir):
    rc, _, err = run_cli(["forcemap", "--eps1-deg", "-20:20:5", "--eps2-deg", "-20:20:5", "--no-zeroset",
                          "--out", "F.csv"], workdir)
    assert rc == 0, err
    assert sorted(p.name for p in workdir.iterdir()) == ["F.csv", "F_gainsplit.csv"]
    assert comanip.forcemap(eps1_deg="-20:20:5", eps2_deg="-20:20:5", zeroset=False)["zeroset"] == []


def test_simulate_list_prints_degrees_as_given(workdir):
    rc, out, _ = run_cli(["simulate", "--list"], workdir)
    assert rc == 0
    assert "    initial.eps1_deg = 30 deg\n" in out
    assert "    initial.eps2_deg = -15 deg\n" in out
    assert "999999" not in out
