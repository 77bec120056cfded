#!/usr/bin/env bash
# The PLC-rate study of docs/sampling.md: both controllers on scenarios/paper-plc.toml (one sample
# of delay, quantised and noisy sensors, 16-bit DAC), Ts = 0.1 … 5 ms, every discretisation,
# 3 seeds; then the same with ideal sampling, and with the retuned gains. Every sweep also gets
# table.md (scripts/plc-table.awk): max |e| after 0.3 s beside RMS u and the fraction of time at
# ±10 V, rows that saturate more than 1 % of the time marked, and the spec verdict (docs/spec.md).
# Usage: bash scripts/plc-study.sh [BUILD_DIR]   → results/paper-plc/study/*/{sweep.csv,summary.md,table.md,sweep.png,sweep.svg}
set -euo pipefail
cd "$(dirname "$0")/.."
CATS="${1:-build}/cats"
SC=scenarios/paper-plc.toml
OUT=results/paper-plc/study
TS=1e-4,2e-4,5e-4,1e-3,2e-3,5e-3
COMMON=(--seeds 3 --threshold 5e-5 --allow-failures)  # failed runs are part of the study
# Ideal sampling: no delay, ideal sensors and DAC.
IDEAL_SENSORS=(--set control.dac_bits=0 --set sensors.displacement_resolution_m=0 --set sensors.displacement_noise_m=0
               --set sensors.velocity_noise_mps=0 --set sensors.pressure_adc_bits=0 --set sensors.pressure_noise_pa=0)
IDEAL=(--set control.delay_samples=0 "${IDEAL_SENSORS[@]}")
# Retuned gains (docs/sampling.md: one set for every rate, chosen by sweeps at Ts = 5 ms).
DOBAPC_RETUNED=(--set dobapc.lambda=75 --set dobapc.eta1=30 --set dobapc.eta2=6)
PID_RETUNED=(--set pid.kp_v_per_m=1000 --set pid.ki_v_per_m_s=2e5 --set pid.kd_v_s_per_m=0)

run() {
  local name=$1
  shift
  echo "== $name"
  "$CATS" sweep "$SC" --set control.sample_period_s=$TS "$@" "${COMMON[@]}" --out "$OUT/$name" >/dev/null
  awk -f scripts/plc-table.awk "$OUT/$name/sweep.csv" | tee "$OUT/$name/table.md"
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
# Forward-Euler dobapc near where it is lost, ideal sampling without and with one sample of delay.
TS=8e-4,8.4e-4,8.5e-4,9e-4,9.5e-4,1e-3,1.1e-3,1.2e-3,1.22e-3,1.23e-3,1.3e-3
run dobapc-euler-ideal-delay --controllers dobapc --set dobapc.discretisation=euler "${IDEAL_SENSORS[@]}" \
    --set control.delay_samples=0,1
# The same by the sampled loop's linearisation (cats linearize --sampled): the largest |μ| of the
# one-period map about the 5 s operating point other than B̂'s μ = 1, and its frequency (1/(2·Ts):
# the Nyquist rate).
echo "== dobapc-euler-linearised"
mkdir -p "$OUT/dobapc-euler-linearised"
{
  echo "| Ts (s) | delay (samples) | largest \|μ\| | its frequency (Hz) |"
  echo "|---|---|---|---|"
  for delay in 0 1; do
    for ts in 8e-4 8.42e-4 8.43e-4 8.5e-4 9e-4 1e-3 1.2e-3 1.22e-3 1.23e-3 1.3e-3; do
      "$CATS" linearize scenarios/paper.toml --controller dobapc --at 5 --sampled --set control.mode=sampled \
          --set control.sample_period_s="$ts" --set control.delay_samples="$delay" --set dobapc.discretisation=euler |
        awk -v t="$ts" -v d="$delay" '!done && f && NF == 5 && ($3 > 1 + 1e-7 || $3 < 1 - 1e-7) { printf "| %s | %s | %s | %s |\n", t, d, $3, $4; done = 1 }
                                      /\|μ\|/ { f = 1 }'
    done
  done
} | tee "$OUT/dobapc-euler-linearised/table.md"
# Without a velocity sensor: the velocity differentiated from the 1 µm displacement (τ = 2 ms).
TS=1e-4,2e-4,5e-4,1e-3,2e-3,5e-3
run no-velocity-sensor --controllers pid,dobapc --set sensors.velocity_source=differentiated \
    --set sensors.velocity_noise_mps=0 --set sensors.velocity_filter_time_constant_s=0,2e-3,5e-3 "${DOBAPC_RETUNED[@]}" "${PID_RETUNED[@]}"
# Gains scheduled on the sample period (docs/sampling.md): the paper's gains where λ·Ts ≤ 0.375,
# η1·Ts ≤ 0.15, η2·Ts ≤ 0.03, scaled as 1/Ts beyond. One sweep per Ts; the table is gathered here.
echo "== dobapc-scheduled"
mkdir -p "$OUT/dobapc-scheduled"
{
  echo "| Ts (s) | lambda | eta1 | eta2 | max \|e\| after 0.3 s (m), worst of 3 seeds | RMS u (V) | time at ±limit | | spec |"
  echo "|---|---|---|---|---:|---:|---:|---|---|"
  for ts in 1e-3 2e-3 3e-3 4e-3 5e-3 6e-3 8e-3 1e-2; do
    read -r lambda eta1 eta2 < <(awk -v t="$ts" 'function m(a,b){return a<b?a:b} BEGIN{printf "%.6g %.6g %.6g\n", m(250,0.375/t), m(120,0.15/t), m(12,0.03/t)}')
    "$CATS" sweep "$SC" --controllers dobapc --set control.sample_period_s="$ts" --set dobapc.lambda="$lambda" \
        --set dobapc.eta1="$eta1" --set dobapc.eta2="$eta2" "${COMMON[@]}" --out "$OUT/dobapc-scheduled/ts-$ts" >/dev/null
    # The last five cells of the table's one row: max |e|, RMS u, time at ±limit, mark, spec.
    cells=$(awk -f scripts/plc-table.awk "$OUT/dobapc-scheduled/ts-$ts/sweep.csv" |
            awk -F'|' 'NR == 3 { printf "|%s|%s|%s|%s|%s|", $(NF-5), $(NF-4), $(NF-3), $(NF-2), $(NF-1) }')
    echo "| $ts | $lambda | $eta1 | $eta2 $cells"
  done
} | tee "$OUT/dobapc-scheduled/summary.md"
