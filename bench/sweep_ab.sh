#!/bin/bash
# Issue 13, item 5: the sweep a user runs, against the old engine, whole process.
#   bench/sweep_ab.sh OLD_ENGINE BEFORE AFTER [ROUNDS]
# Alternating rounds of `comanip roa` (50,000 starts, DOP853, horizon 60, one
# thread): OLD_ENGINE (a comanip without per-step peaks, e.g. b0764f3) with
# --set integrator.dt_out=60, BEFORE and AFTER with the default grid. Prints
# each round's user times and the medians of the per-round ratios.
set -euo pipefail
[ $# -ge 3 ] || { sed -n 2,7p "$0" >&2; exit 2; }
old=$1 before=$2 after=$3 rounds=${4:-21}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmd=(roa --samples 50000 --eps1-deg=-28.65:28.65 --eps2-deg=-28.65:28.65 --d-hat 0.3:0.8
     --no-stop-certified --set integrator.horizon=60 --set run.integrator=dop853)
user() {  # user seconds of one run: BINARY ARGS...
  OMP_NUM_THREADS=1 /usr/bin/time -f %U -o "$work/t" "$@" --out "$work/r.csv" >/dev/null 2>&1
  tail -1 "$work/t"
}
for r in $(seq "$rounds"); do
  echo "$(user "$old" "${cmd[@]}" --set integrator.dt_out=60) $(user "$before" "${cmd[@]}") $(user "$after" "${cmd[@]}")"
  echo "sweep_ab: round $r of $rounds" >&2
done | tee "$work/rounds"
/usr/bin/python3 - "$work/rounds" <<'P'
import statistics as s, sys
r = [[float(x) for x in l.split()] for l in open(sys.argv[1])]
for i, n in enumerate(["old engine (dt_out = 60)", "before", "after"]):
    v = [x[i] for x in r]
    print(f"{n}: fastest {min(v):.3f} s, median {s.median(v):.3f} s")
for a, b, n in ((1, 0, "before / old engine"), (2, 0, "after / old engine"), (2, 1, "after / before")):
    q = [x[a] / x[b] for x in r]
    print(f"{n}: median of rounds {s.median(q):.3f} [{min(q):.3f}, {max(q):.3f}]")
P
