#!/usr/bin/env bash
# The Monte Carlo table of README.md (issue 11): the PLC setting on the virtual rig
# (scenarios/rig-plc.toml: Ts = 1 ms, one sample of delay, the PLC sensor set) with every plant
# value below drawn uniformly within ±20 % of its nominal value, the controllers' models kept at
# the nominal values. RUNS draws (default 2000), the same draws for each controller (common random
# numbers). Prints summary.md's pass rates and the worst runs; writes OUT (default results/mc-rig-plc).
# To fit 2000 runs per controller on two cores each run is 5 s (eq. (28)'s rise before 1 s and one
# whole period of its 0.25 Hz sine) and uses CVODE at 1e-5: on the nominal machine that gives
# max |e| after 0.3 s equal to the scenario's dopri5 at 1e-9 (7, 37 and 140 µm for dobapc, ADRC and
# PID), RMS e within 0.4 %, the same verdicts, with 40-80 % fewer steps.
# Usage: bash scripts/mc-table.sh [cats sweep options]; RUNS=N, OUT=DIR, CATS=path, JOBS=J.
set -euo pipefail
cd "$(dirname "$0")/.."
CATS=${CATS:-build/cats}
OUT=${OUT:-results/mc-rig-plc}
SAMPLES=()  # the Monte Carlo set, one --sample per line of scripts/mc-set.txt
while IFS= read -r line; do
  case "$line" in ''|'#'*) ;; *) SAMPLES+=(--sample "$line") ;; esac
done < scripts/mc-set.txt
start=$(date +%s.%N)
"$CATS" sweep scenarios/rig-plc.toml --controllers "${CONTROLLERS:-pid,adrc,dobapc}" \
  --set scenario.duration_s=5 --set integrator.method=cvode --set integrator.rel_tol=1e-5 --set integrator.abs_tol=1e-5 \
  --runs "${RUNS:-2000}" --seed 1 --jobs "${JOBS:-$(nproc)}" --max-runs 100000 --allow-failures \
  "${SAMPLES[@]}" \
  --out "$OUT" "$@" >/dev/null
end=$(date +%s.%N)
awk -v s="$start" -v e="$end" 'BEGIN { printf "mc-table.sh: %.0f s wall\n", e - s }' | tee "$OUT/wall.txt"
cat "$OUT/summary.md"
