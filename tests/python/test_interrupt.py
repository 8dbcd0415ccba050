"""Ctrl-C (SIGINT sent to the interpreter) during tune (a search and a --grid sweep)
and reproduce raises KeyboardInterrupt and leaves no partial file; tune stops NLopt
through the library's Cancel within a second. The CLI's rule is tested in
tests/cli/tune_interrupt_test.cpp."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import comanip


def interrupt(tmp_path, call, first_line, wait_for=None):
    """Runs `call` (module code) in a child interpreter in tmp_path, waits until its stderr
    starts with first_line (progress=True) and, if given, until the file wait_for exists, sends
    SIGINT and returns the seconds until the child's `except KeyboardInterrupt` printed."""
    script = textwrap.dedent(f"""
        import sys, time
        import comanip
        print("ready", flush=True)
        try:
            {call}
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(0)
        print("finished", flush=True)
        sys.exit(1)
    """)
    p = subprocess.Popen([sys.executable, "-c", script], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=dict(os.environ, PYTHONPATH=os.path.dirname(comanip.__file__)))
    assert p.stdout.readline().strip() == "ready"
    first = p.stderr.readline()
    assert first.startswith(first_line), first
    if wait_for is not None:
        deadline = time.monotonic() + 120
        while not (tmp_path / wait_for).exists() and p.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
    time.sleep(0.3)  # inside the run
    sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    line = p.stdout.readline()
    latency = time.perf_counter() - sent
    out, err = p.communicate(timeout=120)
    assert p.returncode == 0, line + out + err
    assert line.startswith("interrupted"), line + out + err
    return latency


def test_ctrl_c_stops_a_tune_search(tmp_path):
    # crs2 (global) runs to its budget: 10^6 evaluations would take hours.
    latency = interrupt(tmp_path, 'comanip.tune(algorithm="crs2", max_evals=10**6, certified=False, progress=True)',
                        "comanip tune: crs2 (1 start(s)), budget 1000000 evaluations")
    print(f"tune search: KeyboardInterrupt {latency:.2f} s after SIGINT")
    assert latency < 1.0
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_stops_a_multistart_search_and_a_sweep(tmp_path):
    latency = interrupt(tmp_path, 'comanip.tune(algorithm="sbplx", starts=4, max_evals=10**6, certified=False, '
                                  'progress=True)', "comanip tune: sbplx (4 start(s))")
    print(f"tune multi-start: KeyboardInterrupt {latency:.2f} s after SIGINT")
    assert latency < 1.0
    latency = interrupt(tmp_path, 'comanip.tune(grid={"k_eps1": (0.5, 2, 100), "k_delta": (1, 1000, 100)}, '
                                  'certified=False, progress=True)', "comanip tune: sweep of 10000 gain points")
    print(f"tune sweep: KeyboardInterrupt {latency:.2f} s after SIGINT")
    assert latency < 1.0
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_stops_reproduce_with_only_complete_files(tmp_path):
    # Report order fig4 (~0.05 s), experiment (~4 s, 24 emulation runs), tune: SIGINT once fig4 is on disk.
    latency = interrupt(tmp_path, 'comanip.reproduce(out="out", only=["tune", "experiment", "fig4"], no_plots=True, '
                                  'progress=True)', "comanip reproduce: 3 studies from", wait_for="out/fig4/metrics.csv")
    print(f"reproduce: KeyboardInterrupt {latency:.2f} s after SIGINT (polled between runs)")
    files = sorted(str(p.relative_to(tmp_path / "out")) for p in (tmp_path / "out").rglob("*") if p.is_file())
    assert not any(".tmp." in f for f in files), files
    assert "report.md" not in files and not any(f.startswith("tune/") for f in files), files
    assert "fig4/metrics.csv" in files
    # What is there is complete: the same bytes as an uninterrupted fig4 (metrics without wall times).
    comanip.reproduce(out=tmp_path / "ref", only=["fig4"], no_plots=True)
    for f in files:
        if f.startswith("fig4/"):
            a, b = ((tmp_path / d / f).read_text().splitlines() for d in ("out", "ref"))
            assert [x for x in a if "wall_seconds" not in x] == [x for x in b if "wall_seconds" not in x], f
        else:
            assert f.startswith("experiment/") and f.endswith(".csv"), f
