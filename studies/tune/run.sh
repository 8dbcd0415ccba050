#!/usr/bin/env bash
# Gain-tuning study (issue 6, docs/tune.md): every run behind the tables and
# figures, at fixed seeds and budgets, then the report and PNGs from the CSVs.
#   studies/tune/run.sh [OUT_DIR] [BUDGET]      (defaults: out/tune, 200)
#   COMANIP_BIN=build-tune/bin/comanip studies/tune/run.sh   to use another build
# Base case: the built-in fig8 scenario (Section IV: d = 0.485 m, d_hat(0) = 0.7 m,
# phi_dot^d = 0.06 sin(2 pi t / 20) 1/s, k_p = 0.001, f^d = -5 N, 120 s horizon),
# searching k_eps1, k_eps2, k_delta within the default bounds
# (k_eps 0.02..20 1/s, k_delta 1..1000), peak |df_i| <= 5 N, peak speed <= 0.05 m/s,
# start inside the certified set.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/../.." && pwd)
out=${1:-out/tune}
budget=${2:-200}
bin=${COMANIP_BIN:-$top/build/bin/comanip}
mkdir -p "$out"
tune() {  # tag, then tune arguments; the printed summary goes to OUT/TAG.txt
  local tag=$1; shift
  echo "tune study: $tag" >&2
  "$bin" tune --quiet "$@" --out "$out/$tag.csv" > "$out/$tag.txt"
}
# 1. The seven NLopt algorithms at the same budget; stochastic ones at three seeds.
for a in direct-l crs2 isres mlsl bobyqa cobyla sbplx; do
  tune "algo-$a-s1" --algorithm "$a" --max-evals "$budget" --seed 1
done
for a in crs2 isres mlsl; do
  for s in 2 3; do tune "algo-$a-s$s" --algorithm "$a" --max-evals "$budget" --seed "$s" --no-validate; done
done
# Local algorithms with 4 parallel starts (the first at the paper's gains).
for a in bobyqa sbplx; do
  tune "algo-$a-x4" --algorithm "$a" --starts 4 --max-evals "$budget" --seed 1 --no-validate
done
# 2. A binding force limit: peak |df_i| <= 0.04 N (the paper's gains peak at 0.60 N, the nominal optimum at 0.067 N),
#    with native constraints (cobyla) and with the L1 penalty (bobyqa).
for a in cobyla bobyqa; do
  tune "force-$a" --algorithm "$a" --max-df 0.04 --max-evals "$budget" --seed 1
done
point() {  # tag, k_eps1, k_eps2, k_delta, then more arguments
  local tag=$1 a=$2 b=$3 c=$4; shift 4
  tune "$tag" --grid "k_eps1=$a:$a:1" --grid "k_eps2=$b:$b:1" --grid "k_delta=$c:$c:1" --no-validate "$@"
}
best_of() {  # the best gains of a run: k_eps1 k_eps2 k_delta
  awk -F, '$1 == "best" && $2 == "search" { print $3, $4, $5 }' "$out/$1-best.csv"
}
read -r n1 n2 n3 < <(best_of algo-sbplx-s1)  # the nominal optimum
# 3. Robust mode: worst case over true d in 0.2..1.0 m and four d_hat(0)/d ratios
#    (certified starts need d_hat(0) > d/2: ratios 0.6..1.5), and a second set without
#    the certified constraint that includes Fig. 9's ratio 0.2/0.485 = 0.41. The first of
#    the four starts is the nominal optimum, so the robust result is never worse than it.
rd=0.2,0.4,0.6,0.8,1.0
from_nominal=(--set "adapt.k_eps1=$n1" --set "adapt.k_eps2=$n2" --set "adapt.k_delta=$n3")
tune robust "${from_nominal[@]}" --algorithm sbplx --starts 4 --max-evals "$budget" --robust-d "$rd" --robust-ratio 0.6,0.8,1.25,1.5
tune robust-wide "${from_nominal[@]}" --algorithm sbplx --starts 4 --max-evals "$budget" --robust-d "$rd" \
  --robust-ratio 0.41,0.7,1.44,2.0 --no-certified
# The paper's gains and the nominal optimum on the robust sets (one-point grids).
read -r r1 r2 r3 < <(best_of robust)
read -r w1 w2 w3 < <(best_of robust-wide)
point robust-paper 0.5 0.5 33 --robust-d "$rd" --robust-ratio 0.6,0.8,1.25,1.5
point robust-nominal "$n1" "$n2" "$n3" --robust-d "$rd" --robust-ratio 0.6,0.8,1.25,1.5
point robust-wide-paper 0.5 0.5 33 --robust-d "$rd" --robust-ratio 0.41,0.7,1.44,2.0 --no-certified
point robust-wide-nominal "$n1" "$n2" "$n3" --robust-d "$rd" --robust-ratio 0.41,0.7,1.44,2.0 --no-certified
# The robust gains re-validated on the full model and the experiment emulation at Fig. 8 and Fig. 9.
for fig in fig8 fig9; do  # Fig. 9 over the paper's 300 s
  h=120; [ "$fig" = fig9 ] && h=300
  tune "robust-on-$fig" --scenario "$fig" --set integrator.horizon=$h --grid "k_eps1=$r1:$r1:1" --grid "k_eps2=$r2:$r2:1" \
    --grid "k_delta=$r3:$r3:1" --no-certified
  tune "robust-wide-on-$fig" --scenario "$fig" --set integrator.horizon=$h --grid "k_eps1=$w1:$w1:1" --grid "k_eps2=$w2:$w2:1" \
    --grid "k_delta=$w3:$w3:1" --no-certified
done
# 4. The paper's remark: a large k_eps keeps eps small and so slows delta_hat.
#    T_2 and rms eps against k_eps (= k_eps1 = k_eps2) at fixed k_delta.
for kd in 33 100 1000; do
  tune "keps-k$kd" --grid k_eps1=0.01:100:41 --tie-k-eps --set adapt.k_delta=$kd --no-validate
done
# 5. Pareto front of T_2 against peak |df|: a 31 x 31 grid over (k_eps, k_delta).
tune pareto-grid --grid k_eps1=0.02:20:31 --grid k_delta=1:1000:31 --tie-k-eps --no-validate
# 6. Is the k_delta bound what limits T_2? The nominal search with k_delta up to 1e5.
tune wide-kdelta --algorithm sbplx --max-evals "$budget" --bound k_delta=1:100000 --bound k_eps1=0.02:200 \
  --bound k_eps2=0.02:200
# Where the sampled-data emulation stops following the continuous model: k_delta with
# k_eps = 0.052 sqrt(k_delta) (the optimum ratio of the k_eps sweep), re-validated.
for kd in 1000 3000 10000 30000 100000; do
  ke=$(awk "BEGIN{printf \"%.4g\", 0.052*sqrt($kd)}")
  "$bin" tune --quiet --grid "k_eps1=$ke:$ke:1" --grid "k_eps2=$ke:$ke:1" --grid "k_delta=$kd:$kd:1" \
    --no-certified --out "$out/kdelta-$kd.csv" > "$out/kdelta-$kd.txt"
done
/usr/bin/python3 "$here/report.py" "$out"
