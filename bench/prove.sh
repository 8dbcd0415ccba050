#!/usr/bin/env bash
# The validated integrator's speed against a baseline commit, in one run: builds
# `comanip` at BASE (a git worktree under OUT_DIR, Release) and at the working
# tree (build-bench/, Release), then runs the same `comanip prove` jobs with each
# binary in turn, REPEAT times, and prints the CPU seconds (the process's user +
# system time), validated steps per CPU second, the ratio BASE / HEAD, and
# whether the two binaries wrote the same leaves (the CSV without its metadata).
#   bash bench/prove.sh BASE [OUT_DIR] [REPEAT]     (default out/bench-prove, 3)
# e.g. bash bench/prove.sh c3d341a   (the commit before the double-endpoint
# intervals and the Taylor tape; docs/prove.md, "Interval arithmetic and speed")
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
base=${1:?usage: bench/prove.sh BASE [OUT_DIR] [REPEAT]}
out=${2:-out/bench-prove}
repeat=${3:-3}
mkdir -p "$out"
out=$(cd "$out" && pwd)
. "$top/bench/lib.sh"
bench_build_base "$base" "$out" comanip_cli
echo "bench: building the working tree" >&2
bench_build "$top" "$top/build-bench" comanip_cli
bins=("$out/base-build/bin/comanip" "$top/build-bench/bin/comanip")
names=("$base" "HEAD")
# The jobs: the Fig. 9 box of docs/prove.md section 3 (bisected twice, 150 s), and the
# Fig. 8 box of the same section at depth 6 (the c_lo proof included in both).
jobs=("--scenario fig9 --eps1-deg -2:2 --eps2-deg -2:2 --d-hat 0.19:0.21 --depth 2 --horizon 150"
      "--scenario fig8 --eps1-deg -20:20 --eps2-deg -20:20 --d-hat 0.6:0.8 --depth 6")
printf '%-8s %-10s %12s %12s %14s\n' job binary "cpu_s(min)" "cpu_s(med)" steps_per_cpu_s
for j in "${!jobs[@]}"; do
  declare -a med=()
  for b in 0 1; do
    times=()
    for ((r = 0; r < repeat; ++r)); do
      echo "bench: job $j, ${names[$b]}, run $((r + 1)) of $repeat" >&2
      /usr/bin/time -f "%U %S" -o "$out/time.txt" "${bins[$b]}" prove ${jobs[$j]} --out "$out/job$j-$b.csv" \
        >"$out/job$j-$b.log" 2>&1
      times+=("$(awk '{print $1 + $2}' "$out/time.txt")")
    done
    sorted=$(printf '%s\n' "${times[@]}" | sort -g)
    min=$(echo "$sorted" | head -1)
    med[$b]=$(echo "$sorted" | awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}')
    steps=$(grep -o 'validated steps [0-9]*' "$out/job$j-$b.log" | awk '{print $3}')
    printf '%-8s %-10s %12.2f %12.2f %14.1f\n' "job$j" "${names[$b]}" "$min" "${med[$b]}" \
      "$(awk -v s="$steps" -v t="${med[$b]}" 'BEGIN {print s / t}')"
  done
  same=$(cmp -s <(grep -v '^#' "$out/job$j-0.csv") <(grep -v '^#' "$out/job$j-1.csv") && echo yes || echo NO)
  printf '%-8s ratio %s / HEAD (medians) %.2f; same leaves: %s\n' "job$j" "$base" \
    "$(awk -v a="${med[0]}" -v b="${med[1]}" 'BEGIN {print a / b}')" "$same"
done
