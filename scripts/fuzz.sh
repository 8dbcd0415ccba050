#!/usr/bin/env bash
# Bounded libFuzzer run of every target under fuzz/ (clang, ASan + UBSan):
# builds the fuzz targets of the `asan` preset, then runs each target for FUZZ_SECONDS (default 15)
# starting from the committed corpus fuzz/corpus/<target>/. New inputs go to a
# scratch directory (the committed corpus is only read; add finds to it by
# hand: `cp build-asan/new-corpus/<target>/* fuzz/corpus/<target>/`).
# A crash, a sanitizer report, a hang (-timeout) or a broken contract
# (see the targets) stops with status 1 and the reproducer in build-asan/artifacts/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-15}
cmake --preset asan >/dev/null
cmake --build --preset asan --target config_fuzz cli_fuzz certificate_fuzz reach_certificate_fuzz
mkdir -p build-asan/artifacts
for target in config cli certificate reach_certificate; do
  new=build-asan/new-corpus/$target
  mkdir -p "$new"
  dict=()
  [ -f fuzz/$target.dict ] && dict=(-dict=fuzz/$target.dict)
  echo "fuzz.sh: $target for ${seconds} s from fuzz/corpus/$target ($(ls fuzz/corpus/$target | wc -l) inputs)"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    build-asan/bin/${target}_fuzz "$new" fuzz/corpus/$target "${dict[@]}" \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=4096 \
      -close_fd_mask=1 -print_final_stats=1 -artifact_prefix=build-asan/artifacts/${target}- 2>build-asan/$target.log \
    || { tail -n 60 build-asan/$target.log; echo "fuzz.sh: $target FAILED (log: build-asan/$target.log)"; exit 1; }
  grep -E '^(stat::number_of_executed_units|stat::peak_rss_mb|#[0-9]+ +DONE)' build-asan/$target.log || true
  echo "fuzz.sh: $target ok"
done
