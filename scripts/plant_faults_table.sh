#!/bin/bash
# docs/faults.md's plant-side fault table: each scenario is scenarios/BASE plus one [[fault]]
# table; prints fault0_max_abs_error_m, fault0_recovery_s and the wall time per controller.
# Usage (from the repository root): scripts/plant_faults_table.sh sag leak step ... ; the
# scenarios and outputs go to $WORK (default a new temporary folder).
set -u
CATS=${CATS:-$PWD/build/cats}
S=$PWD/scenarios
WORK=${WORK:-$(mktemp -d)}
cd "$WORK" || exit 1
mk() { name=$1; base=$2; shift 2; { cat $S/$base; printf '\n[[fault]]\n'; printf '%s\n' "$@"; } > $name.toml; }
mk sag paper.toml 'kind = "supply_sag"' 'supply_pressure_pa = 1.5e6' 'ramp_s = 0.2' 'start_s = 2.0' 'duration_s = 1.0'
mk leak paper.toml 'kind = "leakage"' 'factor = 1000' 'start_s = 2.0' 'duration_s = 1.0'
mk step paper.toml 'kind = "load_step"' 'torque_nm = 1e6' 'start_s = 2.0' 'duration_s = 1.0'
mk impacts paper.toml 'kind = "impacts"' 'rate_hz = 5' 'width_s = 0.02' 'amplitude_min_nm = 1e5' 'amplitude_max_nm = 5e5' 'start_s = 2.0' 'duration_s = 1.0'
mk rig_air paper-rig.toml 'kind = "air"' 'air_fraction = 0.05' 'start_s = 2.0' 'duration_s = 1.0'
mk rig_relief_open paper-rig.toml 'kind = "relief_stuck"' 'state = "open"' 'start_s = 2.0' 'duration_s = 1.0'
mk rig_relief_closed paper-rig.toml 'kind = "relief_stuck"' 'state = "closed"' 'start_s = 2.0' 'duration_s = 1.0'
mk rig_spool paper-rig.toml 'kind = "spool_bandwidth"' 'factor = 0.1' 'start_s = 2.0' 'duration_s = 1.0'
mk rig_sag paper-rig.toml 'kind = "supply_sag"' 'supply_pressure_pa = 1.5e6' 'ramp_s = 0.2' 'start_s = 2.0' 'duration_s = 1.0'
for f in "$@"; do for c in pid adrc dobapc; do
  out=out_${f}_$c; rm -rf $out
  /usr/bin/time -f "%e" -o $out.time $CATS run $f.toml --controller $c --out $out >/dev/null 2>$out.err || { echo "$f $c FAILED $(tail -1 $out.err)"; continue; }
  python3 -c "import json,sys;m=json.load(open('$out/metrics.json'));mm=m.get('metrics',m);
def g(k):
  for d in (m, m.get('metrics',{})):
    if isinstance(d,dict) and k in d: return d[k]
  return None
print('$f','$c', g('fault0_max_abs_error_m'), g('fault0_recovery_s'), open('$out.time').read().strip()+' s')"
done; done
