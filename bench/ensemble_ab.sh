#!/bin/bash
# Two ensemble_bench binaries run alternately (a noisy VM moves absolute times by
# up to 1.7x from one minute to the next, so a ratio wants both in the same minutes).
#   bench/ensemble_ab.sh BASE_BENCH HEAD_BENCH OUT_DIR [ROUNDS] [FILTER]
# ROUNDS (default 5) rounds of one repetition each (--benchmark_min_time=0.3),
# JSON into OUT_DIR/ab_{base,head}_R.json; prints per benchmark the fastest round
# of each binary, BASE / HEAD of those, and the median of the per-round ratios.
set -euo pipefail
[ $# -ge 3 ] || { sed -n 2,7p "$0" >&2; exit 2; }
base=$1 head=$2 out=$3 rounds=${4:-5} filter=${5:-.}
mkdir -p "$out"
for r in $(seq "$rounds"); do
  for w in base head; do
    bin=$base
    [ "$w" = head ] && bin=$head
    "$bin" --benchmark_filter="$filter" --benchmark_min_time=0.3 --benchmark_format=json \
      >"$out/ab_${w}_$r.json.partial" 2>/dev/null
    mv "$out/ab_${w}_$r.json.partial" "$out/ab_${w}_$r.json"
  done
  echo "ensemble_ab: round $r of $rounds" >&2
done
/usr/bin/python3 - "$out" "$rounds" <<'P'
import json, statistics, sys
out, rounds = sys.argv[1], int(sys.argv[2])
def times(w, r):  # name -> seconds (real time where the benchmark reports it, else CPU)
    t = {}
    for b in json.load(open(f"{out}/ab_{w}_{r}.json"))["benchmarks"]:
        if b.get("run_type", "iteration") != "iteration":
            continue
        s = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
        name = b.get("run_name", b["name"])
        t[name] = (b["real_time"] if name.endswith("real_time") else b["cpu_time"]) * s
    return t
base = [times("base", r) for r in range(1, rounds + 1)]
head = [times("head", r) for r in range(1, rounds + 1)]
print("benchmark,base fastest,head fastest,unit,base / head (fastest),median of rounds")
for n in base[0]:
    if n not in head[0]:
        continue
    b, h = min(x[n] for x in base), min(x[n] for x in head)
    unit, k = ("ms", 1e3) if b > 1e-3 else ("us", 1e6) if b > 1e-6 else ("ns", 1e9)
    q = statistics.median(x[n] / y[n] for x, y in zip(base, head))
    print(f"{n},{b * k:.4g},{h * k:.4g},{unit},{b / h:.3f},{q:.3f}")
P
