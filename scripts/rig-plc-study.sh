#!/usr/bin/env bash
# The PLC-rate study of docs/sampling.md on the virtual test rig: paper-rig.toml, sampled, one
# sample of delay, 16-bit DAC, the study's sensor noise and pressure ADC on top of the rig's own
# 1 µm displacement sensors. dopri5 at 1e-9 (CVODE restarts at first order every sample).
# Prints (and writes OUT/table.md) max |e| after 0.3 s beside RMS u and the fraction of time at
# ±10 V (scripts/plc-table.awk). Extra arguments go to cats sweep (e.g. --set rig.seals.ideal=true).
# Usage: bash scripts/rig-plc-study.sh [cats sweep options]; OUT=DIR to write elsewhere, TS=T1,T2,... for
# other sample periods (s).
set -euo pipefail
cd "$(dirname "$0")/.."
CATS=${CATS:-build/cats}
"$CATS" sweep scenarios/paper-rig.toml \
  --set control.mode=sampled --set control.delay_samples=1 --set control.dac_bits=16 \
  --set sensors.displacement_noise_m=2e-7 --set sensors.velocity_noise_mps=2e-5 \
  --set sensors.pressure_adc_bits=16 --set sensors.pressure_range_max_pa=4e7 --set sensors.pressure_noise_pa=5e3 \
  --set integrator.method=dopri5 --set integrator.rel_tol=1e-9 --set integrator.abs_tol=1e-9 \
  --set control.sample_period_s="${TS:-1e-4,2e-4,5e-4,1e-3,2e-3,5e-3}" \
  --set dobapc.discretisation=euler,zoh --set pid.discretisation=tustin \
  --controllers pid,dobapc --seeds 2 --threshold 5e-5 --allow-failures --out "${OUT:-results/paper-rig-plc}" "$@" >/dev/null
awk -f scripts/plc-table.awk "${OUT:-results/paper-rig-plc}/sweep.csv" | tee "${OUT:-results/paper-rig-plc}/table.md"
