#!/usr/bin/env bash
# Region-of-attraction study (issue: region of attraction, condition (43), k_delta):
# every sweep behind docs/roa.md, then the tables and PNG slices.
#   studies/roa/run.sh [OUT_DIR] [SAMPLES]     (defaults: out/roa, 8192)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
top=$(cd "$here/../.." && pwd)
out=${1:-out/roa}
n=${2:-8192}
bin="$top/build/bin/comanip"
mkdir -p "$out"
run() {  # tag, then roa arguments
  local tag=$1; shift
  echo "roa study: $tag" >&2
  "$bin" roa --samples "$n" --eps1-deg -85:85 --eps2-deg -85:85 --set integrator.horizon=200 "$@" \
    --out "$out/$tag.csv" 2>/dev/null
}
# 1. Condition (43) against the sampled region, d and k_delta as in the issue,
#    with the arms' sensing (44) and with ideal sensing (the setting of the paper's proof).
for d in 0.2 0.485 1.0 2.0; do
  lo=$(awk "BEGIN{print $d*0.2}"); hi=$(awk "BEGIN{print $d*5}")
  for kd in 1 33; do
    run "d$d-k$kd" --d-hat "$lo:$hi" --set plant.d=$d --set adapt.k_delta=$kd
    run "d$d-k$kd-ideal" --d-hat "$lo:$hi" --set plant.d=$d --set adapt.k_delta=$kd --ideal-sensing
  done
done
# 2. Sensitivity at the paper's parameters (d = 0.485 m, k_delta = 33).
base=(--d-hat 0.097:2.425)
for a in 0.03 0.12; do run "amp$a" "${base[@]}" --set motion.phi_dot.amplitude=$a; done
for w in 0.157079632679 0.628318530718; do run "omega$w" "${base[@]}" --set motion.phi_dot.omega=$w; done
for k in 0.25 2.0; do run "keps$k" "${base[@]}" --set adapt.k_eps=$k; done
for k in 0.0005 0.002; do run "kp$k" "${base[@]}" --set force.k_p=$k; done
for f in -2 -10; do run "fd$f" "${base[@]}" --set force.f_d=$f; done
# 3. Slices on a grid for the figure: (eps1, d_hat) at eps2 = 0 and 30 deg.
for e2 in 0 30; do
  echo "roa study: slice eps2 = $e2" >&2
  "$bin" roa --sampler grid --grid 121,1,121 --eps1-deg -85:85 --eps2-deg $e2:$e2 --d-hat 0.097:2.425 \
    --set integrator.horizon=200 --no-stop-certified --out "$out/slice-eps2-$e2.csv" 2>/dev/null
done
# 4. Two counterexamples to (43) with their trajectories (rows 25 and 595 of the sweeps above).
"$bin" simulate --scenario fig8 --set adapt.k_delta=1 --set initial.eps1_deg=3.34905811585 \
  --set initial.eps2_deg=14.9099889817 --set initial.d_hat=1.5066460107 --out "$out/cex-d0.485-k1.csv"
"$bin" simulate --scenario fig8 --set plant.d=1.0 --set adapt.k_delta=1 --set initial.eps1_deg=57.9681987409 \
  --set initial.eps2_deg=50.9353796067 --set initial.d_hat=4.28304912001 --out "$out/cex-d1.0-k1.csv"
/usr/bin/python3 "$here/report.py" "$out"
