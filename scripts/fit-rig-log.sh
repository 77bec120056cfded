#!/usr/bin/env bash
# The fit table of README.md (issue 12): the reduced model, eq. (1)-(8), fitted to a log of the
# virtual rig with non-default values and sensor noise. The "machine" is scenarios/rig-plc.toml
# (Ts = 1 ms, one sample of delay; output every sample, so u_v is the held command) under the
# paper's PID, with the rig's oil βe 1.5e9 -> 1.2e9, air 0.2 % -> 0.4 %, the valve's flow gain
# 1.43e-7 -> 1.3e-7, the bearing's viscous friction 1e5 -> 3e5 N m s and J 2.45e6 -> 2.8e6
# (our choices). The log keeps the true x, v, P1 (cats logs the plant's states);
# scripts/add-noise.py adds the sensor noise of paper-plc.toml (0.2 µm, 0.05 bar, 20 µm/s).
# The reduced model (scenarios/paper-plc.toml, Table 1) is fitted on x, P1 and v (the rig's P2
# moves, eq. (7)'s is constant, so it is left out) from βe, kq·kv, J, Ct and B.
# Usage: bash scripts/fit-rig-log.sh [OUT]; CATS=path.
set -euo pipefail
cd "$(dirname "$0")/.."
CATS=${CATS:-build/cats}
OUT=${OUT:-${1:-results/fit-rig-log}}
mkdir -p "$OUT"
"$CATS" run scenarios/rig-plc.toml --controller pid --set rig.oil.bulk_modulus_pa=1.2e9 \
  --set rig.oil.air_fraction=0.004 --set rig.servo_valve.flow_gain_m3_per_s_v_sqrt_pa=1.3e-7 \
  --set rig.bearing.viscous_n_m_s=3e5 --set plant.inertia_kg_m2=2.8e6 --out "$OUT/rig" >/dev/null
/usr/bin/python3 scripts/add-noise.py "$OUT/rig/trajectory.csv" "$OUT/rig-noisy.csv" 1 x_m=2e-7 p1_pa=5e3 v_mps=2e-5
P=(--param plant.bulk_modulus_pa=1e8:3e9 --param plant.valve_gain_m3_per_s_v_sqrt_pa=5e-8:3e-7
   --param plant.inertia_kg_m2=1e6:1e7 --param plant.leakage_m3_per_s_pa=0:1e-10 --param plant.damping_n_m_s=0:1e8)
# B and Ct start inside their ranges (at a bound the bounded coordinates' derivative is zero).
START=(--set plant.damping_n_m_s=1e6 --set plant.leakage_m3_per_s_pa=1e-12)
for log in exact noisy; do
  if [ "$log" = exact ]; then file="$OUT/rig/trajectory.csv"; extra=(); else
    file="$OUT/rig-noisy.csv"; extra=(--initial scenario --scale x_m=2e-7 --scale p1_pa=5e3 --scale v_mps=2e-5); fi
  start=$(date +%s.%N)
  "$CATS" fit "$file" --scenario scenarios/paper-plc.toml "${START[@]}" --outputs x_m,p1_pa,v_mps --load scenario \
    --max-simulations 5000 "${P[@]}" "${extra[@]}" --out "$OUT/fit-$log" | head -3 || true
  awk -v s="$start" -v e="$(date +%s.%N)" -v l="$log" 'BEGIN { printf "fit-rig-log.sh: %s log: %.1f s wall\n", l, e - s }'
  cat "$OUT/fit-$log/fit.md"
done
