#!/usr/bin/env bash
# A real single-node Slurm on localhost runs scripts/slurm-sweep.sh (docs/slurm.md): munged,
# slurmctld and slurmd from Debian's munge and slurm-wlm, configured in a temporary folder (no
# systemd, nothing written to /etc; SLURM_CONF and the munge socket point there), free ports.
#   1. a 4-shard Monte Carlo sweep and its merge: the merged sweep.csv is `cats sweep --jobs 2`'s
#      row for row (wall time aside), summary.md byte for byte;
#   2. a sweep whose shard 3 runs long: that task is cancelled while it runs (scancel: SIGTERM, as a
#      time limit does), the merge job runs (afterany) and fails naming shard 3/4; the shard is
#      resubmitted alone (--rerun 3) and the new merge gives the one-machine result.
# Every daemon it started is stopped by its process id. Exit 77 (skipped) when the Slurm or munge
# binaries are absent, or when not run as root (slurmd must be).
# Usage: test_slurm_sweep.sh CATS_EXECUTABLE SOURCE_DIR
set -euo pipefail
CATS="$(realpath "$1")"
SRC="$(realpath "$2")"
for b in munged slurmctld slurmd sbatch squeue scontrol scancel sinfo; do
  if ! command -v "$b" > /dev/null && ! [ -x "/usr/sbin/$b" ]; then
    echo "skipped: $b not found (Debian packages slurm-wlm and munge)"
    exit 77
  fi
done
if [ "$(id -u)" -ne 0 ]; then  # slurmd starts each job as its user: it must be root (CI is)
  echo "skipped: slurmd must run as root"
  exit 77
fi
export PATH="$PATH:/usr/sbin"

# shellcheck source=local_cluster.sh
source "$(dirname "$0")/local_cluster.sh"

no_wall() { sed 's/,[^,]*$//' "$1"; }
cd "$T"
SCENARIO="$SRC/scenarios/paper.toml"

# --- 1. a 4-shard Monte Carlo and its merge, against one machine's --jobs 2
MC=("$SCENARIO" --set scenario.duration_s=0.4 --controllers pid,dobapc
    --sample 'plant.inertia_kg_m2=uniform(1.96e6,2.94e6)' --sample 'plant.bulk_modulus_pa=uniform(8e8,1.2e9)'
    --runs 24 --seed 7 --no-figures)
"$CATS" sweep "${MC[@]}" --jobs 2 --out "$T/one" > "$T/one.log" 2>&1 || fail "cats sweep --jobs 2: $(tail -3 "$T/one.log")"
t0=$(date +%s.%N)
read -r shard_job merge_job < <(bash "$SRC/scripts/slurm-sweep.sh" --shards 4 --out "$T/run1" --partition test \
  --time 00:10:00 --cats "$CATS" -- "${MC[@]}" | tail -n 1)
[ "$(wait_done "$merge_job" 120)" = COMPLETED ] || fail "merge job $merge_job: $(cat "$T/run1/logs/merge.out")"
echo "4 shards and merge through Slurm: $(elapsed "$t0") s (jobs $shard_job, $merge_job)"
for k in 1 2 3 4; do
  [ "$(job_state "${shard_job}_$k")" = COMPLETED ] || fail "shard task $k: $(job_state "${shard_job}_$k")"
  [ -f "$T/run1/shards/$k/shard.json" ] || fail "shard $k wrote no shard.json"
done
[ "$(wc -l < "$T/one/sweep.csv")" -eq $((1 + 24 * 2)) ] || fail "the one-machine sweep has $(wc -l < "$T/one/sweep.csv") lines"
diff <(no_wall "$T/one/sweep.csv") <(no_wall "$T/run1/sweep/sweep.csv") > /dev/null ||
  fail "merged sweep.csv differs from --jobs 2: $(diff <(no_wall "$T/one/sweep.csv") <(no_wall "$T/run1/sweep/sweep.csv") | head -5)"
cmp -s "$T/one/summary.md" "$T/run1/sweep/summary.md" || fail "merged summary.md differs"
# Each shard ran its own rows: row i in shard (i mod 4) + 1.
for k in 1 2 3 4; do
  [ "$(($(wc -l < "$T/run1/shards/$k/sweep.csv") - 1))" -eq 12 ] || fail "shard $k has not 12 rows"
done

# --- 2. shard 3 (row 2: 1000 s simulated, seconds of wall time) cancelled while it runs
LONG=("$SCENARIO" --set scenario.duration_s=0.4,0.41,1000,0.42 --controllers pid --no-figures)
read -r shard_job merge_job < <(bash "$SRC/scripts/slurm-sweep.sh" --shards 4 --out "$T/run2" --partition test \
  --cats "$CATS" -- "${LONG[@]}" | tail -n 1)
deadline=$((SECONDS + 60))
until [ "$(job_state "${shard_job}_3")" = RUNNING ]; do
  ((SECONDS < deadline)) || fail "shard 3 never ran: $(squeue 2>&1)"
  sleep 0.1
done
# cats opens its result folder (.3.cats-tmp-…) after its signal handlers are in place, then runs the rows.
for _ in $(seq 100); do compgen -G "$T/run2/shards/.3.cats-tmp-*" > /dev/null && break; sleep 0.05; done
compgen -G "$T/run2/shards/.3.cats-tmp-*" > /dev/null || fail "shard 3 did not start writing"
scancel "${shard_job}_3"
[ "$(wait_done "$merge_job" 60)" = FAILED ] || fail "the merge after a cancelled shard did not fail"
grep -q "shard 3/4 is incomplete" "$T/run2/logs/merge.out" || fail "merge does not name shard 3/4: $(cat "$T/run2/logs/merge.out")"
[ ! -e "$T/run2/sweep" ] || fail "the failed merge wrote $T/run2/sweep"
echo "merge after the cancelled shard: $(grep -m1 'cats: error' "$T/run2/logs/merge.out")"
# Rerun shard 3 alone; the new merge gives what one machine gives.
read -r shard_job merge_job < <(bash "$SRC/scripts/slurm-sweep.sh" --out "$T/run2" --rerun 3 --partition test | tail -n 1)
[ "$(wait_done "$merge_job" 120)" = COMPLETED ] || fail "merge after --rerun 3: $(cat "$T/run2/logs/merge.out")"
"$CATS" sweep "${LONG[@]}" --jobs 2 --out "$T/one2" > "$T/one2.log" 2>&1 || fail "cats sweep --jobs 2 (long)"
diff <(no_wall "$T/one2/sweep.csv") <(no_wall "$T/run2/sweep/sweep.csv") > /dev/null || fail "merged sweep after rerun differs"
echo "all checks passed in $(elapsed "$started") s"
