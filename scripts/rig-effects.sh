#!/usr/bin/env bash
# Switches the virtual test rig's effects on one at a time (all others ideal) on
# scenarios/paper-rig.toml and prints a Markdown table of the metrics for pid and dobapc; then a
# few combinations that show what damps PID against the servo valve's lag (docs/rig.md).
# Usage: bash scripts/rig-effects.sh [CATS_BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
CATS="${1:-build/cats}"
SCENARIO=scenarios/paper-rig.toml
COMPONENTS=(geometry bearing cylinders seals end_stops circuit servo_valve oil load_cylinders sensors)
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT

metrics() {  # label, extra cats arguments...
  local label="$1"; shift
  local row="| $label"
  for c in pid dobapc; do
    local text
    text="$("$CATS" run "$SCENARIO" --controller "$c" --out "$OUT/$c" "$@")"
    local get
    get() { awk -v k="$1" '$1 == k { print $2 }' <<<"$text"; }
    row+=" | $(printf '%.4g' "$(get max_abs_error_m)") | $(printf '%.4g' "$(get max_abs_error_after_0p3s_m)")"
    row+=" | $(printf '%.4g' "$(get rms_error_m)") | $(printf '%.4g' "$(get max_abs_u_v)")"
    row+=" | $(printf '%.4g' "$(get rms_u_v)") | $(printf '%.3g' "$(get saturated_fraction)")"
  done
  echo "$row |"
}

ideal_except() {  # components left real (none: ""): prints --set arguments
  for k in "${COMPONENTS[@]}"; do
    local real=false
    for r in "$@"; do [ "$k" = "$r" ] && real=true; done
    if $real; then echo "--set rig.$k.ideal=false"; else echo "--set rig.$k.ideal=true"; fi
  done
}

real_except() {  # components made ideal, every other one real: prints --set arguments
  for k in "$@"; do echo "--set rig.$k.ideal=true"; done
}

echo "| rig | pid max abs e (m) | pid max abs e after 0.3 s (m) | pid RMS e (m) | pid max abs u (V) | pid RMS u (V) | pid saturated | dobapc max abs e (m) | dobapc max abs e after 0.3 s (m) | dobapc RMS e (m) | dobapc max abs u (V) | dobapc RMS u (V) | dobapc saturated |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
# shellcheck disable=SC2046
metrics "reduced model eq. (7) (paper-rig.toml with plant.model = reduced: cvode at 1e-7)" --set plant.model=reduced
# shellcheck disable=SC2046
metrics "all ideal" $(ideal_except "")
for k in "${COMPONENTS[@]}"; do
  # shellcheck disable=SC2046
  metrics "only $k real" $(ideal_except "$k")
done
# What damps PID on the full rig: the circuit (passive pair, fixed orifice) or the friction?
# shellcheck disable=SC2046
metrics "full rig, seals and bearing ideal" $(real_except seals bearing)
# shellcheck disable=SC2046
metrics "full rig, circuit ideal" $(real_except circuit)
# shellcheck disable=SC2046
metrics "full rig, circuit, seals and bearing ideal" $(real_except circuit seals bearing)
# shellcheck disable=SC2046
metrics "only servo_valve and circuit real" $(ideal_except servo_valve circuit)
# shellcheck disable=SC2046
metrics "only servo_valve, seals and bearing real" $(ideal_except servo_valve seals bearing)
# The circuit's damping is the fixed orifice's (and the passive pair's) flow against pressure:
# shrink the orifice 100-fold and it is gone.
# shellcheck disable=SC2046
metrics "only servo_valve and circuit real, fixed orifice 1/100 (5e-6 m³/s)" $(ideal_except servo_valve circuit) \
  --set rig.circuit.orifice_rated_flow_m3_per_s=5e-6
metrics "full rig (paper-rig.toml)"
metrics "full rig, pressure sensors 500 Pa resolution" --set rig.sensors.pressure_resolution_pa=500
metrics "full rig, servo valve 4WRPH6C4B40L catalog gain" --set rig.servo_valve.catalog=4WRPH6C4B40L
