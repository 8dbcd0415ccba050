#!/usr/bin/env python3
"""Issue 13, item 5's second figure: SciPy RK45 ÷ the sweep a user runs, in the same minutes.

    /usr/bin/python3 bench/sweep_peer_ab.py COMANIP [OLD_ENGINE] [ROUNDS]

On this VM RK45's time on the same 40 starts moves 2x from one minute to the
next, so one run of bench/peers.py can land anywhere between about 450x and 880x.
Each round here runs the whole `comanip roa` command of peers.py (wall time,
one thread, default grid), then RK45 on its first 40 starts (peers.sweep_peer),
and, with OLD_ENGINE, that binary with --set integrator.dt_out=60; it prints
each round's figures and the median and range of the per-round ratios.
"""
import os
import statistics
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import peers  # noqa: E402


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    comanip = sys.argv[1]
    old = sys.argv[2] if len(sys.argv) > 2 and sys.argv[2] else None
    rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 11
    with tempfile.TemporaryDirectory() as work:
        out = os.path.join(work, "rows.csv")
        peers.sweep_seconds(comanip, [], out)
        meta, starts = peers.sweep_starts(out)
        n = len(starts)
        r_new, r_old, r_rel = [], [], []
        for r in range(rounds):
            new = peers.sweep_seconds(comanip, [], out) / n
            rk = peers.sweep_peer(meta, starts)
            line = f"round {r + 1}: comanip {new * 1e6:.2f} us, RK45 {rk * 1e3:.2f} ms, RK45 / comanip {rk / new:.0f}"
            r_new.append(rk / new)
            if old:
                o = peers.sweep_seconds(old, ["--set", "integrator.dt_out=60"], out) / n
                r_old.append(rk / o)
                r_rel.append(new / o)
                line += f"; old engine (dt_out = 60) {o * 1e6:.2f} us, RK45 / it {rk / o:.0f}, comanip / it {new / o:.3f}"
            print(line, flush=True)
            print(f"sweep_peer_ab: round {r + 1} of {rounds}", file=sys.stderr)
    for name, v in (("RK45 / comanip", r_new), ("RK45 / old engine", r_old), ("comanip / old engine", r_rel)):
        if v:
            print(f"{name}: median of rounds {statistics.median(v):.3f} [{min(v):.3f}, {max(v):.3f}]")


if __name__ == "__main__":
    main()
