#!/usr/bin/env bash
# The PLC-rate study of docs/sampling.md: both controllers on scenarios/paper-plc.toml (one sample
# of delay, quantised and noisy sensors, 16-bit DAC), Ts = 0.1 … 5 ms, every discretisation,
# 3 seeds; then the same with ideal sampling, and with the retuned gains.
# Usage: bash scripts/plc-study.sh [BUILD_DIR]   → results/paper-plc/study/*/{sweep.csv,summary.md,sweep.png,sweep.svg}
set -euo pipefail
cd "$(dirname "$0")/.."
CATS="${1:-build}/cats"
SC=scenarios/paper-plc.toml
OUT=results/paper-plc/study
TS=1e-4,2e-4,5e-4,1e-3,2e-3,5e-3
COMMON=(--seeds 3 --threshold 5e-5 --allow-failures)  # failed runs are part of the study
# Ideal sampling: no delay, ideal sensors and DAC.
IDEAL=(--set control.delay_samples=0 --set control.dac_bits=0 --set sensors.displacement_resolution_m=0
       --set sensors.displacement_noise_m=0 --set sensors.velocity_noise_mps=0 --set sensors.pressure_adc_bits=0
       --set sensors.pressure_noise_pa=0)
# Retuned gains (docs/sampling.md: one set for every rate, chosen by sweeps at Ts = 5 ms).
DOBAPC_RETUNED=(--set dobapc.lambda=75 --set dobapc.eta1=30 --set dobapc.eta2=6)
PID_RETUNED=(--set pid.kp_v_per_m=1000 --set pid.ki_v_per_m_s=2e5 --set pid.kd_v_s_per_m=0)

run() {
  local name=$1
  shift
  echo "== $name"
  "$CATS" sweep "$SC" --set control.sample_period_s=$TS "$@" "${COMMON[@]}" --out "$OUT/$name"
}
run dobapc-paper-gains --controllers dobapc --set dobapc.discretisation=euler,zoh
run pid-paper-gains --controllers pid --set pid.discretisation=euler,backward_euler,tustin
run dobapc-ideal-sampling --controllers dobapc --set dobapc.discretisation=euler,zoh "${IDEAL[@]}"
run pid-ideal-sampling --controllers pid --set pid.discretisation=euler,backward_euler,tustin "${IDEAL[@]}"
run dobapc-retuned --controllers dobapc --set dobapc.discretisation=euler,zoh "${DOBAPC_RETUNED[@]}"
run pid-retuned --controllers pid --set pid.discretisation=euler,backward_euler,tustin "${PID_RETUNED[@]}"
# The largest Ts that keeps ±0.05 mm after 0.3 s: a finer grid.
TS=1e-3,1.1e-3,1.2e-3,1.5e-3,2e-3,2.5e-3,3e-3,3.5e-3,4e-3,5e-3,6e-3,8e-3,1e-2
run dobapc-fine --controllers dobapc --set dobapc.discretisation=euler,zoh
run dobapc-retuned-fine --controllers dobapc --set dobapc.discretisation=zoh "${DOBAPC_RETUNED[@]}"
run pid-retuned-fine --controllers pid --set pid.discretisation=tustin "${PID_RETUNED[@]}"
# Without a velocity sensor: the velocity differentiated from the 1 µm displacement (τ = 2 ms).
TS=1e-4,2e-4,5e-4,1e-3,2e-3,5e-3
run no-velocity-sensor --controllers pid,dobapc --set sensors.velocity_source=differentiated \
    --set sensors.velocity_noise_mps=0 --set sensors.velocity_filter_time_constant_s=0,2e-3,5e-3 "${DOBAPC_RETUNED[@]}" "${PID_RETUNED[@]}"
# Gains scheduled on the sample period (docs/sampling.md): the paper's gains where λ·Ts ≤ 0.375,
# η1·Ts ≤ 0.15, η2·Ts ≤ 0.03, scaled as 1/Ts beyond. One sweep per Ts; the table is gathered here.
echo "== dobapc-scheduled"
mkdir -p "$OUT/dobapc-scheduled"
{
  echo "| Ts (s) | lambda | eta1 | eta2 | max abs error after 0.3 s (mm), worst of 3 seeds |"
  echo "|---|---|---|---|---|"
  for ts in 1e-3 2e-3 3e-3 4e-3 5e-3 6e-3 8e-3 1e-2; do
    read -r lambda eta1 eta2 < <(awk -v t="$ts" 'function m(a,b){return a<b?a:b} BEGIN{printf "%.6g %.6g %.6g\n", m(250,0.375/t), m(120,0.15/t), m(12,0.03/t)}')
    value=$("$CATS" sweep "$SC" --controllers dobapc --set control.sample_period_s="$ts" --set dobapc.lambda="$lambda" \
            --set dobapc.eta1="$eta1" --set dobapc.eta2="$eta2" "${COMMON[@]}" --out "$OUT/dobapc-scheduled/ts-$ts" |
            awk -F'|' '/^\| [0-9]/{gsub(/ /,"",$3); print $3}')
    echo "| $ts | $lambda | $eta1 | $eta2 | $value |"
  done
} | tee "$OUT/dobapc-scheduled/summary.md"
