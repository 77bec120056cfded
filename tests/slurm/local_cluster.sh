# Sourced by tests/slurm/test_slurm_sweep.sh and bench/slurm-sweep.sh: starts a single-node Slurm
# on localhost in a fresh temporary folder $T — munged, slurmctld and slurmd of Debian's munge and
# slurm-wlm, no systemd, nothing written to /etc — and exports SLURM_CONF (its slurm.conf; the munge
# socket is AuthInfo there, so sbatch, squeue and scancel need nothing else). On exit the trap cancels
# this cluster's jobs, stops every daemon it started by its process id (PIDS) and removes $T.
# CATS_SLURM_SCHED: slurm.conf's SchedulerParameters (default batch_sched_delay=0: no 3 s wait
# between a job's end and the next batch job's start).
# Defines fail, elapsed START, job_state JOB and wait_done JOB TIMEOUT_S.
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
