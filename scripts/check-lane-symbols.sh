#!/usr/bin/env bash
# The per-ISA lanes (every *_avx2.cpp and *_avx512.cpp, e.g.
# src/comanip/model/reduced_lanes_avx2.cpp, reduced_lanes_avx512.cpp)
# must share no function with code compiled for plain x86-64 (batch.hpp): their
# objects may define only their own namespace's strong functions, no weak
# (inline or template) function the linker could pick for everyone. The one
# exception: libstdc++'s simd templates (integrate/lane_simd.hpp's register type)
# take the TU's machine flags as a template argument (_MachineFlagsTemplate<...>),
# so their instances under AVX2, AVX-512 and plain x86-64 have different names
# (clang at -O1, the asan preset, leaves one mask helper out of line).
#   check-lane-symbols.sh OBJECT...   (a ;-separated list is split; objects other than the lanes' are skipped)
set -euo pipefail
status=0
found=0
for arg in "$@"; do
  IFS=';' read -ra objs <<<"$arg"
  for o in "${objs[@]}"; do
    case "$o" in
      *_avx2.cpp.o | *_avx512.cpp.o) ;;
      *) continue ;;
    esac
    found=$((found + 1))
    isa=$(basename "$o" .cpp.o)
    isa=${isa##*_}
    # defined, non-local functions: T (strong), W (weak), i (indirect); data (D, B, R, V, u) is ISA-independent
    bad=$(nm -C --defined-only "$o" | awk -v ns="comanip::batch::$isa::" '
      ($2 == "W" || $2 == "i") && index($0, "std::experimental::parallelism_v2::") && index($0, "_MachineFlagsTemplate<") { next }
      $2 == "W" || $2 == "i" { print; next }
      $2 == "T" { name = $0; sub(/^[0-9a-f]+ T /, "", name); if (index(name, ns) != 1) print }')
    if [[ -n "$bad" ]]; then
      echo "$o: symbols other code could share:" >&2
      echo "$bad" >&2
      status=1
    fi
  done
done
if [[ $found -eq 0 ]]; then
  echo "check-lane-symbols: no lane objects among the arguments" >&2
  exit 1
fi
exit $status
