#!/usr/bin/python3
"""The N-arm sweep's time per N, method and path, for one or two comanip binaries.

Runs `comanip roa --model narm --scenario narm-triangle --config bench/narm/polyN.toml
--set run.integrator=M --samples S --eps1-deg -20:20 --eps2-deg -20:20 --d-hat 0.3:1.0
[--no-lanes] [EXTRA]` for N = 2, 3, 4, M = dop853, odeint, lanes and scalar, one thread,
and prints the user time of the whole process (best of 3) as a Markdown table, one column
per binary and option set given:

  bench/narm_sweep.py [--samples S] BIN[:OPTION...] ...

e.g. `bench/narm_sweep.py OLD OLD:--set,integrator.dt_out=1 NEW` (options after the
colon, comma-separated). docs/performance.md, "Follow-up, 2026-12-24 night", is one run.
"""
import argparse
import os
import resource
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def user_time(cmd):
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime
    subprocess.run(cmd, env=dict(os.environ, OMP_NUM_THREADS="1"), stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, check=True, cwd=ROOT)
    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime - before


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", default="1024")
    ap.add_argument("--out", default="/tmp/narm_sweep.csv", help="the sweeps' CSV (overwritten)")
    ap.add_argument("runs", nargs="+", help="BIN or BIN:OPTION,OPTION...")
    a = ap.parse_args()
    runs = [(r.split(":", 1)[0], r.split(":", 1)[1].split(",") if ":" in r else []) for r in a.runs]
    print("| N | method | path | " + " | ".join(f"{os.path.basename(b)} {' '.join(o)} [s]" for b, o in runs) + " |")
    print("|---|---|---|" + "---:|" * len(runs))
    for n in (2, 3, 4):
        for method in ("dop853", "odeint"):
            for path in ("lanes", "scalar"):
                times = []
                for binary, options in runs:
                    cmd = [binary, "roa", "--model", "narm", "--scenario", "narm-triangle", "--config",
                           f"bench/narm/poly{n}.toml", "--set", f"run.integrator={method}", *options, "--samples",
                           a.samples, "--eps1-deg", "-20:20", "--eps2-deg", "-20:20", "--d-hat", "0.3:1.0", "--out",
                           a.out] + (["--no-lanes"] if path == "scalar" else [])
                    times.append(min(user_time(cmd) for _ in range(3)))
                print(f"| {n} | {method} | {path} | " + " | ".join(f"{t:.3f}" for t in times) + " |", flush=True)


if __name__ == "__main__":
    main()
