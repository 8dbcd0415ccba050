"""Every bad input of the CLI tests (tests/cli/*_test.cpp) that has a Python
spelling raises ValueError with the CLI's one-line message, and nothing is
returned. The CLI prints `comanip SUB: error: MESSAGE`."""
import pytest

import comanip
from conftest import run_cli

SIM = ["simulate", "--out", "X.csv"]
ROA = ["roa", "--sampler", "grid", "--grid", "2,2,2", "--out", "R.csv"]
TUNE = ["tune", "--no-certified", "--set", "integrator.horizon=60", "--out", "T.csv"]

CASES = [
    # tests/cli/simulate_test.cpp BadCommandLine, BadConfigValues, BadConfigFiles
    (SIM + ["--scenario", "fig6"], lambda: comanip.simulate(scenario="fig6")),
    (SIM + ["--model", "rigid"], lambda: comanip.simulate(model="rigid")),
    (SIM + ["--integrator", "euler"], lambda: comanip.simulate(integrator="euler")),
    (SIM + ["--set", "plant.dd=1"], lambda: comanip.simulate(set={"plant.dd": 1})),
    (SIM + ["--set", "plant.d=nan"], lambda: comanip.simulate(set={"plant.d": float("nan")})),
    (SIM + ["--set", "plant.d=abc"], lambda: comanip.simulate(set={"plant.d": "abc"})),
    (SIM + ["--set", "plant.d=0"], lambda: comanip.simulate(set={"plant.d": 0})),
    (SIM + ["--set", "initial.d_hat=-1"], lambda: comanip.simulate(set={"initial.d_hat": -1})),
    (SIM + ["--set", "force.k_p1=0"], lambda: comanip.simulate(set={"force.k_p1": 0})),
    (SIM + ["--set", "adapt.k_delta=-1"], lambda: comanip.simulate(set={"adapt.k_delta": -1})),
    (SIM + ["--set", "integrator.rtol=0"], lambda: comanip.simulate(set={"integrator.rtol": 0})),
    (SIM + ["--set", "integrator.horizon=0"], lambda: comanip.simulate(set={"integrator.horizon": 0})),
    (SIM + ["--set", "integrator.dt_out=0"], lambda: comanip.simulate(set={"integrator.dt_out": 0})),
    (SIM + ["--config", "unknown.toml"], lambda: comanip.simulate(config="unknown.toml")),
    (SIM + ["--config", "malformed.toml"], lambda: comanip.simulate(config="malformed.toml")),
    (SIM + ["--config", "range.toml"], lambda: comanip.simulate(config="range.toml")),
    (SIM + ["--config", "missing.toml"], lambda: comanip.simulate(config="missing.toml")),
    # tests/cli/roa_test.cpp
    (["roa", "--samples", "0", "--out", "R.csv"], lambda: comanip.roa(samples=0)),
    (ROA + ["--eps1-deg", "10:-10"], lambda: comanip.roa(sampler="grid", grid=(2, 2, 2), eps1_deg=(10, -10))),
    (ROA + ["--eps2-deg", "nan:1"], lambda: comanip.roa(sampler="grid", grid=(2, 2, 2), eps2_deg=(float("nan"), 1))),
    (ROA + ["--d-hat", "0:1"], lambda: comanip.roa(sampler="grid", grid=(2, 2, 2), d_hat=(0, 1))),
    (["roa", "--sampler", "halton", "--out", "R.csv"], lambda: comanip.roa(sampler="halton")),
    (ROA + ["--set", "plant.d=-1"], lambda: comanip.roa(sampler="grid", grid=(2, 2, 2), set={"plant.d": -1})),
    # tests/cli/tune_test.cpp (search mode)
    (TUNE + ["--bound", "k_delta=1000:1"],
     lambda: comanip.tune(certified=False, set={"integrator.horizon": 60}, bounds={"k_delta": (1000, 1)})),
    (TUNE + ["--free", "k_nope"],
     lambda: comanip.tune(certified=False, set={"integrator.horizon": 60}, free=["k_nope"])),
    (TUNE + ["--algorithm", "simplex"],
     lambda: comanip.tune(certified=False, set={"integrator.horizon": 60}, algorithm="simplex")),
    (TUNE + ["--max-evals", "0"],
     lambda: comanip.tune(certified=False, set={"integrator.horizon": 60}, max_evals=0)),
    (["forcemap", "--eps1-deg", "-30:30", "--out", "F.csv"], lambda: comanip.forcemap(eps1_deg="-30:30")),
    (["forcemap", "--eps1-deg", "-100:30:5", "--out", "F.csv"], lambda: comanip.forcemap(eps1_deg=(-100, 30, 5))),
    (["forcemap", "--kp-min-fraction", "0.7", "--out", "F.csv"], lambda: comanip.forcemap(kp_min_fraction=0.7)),
]


@pytest.mark.parametrize("args,call", CASES, ids=[" ".join(a) for a, _ in CASES])
def test_value_error_with_the_cli_message(workdir, args, call):
    (workdir / "unknown.toml").write_text("[plant]\ndd = 1\n")
    (workdir / "malformed.toml").write_text("[plant\nd = 1\n")
    (workdir / "range.toml").write_text("[force]\nk_p1 = 0\n")
    rc, _, err = run_cli(args, workdir)
    assert rc == 2, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    prefix = f"comanip {args[0]}: error: "
    assert lines[0].startswith(prefix), err
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value) == lines[0][len(prefix):]
