#!/usr/bin/env bash
# Switches the virtual test rig's effects on one at a time (all others ideal) on
# scenarios/paper-rig.toml and prints a Markdown table of the metrics for pid and dobapc.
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
  done
  echo "$row |"
}

ideal_except() {  # component left real ("" for none): prints --set arguments
  for k in "${COMPONENTS[@]}"; do
    if [ "$k" = "$1" ]; then echo "--set rig.$k.ideal=false"; else echo "--set rig.$k.ideal=true"; fi
  done
}

echo "| rig | pid max abs e (m) | pid max abs e after 0.3 s (m) | pid RMS e (m) | pid max abs u (V) | dobapc max abs e (m) | dobapc max abs e after 0.3 s (m) | dobapc RMS e (m) | dobapc max abs u (V) |"
echo "|---|---|---|---|---|---|---|---|---|"
# shellcheck disable=SC2046
metrics "reduced model eq. (7) (paper-rig.toml with plant.model = reduced: cvode at 1e-7)" --set plant.model=reduced
# shellcheck disable=SC2046
metrics "all ideal" $(ideal_except "")
for k in "${COMPONENTS[@]}"; do
  # shellcheck disable=SC2046
  metrics "only $k real" $(ideal_except "$k")
done
metrics "full rig (paper-rig.toml)"
metrics "full rig, pressure sensors 500 Pa resolution" --set rig.sensors.pressure_resolution_pa=500
metrics "full rig, servo valve 4WRPH6C4B40L catalog gain" --set rig.servo_valve.catalog=4WRPH6C4B40L
