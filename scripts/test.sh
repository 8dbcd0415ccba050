#!/usr/bin/env bash
# The whole test command (README, .ci/run): the ci preset (GCC, warnings as
# errors, MPI) builds and runs every test; the asan preset (clang,
# AddressSanitizer + UndefinedBehaviorSanitizer, -Werror) builds the same
# suite and the libFuzzer targets and runs the suite again; then a bounded
# libFuzzer run of the TOML config loader and the command-line parser from the
# committed corpus (scripts/fuzz.sh, FUZZ_SECONDS each, default 15).
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS
stage() { echo "test.sh: $1 done at $((SECONDS - start)) s"; }
# One command per line: under set -e a failure inside an && list does not stop
# the script (a failed asan build once went on to fuzzing and exit status 0).
cmake --preset ci
cmake --build --preset ci
ctest --preset ci
stage "ci preset: build and tests"
cmake --preset asan
cmake --build --preset asan
ctest --preset asan
stage "asan preset: build and tests"
bash scripts/fuzz.sh
stage "fuzzing"
