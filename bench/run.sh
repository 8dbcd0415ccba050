#!/usr/bin/env bash
# The performance table of the README in one run: builds the benchmarks
# (build-bench/, Release), runs bench/ensemble_bench and the SciPy peers on the
# same reduced closed loop, and writes OUT_DIR/{ensemble.json,peers.csv,
# work-precision.csv,speed.csv}; the tables go to stdout.
#   bash bench/run.sh [OUT_DIR]        (default out/bench; about 6 minutes)
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-out/bench}
mkdir -p "$out"
cmake -S "$top" -B "$top/build-bench" -DCMAKE_BUILD_TYPE=Release -DCOMANIP_BUILD_BENCH=ON -DCOMANIP_BUILD_TESTS=OFF >/dev/null
cmake --build "$top/build-bench" -j"$(nproc)" --target comanip_cli ensemble_bench forcemap_bench >/dev/null
echo "bench: ensemble_bench" >&2
"$top/build-bench/bin/ensemble_bench" --benchmark_min_time=0.5 --benchmark_repetitions=3 --benchmark_format=json >"$out/ensemble.json.partial"
mv "$out/ensemble.json.partial" "$out/ensemble.json"
/usr/bin/python3 "$top/bench/peers.py" "$top/build-bench" "$out/ensemble.json" "$out"
