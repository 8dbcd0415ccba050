#!/usr/bin/env bash
# The performance table of the README in one run: builds the benchmarks
# (build-bench/, Release), runs bench/ensemble_bench and the SciPy peers on the
# same reduced closed loop, and writes OUT_DIR/{ensemble.json,peers.csv,
# work-precision.csv,speed.csv}; the tables go to stdout. Last, bench/simd_library_bench
# (OUT_DIR/simd-library.json: the lanes' sin/cos and pow against the SIMD libraries).
#   bash bench/run.sh [OUT_DIR] [BASE]     (default out/bench; about 6 minutes)
# With BASE (a commit, e.g. the one before a refactor) it also builds BASE
# (Release, OUT_DIR/base-build) and runs its ensemble_bench in the same command,
# alternating with the working tree's, and prints every benchmark's time at BASE
# and at HEAD and the speed ratio BASE / HEAD (bench/compare.py; OUT_DIR/ratio.csv).
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-out/bench}
base=${2:-}
mkdir -p "$out"
out=$(cd "$out" && pwd)
. "$top/bench/lib.sh"
targets=(comanip_cli ensemble_bench forcemap_bench simd_library_bench)
if [[ -n "$base" ]]; then bench_build_base "$base" "$out" comanip_cli ensemble_bench; fi
echo "bench: building the working tree" >&2
bench_build "$top" "$top/build-bench" "${targets[@]}"
run_bench() {  # BUILD_DIR OUT_JSON
  "$1/bin/ensemble_bench" --benchmark_min_time=0.5 --benchmark_repetitions=3 --benchmark_format=json >"$2.partial"
  mv "$2.partial" "$2"
}
echo "bench: ensemble_bench" >&2
run_bench "$top/build-bench" "$out/ensemble.json"
if [[ -n "$base" ]]; then
  echo "bench: ensemble_bench at $base, then at HEAD again" >&2
  run_bench "$out/base-build" "$out/ensemble-base.json"
  run_bench "$top/build-bench" "$out/ensemble-head2.json"
  /usr/bin/python3 "$top/bench/compare.py" "$base" "$out/ensemble-base.json" "$out/ensemble.json" \
    "$out/ensemble-head2.json" >"$out/ratio.csv.partial"
  mv "$out/ratio.csv.partial" "$out/ratio.csv"
  column -s, -t "$out/ratio.csv"
fi
/usr/bin/python3 "$top/bench/peers.py" "$top/build-bench" "$out/ensemble.json" "$out"
echo "bench: simd_library_bench (the lanes' sin/cos and pow against SLEEF, xsimd, Highway)" >&2
"$top/build-bench/bin/simd_library_bench" --benchmark_min_time=0.5 --benchmark_repetitions=3 \
  --benchmark_report_aggregates_only=true --benchmark_format=json >"$out/simd-library.json.partial"
mv "$out/simd-library.json.partial" "$out/simd-library.json"
