#!/usr/bin/env bash
# The safety net's table (docs/safety.md): scenarios/paper-plc.toml plus one fault from 2 s to the
# end of the run, for pid, adrc and dobapc, without the net, with [safety] fail_safe = "hold" and
# "zero", and (dobapc) with the T̂ rate limit alone. Prints one markdown row per run.
# Usage: scripts/safety-table.sh [path/to/cats] [work folder]
set -euo pipefail
cats=${1:-build/cats}
work=${2:-$(mktemp -d)}
mkdir -p "$work"
here=$(cd "$(dirname "$0")/.." && pwd)
base="$here/scenarios/paper-plc.toml"

fault_text() {
  case $1 in
    stuck_p1) printf '[[fault]]\nkind = "stuck"\ntarget = "p1"\nstart_s = 2.0\n' ;;
    bias_x) printf '[[fault]]\nkind = "bias"\ntarget = "x"\nstart_s = 2.0\noffset_m = 1e-4\n' ;;
    broken_wire) printf '[[fault]]\nkind = "broken_wire"\nstart_s = 2.0\n' ;;
    stuck_spool) printf '[[fault]]\nkind = "stuck_spool"\nstart_s = 2.0\n' ;;
    spikes_x) printf '[[fault]]\nkind = "spikes"\ntarget = "x"\nstart_s = 2.0\namplitude_m = 1e-3\nrate_hz = 1.0\n' ;;
  esac
}
config_text() {
  case $1 in
    none) ;;
    hold) printf '[safety]\nenabled = true\nfail_safe = "hold"\n' ;;
    zero) printf '[safety]\nenabled = true\nfail_safe = "zero"\n' ;;
    rate_limit) ;;
  esac
}
metric() { python3 -c 'import json,sys; m=json.load(open(sys.argv[1])); v=m.get(sys.argv[2]); print("-" if v is None else v)' "$1" "$2"; }

echo "| fault | controller | net | max \|e\| after onset (mm) | recovery (s) | trip (s) | trip code |"
echo "|---|---|---|---|---|---|---|"
for f in stuck_p1 bias_x spikes_x broken_wire stuck_spool; do
  for c in pid adrc dobapc; do
    for n in none hold zero rate_limit; do
      [[ $n == rate_limit && $c != dobapc ]] && continue
      toml="$work/$f-$c-$n.toml"
      { cat "$base"; echo; fault_text "$f"; config_text "$n"; } > "$toml"
      extra=()
      [[ $n == rate_limit ]] && extra=(--set dobapc.t_hat_rate_limit_nm_per_s=2e6)
      "$cats" run "$toml" --controller "$c" --out "$work/$f-$c-$n" "${extra[@]}" > /dev/null
      m="$work/$f-$c-$n/metrics.json"
      e=$(metric "$m" fault0_max_abs_error_m)
      r=$(metric "$m" fault0_recovery_s)
      ts=$(metric "$m" safety_trip_s)
      code=$(metric "$m" safety_trip_code)
      printf '| %s | %s | %s | %s | %s | %s | %s |\n' "$f" "$c" "$n" \
        "$(python3 -c "import sys; v=sys.argv[1]; print(v if v=='-' else f'{float(v)*1e3:.4f}')" "$e")" \
        "$(python3 -c "import sys; v=sys.argv[1]; print('never' if v=='-' else f'{float(v):.3f}')" "$r")" "$ts" "$code"
    done
  done
done
