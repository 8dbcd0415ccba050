#!/usr/bin/env bash
# Tuning that survives the real loop (issue 17, docs/tune.md, sections "What the search
# optimises", "Robust to gain error", "On the emulated loop" and "Recommendation"): every run
# behind those tables and tune-continuity.png, at fixed seeds and budgets.
#   studies/tune/robust.sh [OUT_DIR]        (default out/tune-robust; about 25 min on two busy cores)
#   COMANIP_BIN=build-ci/bin/comanip studies/tune/robust.sh   to use another build
# Base case: the built-in fig8 scenario (d = 0.485 m, d_hat(0) = 0.7 m, 120 s), k_eps1, k_eps2,
# k_delta free. The emulation objective: 1 kHz, 125 Hz low-pass, 0.05 N noise, 8 ms delay,
# 0.5 mm play, 4 noise realisations (seeds 1..4), T_2 and J their worst. Every run prints its
# summary (best gains, T_2, the +-10 % gain margin, the re-validation) to OUT/TAG.txt.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/../.." && pwd)
out=${1:-out/tune-robust}
bin=${COMANIP_BIN:-$top/build/bin/comanip}
mkdir -p "$out"
tune() {  # tag, then tune arguments
  local tag=$1; shift
  echo "tune robust study: $tag" >&2
  "$bin" tune --quiet "$@" --out "$out/$tag.csv" > "$out/$tag.txt"
}
best_of() {  # the best gains of a run: k_eps1 k_eps2 k_delta
  awk -F, '$1 == "best" && $2 == "search" { print $3, $4, $5 }' "$out/$1-best.csv"
}
printed() {  # the same to the 5 digits the summary prints (the starts of docs/tune.md's commands)
  awk '{ printf "%.5g %.5g %.5g\n", $1, $2, $3 }'
}
at() {  # gains k_eps1 k_eps2 k_delta as --set options (the start of a search)
  echo --set "adapt.k_eps1=$1" --set "adapt.k_eps2=$2" --set "adapt.k_delta=$3"
}
point() {  # tag, k_eps1, k_eps2, k_delta, then more arguments: one gain point, margin reported
  local tag=$1 a=$2 b=$3 c=$4; shift 4
  tune "$tag" --grid "k_eps1=$a:$a:1" --grid "k_eps2=$b:$b:1" --grid "k_delta=$c:$c:1" "$@"
}
# 1. The nominal search (docs/tune.md's table, BOBYQA from the paper's gains) and its +-10 % margin.
tune nominal
read -r n1 n2 n3 < <(best_of nominal)
read -r s1 s2 s3 < <(best_of nominal | printed)
# 2. Robust to gain error: the worst case over k_eps1, k_eps2, k_delta x {0.9, 1, 1.1} (27 points),
#    from the paper's gains and from the nominal optimum.
tune margin-paper --margin 0.1 --no-certified
# shellcheck disable=SC2046
tune margin-bobyqa --margin 0.1 --no-certified $(at "$s1" "$s2" "$s3")
# shellcheck disable=SC2046
tune margin-sbplx --margin 0.1 --no-certified --algorithm sbplx $(at "$s1" "$s2" "$s3")
tune margin-sbplx-x4 --margin 0.1 --no-certified --algorithm sbplx --starts 4
# 3. Continuity: T_2, T_soft and the band excursions against k_eps1 = k_eps2 at k_delta = 1000.
tune continuity-wide --grid k_eps1=0.5:5:1501 --tie-k-eps --set adapt.k_delta=1000 --no-certified --no-validate --margin-eval 0
tune continuity --grid k_eps1=1.2:2.2:1001 --tie-k-eps --set adapt.k_delta=1000 --no-certified --no-validate --margin-eval 0
tune continuity-emu --objective emulation --grid k_eps1=1.2:2.2:101 --tie-k-eps --set adapt.k_delta=1000 --no-certified \
  --no-validate --margin-eval 0
# 4. The emulation objective with k_delta up to 1e5 (k_eps up to 200), four algorithms.
wide=(--objective emulation --bound k_delta=1:1e5 --bound k_eps1=0.02:200 --bound k_eps2=0.02:200 --no-certified)
for a in sbplx bobyqa crs2 direct-l; do tune "emu-$a" "${wide[@]}" --algorithm "$a"; done
# The same searches without force noise (--noise-sigma 0, one realisation: the seed changes nothing).
for a in sbplx bobyqa crs2; do tune "emu-$a-quiet" "${wide[@]}" --algorithm "$a" --noise-sigma 0 --realisations 1 --no-validate; done
# Maps over (k_eps1 = k_eps2, k_delta): continuous, emulation without noise, emulation with noise.
map=(--grid k_eps1=0.2:20:21 --tie-k-eps --grid k_delta=30:1e5:15 --no-certified --no-validate --margin-eval 0)
tune map-cont "${map[@]}"
tune map-emu-quiet "${map[@]}" --objective emulation --noise-sigma 0 --realisations 1
tune map-emu "${map[@]}" --objective emulation
# 5. The recommendation: the emulation objective's worst case over the 2^3 gain corners at +-10 %,
#    from the best emulation search, k_delta up to 1e5; then the point on every measure.
read -r e1 e2 e3 < <(best_of emu-bobyqa | printed)  # the lowest J of the four (docs/tune.md)
for a in bobyqa sbplx; do
  # shellcheck disable=SC2046
  tune "recommend-$a" "${wide[@]}" --algorithm "$a" --margin 0.1 --margin-points 2 $(at "$e1" "$e2" "$e3")
done
read -r r1 r2 r3 < <(best_of recommend-bobyqa)  # worst J 10.133 s against SBPLX's 10.135 s
point recommend-continuous "$r1" "$r2" "$r3"                        # certified constraint on: g_certified
point recommend-emulation "$r1" "$r2" "$r3" --objective emulation --no-certified
point nominal-emulation "$n1" "$n2" "$n3" --objective emulation --no-certified
point recommend-emulation-16 "$r1" "$r2" "$r3" --objective emulation --no-certified --realisations 16 --noise-seed 101 --no-validate
point nominal-emulation-16 "$n1" "$n2" "$n3" --objective emulation --no-certified --realisations 16 --noise-seed 101 --no-validate
point recommend-noplay "$r1" "$r2" "$r3" --objective emulation --no-certified --no-play --no-validate
point nominal-noplay "$n1" "$n2" "$n3" --objective emulation --no-certified --no-play --no-validate
point paper-margin 0.5 0.5 33 --no-certified
point paper-emulation 0.5 0.5 33 --objective emulation --no-certified
/usr/bin/python3 "$here/continuity.py" "$out" "$top/docs/figures"
