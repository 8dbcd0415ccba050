"""simulate() against `comanip simulate`: the same rows to the CSV's printed digits
(every scenario, model and integrator), the same metadata, arrays that own
their buffers without copies."""
import numpy as np
import pytest

import comanip
from conftest import read_csv, run_cli

MODELS = ["reduced", "full", "compliant"]
INTEGRATORS = ["cvode", "odeint", "dop853"]
SHORT = {"integrator.horizon": 4}  # keeps the 36 pairs of runs to a few seconds


@pytest.mark.parametrize("scenario", sorted(comanip.scenarios()))
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_simulate_equals_cli_csv(workdir, scenario, model, integrator):
    rc, _, err = run_cli(["simulate", "--scenario", scenario, "--model", model, "--integrator", integrator,
                          "--set", "integrator.horizon=4", "--out", "cli.csv"], workdir)
    r = comanip.simulate(scenario=scenario, model=model, integrator=integrator, set=SHORT)
    assert rc == (1 if r.status in ("solver_failure", "non_finite", "step_limit") else 0), err
    meta, header, rows = read_csv(workdir / "cli.csv")
    assert header == r.keys()
    column_units = {f"unit.{c}" for c in header}  # to_csv()'s lines; the rest is metadata()
    assert {k: v for k, v in meta.items() if k not in column_units} == r.metadata
    assert r.status == meta["status"]
    assert r.stats["steps"] == int(meta["stats.steps"])
    assert len(r) == len(rows) > 0
    for j, name in enumerate(header):
        col = r[name]
        assert col.dtype == np.float64 and col.flags.c_contiguous
        assert [f"{v:.12g}" for v in col] == [row[j] for row in rows], name
        assert meta[f"unit.{name}"] == r.units[name]


def test_set_keys_and_types_as_the_cli():
    a = comanip.simulate(scenario="fig9", set={"force.k_p1": 0.002, "integrator.horizon": 5})
    b = comanip.simulate(scenario="fig9", set={"force.k_p1": "0.002", "integrator.horizon": "5"})
    assert a.metadata["force.k_p1"] == "0.002" and a.metadata["integrator.horizon"] == "5"
    assert a.metadata == b.metadata
    assert np.array_equal(a["d_hat"], b["d_hat"])


def test_config_file_equals_set(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[force]\nk_p1 = 0.002\n[integrator]\nhorizon = 5\n")
    a = comanip.simulate(scenario="fig9", config=cfg)
    b = comanip.simulate(scenario="fig9", set={"force.k_p1": 0.002, "integrator.horizon": 5})
    assert a.metadata == b.metadata and np.array_equal(a.t, b.t)


def test_arrays_are_views_of_library_buffers():
    r = comanip.simulate(scenario="fig8", integrator="odeint", set=SHORT)
    d = r["d_hat"]
    assert not d.flags.owndata and d.base is not None  # a capsule owns the moved std::vector
    assert r.t is r["t"] and r.t[0] == 0.0
    assert "d_hat" in r and "nope" not in r
    with pytest.raises(KeyError):
        r["nope"]


def test_numerical_failure_is_a_status():
    r = comanip.simulate(scenario="fig8", set={"integrator.max_steps": 5})
    assert r.status == "step_limit" and not r.ok


def test_to_pandas_only_with_pandas():
    r = comanip.simulate(scenario="fig8", integrator="odeint", set=SHORT)
    try:
        import pandas  # noqa: F401  (not a dependency)
    except ImportError:
        with pytest.raises(ImportError):
            r.to_pandas()
        return
    df = r.to_pandas()
    assert list(df.columns) == r.keys() and np.array_equal(df["d_hat"].to_numpy(), r["d_hat"])


def test_scenarios_carry_units_and_the_given_degrees():
    s = comanip.scenarios()
    assert set(s) == {"fig5", "fig7", "fig8", "fig9"}
    p = s["fig7"]["parameters"]
    assert p["initial.eps1_deg"] == {"value": 30.0, "unit": "deg"}
    assert p["plant.d"]["unit"] == "m"
