"""roa() against `comanip roa`: the same rows (to the CSV's printed digits) for the
same seed on the SIMD lanes and on CVODE; the GIL is released during a sweep;
Ctrl-C raises KeyboardInterrupt within a second and leaves no file."""
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import comanip
from conftest import read_csv, run_cli


def csv_rows(out):
    """The CLI's format_row() of every row (analysis/roa.cpp), from the module's result."""
    rows = []
    for r, reason in zip(out["rows"], out["reason"]):
        reason = reason.replace(",", ";").replace("\n", ";")
        rows.append(f"{r['index']},{r['eps1_deg']:.12g},{r['eps2_deg']:.12g},{r['d_hat']:.12g},{r['fate']},"
                    f"{r['t_end']:.9g},{r['t_converge']:.9g},{r['peak_df']:.9g},{r['peak_speed']:.9g},"
                    f"{int(r['in_43'])},{int(r['in_certified'])},{reason}")
    return rows


def same_rows(a, b):
    """Field by field, NaN equal to NaN (t_converge of a run that did not converge)."""
    return all(np.array_equal(a[n], b[n], equal_nan=a.dtype[n].kind == "f") for n in a.dtype.names)


@pytest.mark.parametrize("integrator,samples", [("odeint", 300), ("dop853", 300), ("cvode", 40)])
def test_rows_equal_the_cli_sweep(workdir, integrator, samples):
    rc, _, err = run_cli(["roa", "--samples", str(samples), "--seed", "7", "--set", f"run.integrator={integrator}",
                          "--out", "R.csv"], workdir)
    assert rc == 0, err
    meta, header, rows = read_csv(workdir / "R.csv")
    out = comanip.roa(samples=samples, seed=7, integrator=integrator)
    assert out["rows"].flags.c_contiguous and out["rows"].shape == (samples,)
    assert csv_rows(out) == [",".join(r) for r in rows]
    assert f"{out['certified_level']}" == meta["certified.level"]
    assert out["lanes"] == meta["roa.lanes"]
    s = out["summary"]
    assert s["total"] == samples == sum(s["by_fate"].values())
    assert s["by_fate"]["converged"] == int(np.sum(out["rows"]["fate"] == "converged"))
    # The summary file's count of samples inside the certified set.
    md = (workdir / "R.csv.summary.md").read_text()
    assert f"- inside the certified set V_w < c_lo = {out['certified_level']:.10g} (proved): {s['in_certified']} (" in md


def test_gil_released_two_threads(capsys):
    """Two sweeps on two Python threads. Asserted: while a sweep runs the
    interpreter keeps running Python (it could not with the GIL held), and both
    threads give the serial rows. Printed: serial / concurrent wall time (with
    one OpenMP thread per sweep; near 2 on two idle cores, near 1 on a loaded
    machine, so not asserted)."""
    kw = dict(samples=2000, seed=3, integrator="odeint", threads=1)
    t0 = time.perf_counter()
    a = comanip.roa(**kw)
    b = comanip.roa(**kw)
    serial = time.perf_counter() - t0
    results = [None, None]

    def work(i):
        results[i] = comanip.roa(**kw)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    ticks = 0
    while any(t.is_alive() for t in threads):
        ticks += 1  # Python runs here only while the sweeps have released the GIL
        time.sleep(0.001)
    concurrent = time.perf_counter() - t0
    for t in threads:
        t.join()
    with capsys.disabled():
        print(f"\nroa 2 x {kw['samples']} samples: serial {serial:.2f} s, two threads {concurrent:.2f} s, "
              f"ratio {serial / concurrent:.2f} (os.cpu_count() = {os.cpu_count()}, loadavg {os.getloadavg()[0]:.1f})")
    assert ticks >= 5
    assert same_rows(results[0]["rows"], a["rows"]) and same_rows(results[1]["rows"], b["rows"])
    assert same_rows(a["rows"], b["rows"]) and results[0]["reason"] == a["reason"]


def test_ctrl_c_raises_keyboard_interrupt_and_leaves_no_file(tmp_path):
    script = textwrap.dedent("""
        import os, sys, time
        import comanip
        print("ready", flush=True)
        t = time.perf_counter()
        try:
            comanip.roa(samples=10**6, integrator="cvode", progress=True)
        except KeyboardInterrupt:
            print("interrupted", time.perf_counter() - t, flush=True)
            sys.exit(0)
        print("finished", flush=True)
        sys.exit(1)
    """)
    p = subprocess.Popen([sys.executable, "-c", script], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=dict(os.environ, PYTHONPATH=os.path.dirname(comanip.__file__)))
    assert p.stdout.readline().strip() == "ready"
    first = p.stderr.readline()  # progress=True: the CLI's first line, once c* is known and the sweep starts
    assert first.startswith("comanip roa: 1000000 samples (sobol)"), first
    time.sleep(0.5)  # inside the sweep
    sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    line = p.stdout.readline()  # printed by the child's `except KeyboardInterrupt`
    latency = time.perf_counter() - sent
    out, err = p.communicate(timeout=60)
    print(f"KeyboardInterrupt {latency:.2f} s after SIGINT")
    assert p.returncode == 0, line + out + err
    assert line.startswith("interrupted"), line + out + err
    assert latency < 1.0
    assert list(tmp_path.iterdir()) == []
