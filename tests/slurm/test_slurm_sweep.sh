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
# binaries are absent.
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
export PATH="$PATH:/usr/sbin"

T="$(mktemp -d /tmp/cats-slurm.XXXXXX)"
chmod 755 "$T"  # munged wants its socket's folder searchable by every user
PIDS=()
cleanup() {
  local status=$?
  if [ -n "${SLURM_CONF:-}" ] && [ -n "${PIDS[*]:-}" ]; then
    scancel --quiet --user="$(id -un)" 2> /dev/null || true  # only this cluster's jobs: SLURM_CONF is ours
    for _ in $(seq 50); do [ -z "$(squeue -h 2> /dev/null)" ] && break; sleep 0.1; done
  fi
  for ((i = ${#PIDS[@]} - 1; i >= 0; --i)); do kill "${PIDS[i]}" 2> /dev/null || true; done
  for pid in "${PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2> /dev/null || true
  done
  if [ "$status" -ne 0 ]; then
    for f in "$T"/*.log "$T"/run*/logs/*; do [ -f "$f" ] && { echo "--- $f"; tail -n 30 "$f"; }; done
  fi
  rm -rf "$T"
  exit "$status"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

fail() { echo "FAIL: $*" >&2; exit 1; }
started=$(date +%s.%N)
elapsed() { /usr/bin/python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.1f}')" "$1" "$(date +%s.%N)"; }

# --- munge: a fresh key, socket, pid, log and seed files here; -F keeps it in the foreground, so
# that $! is its pid. --force: as root in a temporary folder munged would refuse its permissions.
dd if=/dev/urandom of="$T/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge.key"
munged -F --force --key-file="$T/munge.key" --socket="$T/munge.sock" --pid-file="$T/munged.pid" \
  --log-file="$T/munged.log" --seed-file="$T/munge.seed" > "$T/munged.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 100); do [ -S "$T/munge.sock" ] && break; sleep 0.05; done
[ -S "$T/munge.sock" ] || fail "munged did not create its socket"

# --- slurm.conf: this host as controller and only node, root as SlurmUser, no cgroup plugin, no
# accounting, state and spool here, two free ports.
read -r PORT_CTLD PORT_D < <(/usr/bin/python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
NODE="$(uname -n | cut -d. -f1)"  # the name slurmd finds for itself
CPUS="$(nproc)"
mkdir -p "$T/state" "$T/spool"
cat > "$T/slurm.conf" << EOF
ClusterName=catstest
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$PORT_CTLD
SlurmdPort=$PORT_D
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$T/munge.sock
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
SchedulerParameters=${CATS_SLURM_SCHED:-batch_sched_delay=0}
MpiDefault=none
ReturnToService=2
KillWait=5
MinJobAge=600
InactiveLimit=0
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$CPUS State=UNKNOWN
PartitionName=test Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$T/slurm.conf"
slurmctld -D -i > "$T/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D > "$T/slurmd.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 300); do sinfo -h -o %T 2> /dev/null | grep -qx idle && break; sleep 0.1; done
sinfo -h -o %T | grep -qx idle || fail "the node did not come up: $(sinfo 2>&1)"
echo "cluster up in $(elapsed "$started") s: node $NODE, $CPUS CPUs, ports $PORT_CTLD/$PORT_D"

job_state() { scontrol -o show job "$1" 2> /dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1; }
wait_done() {  # wait_done JOB TIMEOUT_S: until the job has ended; prints its state
  local deadline=$((SECONDS + $2)) s
  while ((SECONDS < deadline)); do
    s="$(job_state "$1")"
    case "$s" in COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY|DEADLINE) echo "$s"; return 0 ;; esac
    sleep 0.2
  done
  fail "job $1 still ${s:-unknown} after $2 s: $(squeue 2>&1)"
}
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
