#!/usr/bin/env bash
# Wall time of one Monte Carlo on one machine (cats sweep --jobs 2) against the same sweep as N shards
# on a local single-node Slurm (scripts/slurm-sweep.sh, tests/slurm/local_cluster.sh), and what
# Slurm itself costs: the daemons' start-up, and an array of N no-op shards plus its merge job.
# docs/slurm.md quotes its output.
# Usage: bash bench/slurm-sweep.sh [CATS] [RUNS] [SHARDS] [CPUS]   (defaults: build/cats 10000 4 1)
# CPUS: of each shard (slurm-sweep.sh --cpus; cats sweep --jobs). SHARDS=1 CPUS=2 is the one-machine
# sweep as one Slurm job: on a machine shared with other work, the kernel's autogroup gives each
# Slurm job (a session of its own) its own share of the CPUs, so compare Slurm with Slurm there.
# Environment: CATS_SLURM_SCHED (SchedulerParameters; Slurm's own default is batch_sched_delay=3).
set -euo pipefail
SRC="$(cd "$(dirname "$0")/.." && pwd)"
CATS="$(realpath "${1:-$SRC/build/cats}")"
RUNS="${2:-10000}"
N="${3:-4}"
SHARD_CPUS="${4:-1}"
export PATH="$PATH:/usr/sbin"
# shellcheck source=../tests/slurm/local_cluster.sh
source "$SRC/tests/slurm/local_cluster.sh"
up="$(elapsed "$started")"
cd "$T"
MC=("$SRC/scenarios/paper.toml" --controllers dobapc --sample 'plant.inertia_kg_m2=uniform(1.96e6,2.94e6)'
    --sample 'plant.bulk_modulus_pa=uniform(8e8,1.2e9)' --runs "$RUNS" --seed 1 --max-runs "$RUNS" --no-figures)
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg); $(nproc) CPUs; SchedulerParameters=${CATS_SLURM_SCHED:-batch_sched_delay=0}"
echo "cluster start-up (munged, slurmctld, slurmd until the node is idle): $up s"

one_machine() {  # the load of other jobs varies: measured before and after the Slurm run
  t0=$(date +%s.%N)
  "$CATS" sweep "${MC[@]}" --jobs 2 --out "$T/one" > "$T/one.log" 2>&1
  echo "one machine, cats sweep --jobs 2, $RUNS runs: $(elapsed "$t0") s (load now $(cut -d' ' -f1 /proc/loadavg))"
}
one_machine

t0=$(date +%s.%N)
read -r shard_job merge_job < <(bash "$SRC/scripts/slurm-sweep.sh" --shards "$N" --cpus "$SHARD_CPUS" --out "$T/run" --cats "$CATS" \
  -- "${MC[@]}" | tail -n 1)
[ "$(wait_done "$merge_job" 3000)" = COMPLETED ] || fail "merge: $(cat "$T/run/logs/merge.out")"
echo "local Slurm, $N shards of $SHARD_CPUS CPU(s) + merge, submit to merged: $(elapsed "$t0") s (load now $(cut -d' ' -f1 /proc/loadavg))"
diff <(sed 's/,[^,]*$//' "$T/one/sweep.csv") <(sed 's/,[^,]*$//' "$T/run/sweep/sweep.csv") > /dev/null &&
  echo "merged sweep.csv = one machine's, row for row (wall time aside)"
scontrol -o show job "$shard_job" | sed -n 's/.*ArrayTaskId=\([0-9]*\).*StartTime=\([^ ]*\) EndTime=\([^ ]*\).*/  shard \1: \2 → \3/p'
scontrol -o show job "$merge_job" | sed -n 's/.*StartTime=\([^ ]*\) EndTime=\([^ ]*\).*/  merge: \1 → \2/p'

one_machine

# Slurm alone: the same array and merge of jobs that do nothing.
t0=$(date +%s.%N)
j="$(sbatch --parsable --array "1-$N" --output /dev/null --wrap true)"
m="$(sbatch --parsable --dependency "afterany:$j" --output /dev/null --wrap true)"
wait_done "$m" 300 > /dev/null
echo "local Slurm, $N no-op shards + no-op merge, submit to done: $(elapsed "$t0") s"
