#!/usr/bin/env bash
# bench/sampled_fingerprints.sh CATS OUTDIR: a fingerprint (sha256 of trajectory.csv, rows) of 24 sampled
# runs (every discretisation of pid, dobapc and adrc; bounds, rate limits; reduced plant and rig) and of
# the three `cats linearize --sampled` outputs. Two binaries whose lists are equal run the sampled laws
# bit for bit alike (docs/embedded.md: how cats_embedded was checked against main).
set -u
CATS=$1; OUT=$2; mkdir -p $OUT
S="$(cd "$(dirname "$0")/.." && pwd)/scenarios"
run() { # name scenario controller sets...
  local name=$1 sc=$2 ctl=$3; shift 3
  local args=(); for s in "$@"; do args+=(--set "$s"); done
  $CATS run $S/$sc --controller $ctl --set scenario.duration_s=3 "${args[@]}" --out $OUT/$name > $OUT/$name.log 2>&1
  echo "$name $(sha256sum $OUT/$name/trajectory.csv 2>/dev/null | cut -c1-16) $(grep -c . $OUT/$name/trajectory.csv 2>/dev/null)"
}
SM=(control.mode=sampled control.sample_period_s=1e-3)
run plc-pid-tustin paper-plc.toml pid
run plc-pid-euler paper-plc.toml pid pid.discretisation=euler
run plc-pid-be paper-plc.toml pid pid.discretisation=backward_euler pid.anti_windup=true
run plc-pid-filt paper-plc.toml pid pid.derivative_source=filtered_difference
run plc-pid-filt0 paper-plc.toml pid pid.derivative_source=filtered_difference pid.derivative_filter_time_constant_s=0 pid.discretisation=euler
run plc-pid-aw paper-plc.toml pid pid.anti_windup=true pid.kp_v_per_m=2e5
run plc-dob-zoh paper-plc.toml dobapc
run plc-dob-euler paper-plc.toml dobapc dobapc.discretisation=euler
run plc-dob-none paper-plc.toml dobapc dobapc.acceleration_source=none scenario.duration_s=0.5
run plc-dob-bounds paper-plc.toml dobapc dobapc.t_min_nm=-1e6 dobapc.t_max_nm=3e6 dobapc.b_min_n_m_s=-1e5 dobapc.b_max_n_m_s=1e5
run plc-dob-rate paper-plc.toml dobapc dobapc.t_hat_rate_limit_nm_per_s=1e6 dobapc.b_hat_rate_limit_n_m_s_per_s=1e6
run plc-adrc-zoh paper-plc.toml adrc
run plc-adrc-euler paper-plc.toml adrc adrc.discretisation=euler
run plc-adrc-spring paper-plc.toml adrc adrc.model_spring_rad_per_s=170
run plc-adrc-ts paper-plc.toml adrc control.sample_period_s=2e-4 adrc.model_spring_rad_per_s=1000
run rigplc-pid rig-plc.toml pid
run rigplc-dob rig-plc.toml dobapc
run rigplc-adrc rig-plc.toml adrc
run rig-pid paper-rig.toml pid "${SM[@]}"
run rig-dob paper-rig.toml dobapc "${SM[@]}"
run rig-adrc paper-rig.toml adrc "${SM[@]}"
run sine-pid sine-tracking.toml pid "${SM[@]}" pid.discretisation=backward_euler
run sine-dob sine-tracking.toml dobapc "${SM[@]}"
run sine-adrc sine-tracking.toml adrc "${SM[@]}"
for c in pid dobapc adrc; do
  $CATS linearize $S/paper-plc.toml --sampled --controller $c > $OUT/lin-$c.txt 2>&1; echo "lin-$c $(sha256sum $OUT/lin-$c.txt | cut -c1-16)"
done
