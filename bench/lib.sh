# Shared by bench/run.sh and bench/prove.sh (sourced): Release builds of the
# working tree and of a baseline commit, so that a speed ratio comes from two
# binaries built and run in the same command.
#   bench_build SOURCE_DIR BUILD_DIR TARGET...   (BENCH_CMAKE_ARGS: more cmake
#                                                 arguments, e.g. a compiler launcher)
#   bench_build_base REV OUT_DIR TARGET...        builds REV in OUT_DIR/base-build
#                                                 (from a temporary worktree)
bench_build() {
  local src=$1 dir=$2
  shift 2
  # shellcheck disable=SC2086
  cmake -S "$src" -B "$dir" -DCMAKE_BUILD_TYPE=Release -DCOMANIP_BUILD_TESTS=OFF -DCOMANIP_MPI=OFF \
    -DCOMANIP_PYTHON=OFF -DCOMANIP_BUILD_BENCH=ON ${BENCH_CMAKE_ARGS:-} >/dev/null
  cmake --build "$dir" -j"$(nproc)" --target "$@" >/dev/null
}
bench_build_base() {
  local rev=$1 out=$2
  shift 2
  echo "bench: building $rev" >&2
  rm -rf "$out/base-src"
  git -C "$top" worktree prune
  git -C "$top" worktree add --detach "$out/base-src" "$rev" >/dev/null 2>&1
  bench_build "$out/base-src" "$out/base-build" "$@"
  git -C "$top" worktree remove --force "$out/base-src"
}
