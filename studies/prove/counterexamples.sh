#!/usr/bin/env bash
# Counterexamples to (43) against proven fates (issue 15, docs/prove.md §3): at d = 1.0 m,
# k_delta = 1, sensing (44), a sampled sweep (fig8 excitation, as docs/roa.md §1), then a
# small box (±0.1°, ±0.002 m) around each of the first N samples inside (43) that end singular,
# proved with depth 0. A box around a counterexample must never be proven to converge.
#   studies/prove/counterexamples.sh [OUT_DIR] [SAMPLES] [N]   (defaults: out/prove-cex, 512, 20)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/../.." && pwd)
out=${1:-out/prove-cex}
n=${2:-512}
boxes=${3:-20}
bin=${COMANIP:-$top/build/bin/comanip}
mkdir -p "$out"
set_d=(--scenario fig8 --set plant.d=1.0 --set adapt.k_delta=1)
"$bin" roa "${set_d[@]}" --samples "$n" --eps1-deg -85:85 --eps2-deg -85:85 --d-hat 0.2:5 \
  --set integrator.horizon=200 --out "$out/roa.csv" 2>/dev/null
awk -F, -v n="$boxes" '!/^#/ && $1 != "index" && $10 == 1 && $5 == "singular" && c++ < n {print $1, $2, $3, $4}' \
  "$out/roa.csv" |
  while read -r i e1 e2 dh; do
    "$bin" prove "${set_d[@]}" --eps1-deg "$(awk "BEGIN{print $e1-0.1}"):$(awk "BEGIN{print $e1+0.1}")" \
      --eps2-deg "$(awk "BEGIN{print $e2-0.1}"):$(awk "BEGIN{print $e2+0.1}")" \
      --d-hat "$(awk "BEGIN{print $dh-0.002}"):$(awk "BEGIN{print $dh+0.002}")" --depth 0 --horizon 30 \
      --out "$out/box-$i.csv" 2>/dev/null >/dev/null
    echo "$i $e1 $e2 $dh $(grep -v '^#' "$out/box-$i.csv" | tail -1 | cut -d, -f10,11,15)"
  done | tee "$out/fates.txt"
echo "proven to converge: $(awk '$5 ~ /^converges/' "$out/fates.txt" | wc -l) of $(wc -l < "$out/fates.txt")"
