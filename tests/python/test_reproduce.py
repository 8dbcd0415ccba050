"""reproduce() writes `comanip reproduce`'s files, lists its studies and rejects its bad
input with its message; tune(grid=...) gives `comanip tune --grid`'s evaluations, and
tune()'s margin is the CLI's best-gains margin."""
import pytest

import comanip
from conftest import read_csv, run_cli


def without_wall_times(path):
    return [line for line in path.read_text().splitlines() if "wall_seconds" not in line]


def test_reproduce_writes_the_cli_files(workdir):
    rc, _, err = run_cli(["reproduce", "--only", "fig4", "--only", "fig5", "--no-plots", "--out", "cli"], workdir)
    assert rc == 0, err
    r = comanip.reproduce(out="py", only=["fig4", "fig5"], no_plots=True)
    assert r["failures"] == 0 and [s["name"] for s in r["sections"]] == ["fig4", "fig5"]
    assert r["report"] == "py/report.md"
    cli = sorted(p.relative_to(workdir / "cli") for p in (workdir / "cli").rglob("*") if p.is_file())
    py = sorted(p.relative_to(workdir / "py") for p in (workdir / "py").rglob("*") if p.is_file())
    assert cli == py and len(cli) > 3
    for f in cli:
        if f.name == "report.md":  # its first paragraph carries the wall time
            a, b = ((workdir / d / f).read_text().split("\n\n", 2)[2] for d in ("cli", "py"))
            assert a == b
        elif f.name == "metrics.csv":
            assert without_wall_times(workdir / "cli" / f) == without_wall_times(workdir / "py" / f), f
        else:
            assert (workdir / "cli" / f).read_bytes() == (workdir / "py" / f).read_bytes(), f


def test_reproduce_lists_the_cli_studies(workdir):
    rc, out, err = run_cli(["reproduce", "--list"], workdir)
    assert rc == 0, err
    assert [f"{s['name']}: {s['title']}" for s in comanip.reproduce(list=True)] == out.splitlines()


@pytest.mark.parametrize("args, kwargs", [
    (["--only", "fig99", "--out", "o"], dict(only=["fig99"], out="o")),
    (["--only", "fig4"], dict(only=["fig4"])),
    (["--studies", "nowhere", "--only", "fig4", "--out", "o"], dict(studies="nowhere", only=["fig4"], out="o")),
])
def test_reproduce_bad_input_is_the_cli_message(workdir, args, kwargs):
    rc, _, err = run_cli(["reproduce", *args], workdir)
    assert rc == 2
    message = err.strip().removeprefix("comanip reproduce: error: ")
    with pytest.raises(ValueError) as e:
        comanip.reproduce(**kwargs)
    assert str(e.value) == message
    assert sorted(p.name for p in workdir.iterdir()) == []


def test_tune_grid_equals_the_cli_sweep(workdir):
    rc, _, err = run_cli(["tune", "--no-certified", "--set", "integrator.horizon=60", "--grid", "k_eps1=1.4:1.7:4",
                          "--grid", "k_delta=100:1000:2", "--tie-k-eps", "--no-validate", "--margin-eval", "0",
                          "--quiet", "--out", "G.csv"], workdir)
    assert rc == 0, err
    _, eh, erows = read_csv(workdir / "G.csv")
    out = comanip.tune(certified=False, set={"integrator.horizon": 60}, grid=["k_eps1=1.4:1.7:4", "k_delta=100:1000:2"],
                       tie_k_eps=True, validate=False, margin_eval=0)
    as_dict = comanip.tune(certified=False, set={"integrator.horizon": 60}, tie_k_eps=True, validate=False,
                           margin_eval=0, grid={"k_eps1": (1.4, 1.7, 4), "k_delta": (100, 1000, 2)})
    assert out["mode"] == "sweep" and out["stop_reasons"] == ["sweep"] and out["margin"] is None
    ev = out["evaluations"]
    assert len(erows) == len(ev["index"]) == 8
    for name in ("k_eps1", "k_eps2", "k_delta", "objective", "t2", "peak_df"):
        assert [f"{v:.10g}" for v in ev[name]] == [r[eh.index(name)] for r in erows], name
        assert list(as_dict["evaluations"][name]) == list(ev[name]), name
    _, bh, brows = read_csv(workdir / "G-best.csv")
    best = next(r for r in brows if r[0] == "best")
    assert f"{out['best']['gains']['k_eps1']:.10g}" == best[bh.index("k_eps1")]
    with pytest.raises(ValueError, match=r"^--grid k_eps1: lower bound 2 is above upper bound 1$"):
        comanip.tune(grid=["k_eps1=2:1:3"])


def test_tune_margin_equals_the_cli(workdir):
    rc, _, err = run_cli(["tune", "--no-certified", "--set", "integrator.horizon=60", "--max-evals", "6",
                          "--margin-points", "2", "--no-validate", "--quiet", "--out", "M.csv"], workdir)
    assert rc == 0, err
    _, bh, brows = read_csv(workdir / "M-best.csv")
    row = next(r for r in brows if r[0] == "best" and r[1] == "search")
    out = comanip.tune(certified=False, set={"integrator.horizon": 60}, max_evals=6, margin_points=2, validate=False)
    m = out["margin"]
    assert m["points"] == 8
    assert f"{m['t2_worst']:.10g}" == row[bh.index("t2_margin_worst")]
    assert f"{m['objective_worst']:.10g}" == row[bh.index("objective_margin_worst")]
    assert [f"{v:.10g}" for v in m["sensitivity"]] == [row[bh.index(f"sens_t2_{g}")] for g in
                                                       ("k_eps1", "k_eps2", "k_delta")]
