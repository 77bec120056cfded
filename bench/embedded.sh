#!/usr/bin/env bash
# bench/embedded.sh [BUILD_DIR]: the numbers docs/embedded.md and README give for cats_embedded.
#   1. code size: `size` of pid.o, dobapc.o, adrc.o (each holds the _d and the _f law), gcc -O2
#      for x86-64, and arm-none-eabi-gcc -O2 for a Cortex-M4F and a Cortex-R5 (tests/embedded/freestanding.sh)
#   2. instructions of one step, x86-64 (valgrind's callgrind): the `cats export c` example of
#      paper-plc, compiled with cc -O2, fed the samples of that scenario's 10 s run (10001 steps);
#      callgrind counts inside cats_export_step only and dumps after every call, so each dump is
#      one step: worst and mean over the run
#   3. float against double: max |e| of each, and max |x_float − x_double| over the run, on
#      paper-plc (sampled, 1 ms), paper-plc with ideal sensors and DAC (paper-plc-ideal: the
#      arithmetic alone; quantised sensors turn a 1-LSB flip into another noise path), and
#      paper-rig (run sampled at 1 ms: --set control.mode=sampled)
# Needs valgrind and cc (and gcc-arm-none-eabi for the arm sizes); takes about a minute.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
CATS=$BUILD/cats
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT

echo "## code size (bytes; text = code + constants, no data, no bss)"
bash tests/embedded/freestanding.sh embedded cc c++ | sed "s|$W||; s|/tmp/tmp\.[A-Za-z0-9]*/||"
bash tests/embedded/freestanding.sh embedded cc c++ arm | sed "s|/tmp/tmp\.[A-Za-z0-9]*/||" || true

echo
echo "## instructions per step (callgrind, x86-64, cc -O2; paper-plc, 10001 steps)"
echo "| controller | worst | mean |"
echo "|---|---|---|"
for c in pid dobapc adrc; do
  "$CATS" run scenarios/paper-plc.toml --controller "$c" --out "$W/run-$c" > /dev/null
  awk -F, 'NR > 1 {print $3, $4, $5, $6, $2}' "$W/run-$c/trajectory.csv" > "$W/samples-$c.txt"
  "$CATS" export c scenarios/paper-plc.toml --controller "$c" --out "$W/exp-$c" > /dev/null
  (cd "$W/exp-$c" && cc -std=c99 -O2 -Iinclude -I. src/pid.c src/dobapc.c src/adrc.c cats_export.c example.c -o example -lm)
  mkdir -p "$W/cg-$c"
  valgrind --tool=callgrind --toggle-collect=cats_export_step --dump-after=cats_export_step \
    --callgrind-out-file="$W/cg-$c/out" "$W/exp-$c/example" < "$W/samples-$c.txt" > /dev/null 2> "$W/cg-$c.log"
  cat "$W"/cg-"$c"/out* | awk -v c="$c" '/^summary:|^totals:/ {if ($2 > 0) {n++; s += $2; if ($2 > m) m = $2}}
    END {printf "| %s | %d | %.0f |\n", c, m, s / n}'
done

metric() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }
max_dx() {  # max |x_m| difference of two trajectories
  paste -d, "$1" "$2" | awk -F, -v n="$(head -1 "$1" | tr ',' '\n' | wc -l)" '
    NR == 1 {for (i = 1; i <= n; i++) if ($i == "x_m") k = i; next}
    {d = $k - $(k + n); if (d < 0) d = -d; if (d > m) m = d} END {printf "%.3g", m}'
}
echo
echo "## float against double (max |e| in µm; Δx = max |x_float − x_double| in µm)"
echo "| scenario | controller | max abs e, double | max abs e, float | Δx | spec, double / float |"
echo "|---|---|---|---|---|---|"
IDEAL=(--set sensors.displacement_resolution_m=0.0 --set sensors.displacement_noise_m=0.0
       --set sensors.velocity_noise_mps=0.0 --set sensors.pressure_noise_pa=0.0 --set sensors.pressure_adc_bits=0
       --set control.dac_bits=0)
for sc in paper-plc paper-plc-ideal paper-rig; do
  set_mode=()
  file=$sc
  if [ "$sc" = paper-rig ]; then set_mode=(--set control.mode=\"sampled\" --set control.sample_period_s=1e-3); fi
  if [ "$sc" = paper-plc-ideal ]; then set_mode=("${IDEAL[@]}"); file=paper-plc; fi
  for c in pid dobapc adrc; do
    "$CATS" run "scenarios/$file.toml" --controller "$c" "${set_mode[@]}" --out "$W/$sc-$c-d" > /dev/null || true
    "$CATS" run "scenarios/$file.toml" --controller "$c" "${set_mode[@]}" --set "$c.precision=\"float\"" \
      --out "$W/$sc-$c-f" > /dev/null || true
    ed=$(metric "$W/$sc-$c-d/metrics.json" max_abs_error_m)
    ef=$(metric "$W/$sc-$c-f/metrics.json" max_abs_error_m)
    verdict() { python3 -c "import json,sys; s=json.load(open(sys.argv[1])).get('spec'); print('pass' if s and s['pass'] else ('fail' if s else '-'))" "$1"; }
    spec="$(verdict "$W/$sc-$c-d/metrics.json") / $(verdict "$W/$sc-$c-f/metrics.json")"
    dx=$(max_dx "$W/$sc-$c-d/trajectory.csv" "$W/$sc-$c-f/trajectory.csv")
    awk -v s="$sc" -v c="$c" -v ed="$ed" -v ef="$ef" -v dx="$dx" -v sp="$spec" \
      'BEGIN {printf "| %s | %s | %.4g | %.4g | %.3g | %s |\n", s, c, ed * 1e6, ef * 1e6, dx * 1e6, sp}'
  done
done
