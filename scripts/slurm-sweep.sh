#!/usr/bin/env bash
# Runs one `cats sweep` on a Slurm cluster: an `sbatch --array` job with one shard per task
# (cats sweep --shard K/N) and a merge job that starts when every shard has ended (afterany) and
# writes the result one machine would (cats merge). docs/slurm.md.
#
# Usage: scripts/slurm-sweep.sh --shards N --out DIR [options] -- SCENARIO [cats sweep options]
#   --shards N         number of shards, one array task each (1 … 1000000)
#   --out DIR          on a filesystem every node sees: the result lands in DIR/sweep, the shards in
#                      DIR/shards/K, the jobs' logs in DIR/logs
#   --cats PATH        the cats executable (default: $CATS, else `cats` on PATH, else build/cats here)
#   --partition P      sbatch --partition, of both jobs
#   --time T           time limit of each shard (sbatch --time, e.g. 02:00:00)
#   --merge-time T     time limit of the merge (default 01:00:00)
#   --cpus C           CPUs of each shard (sbatch --cpus-per-task; cats sweep --jobs C; default 1)
#   --max-parallel M   at most M shards running at once (--array=1-N%M)
#   --sbatch ARG       one more sbatch argument for both jobs, e.g. --sbatch=--account=tbm (repeatable)
#   --rerun K[,K…]     submit only these shards again (same DIR, same sweep) and a new merge
#   --dry-run          print the sbatch command lines instead of running them
# The sweep options after -- are cats sweep's, without --out, --shard and --jobs (set here).
# Prints the two job ids; DIR/jobs records them. No argument reaches a shell: the jobs read the
# command from DIR/sweep-args (NUL-separated) and run it as an argument vector.
set -euo pipefail

die() { echo "slurm-sweep.sh: $*" >&2; exit 2; }

# Inside a job: `slurm-sweep.sh --run-shard DIR` or `--run-merge DIR` (what sbatch runs).
run_job() {
  local mode="$1" dir="$2" cats n args=()
  cats="$(cat "$dir/cats-path")"
  n="$(cat "$dir/shard-count")"
  if [ "$mode" = --run-shard ]; then
    local k="${SLURM_ARRAY_TASK_ID:?not an array task}"
    mapfile -d '' args < "$dir/sweep-args"
    exec "$cats" sweep "${args[@]}" --shard "$k/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$dir/shards/$k"
  fi
  local shards=()
  for ((k = 1; k <= n; ++k)); do shards+=("$dir/shards/$k"); done
  exec "$cats" merge "${shards[@]}" --out "$dir/sweep"
}
if [ "${1:-}" = --run-shard ] || [ "${1:-}" = --run-merge ]; then
  [ $# -eq 2 ] || die "$1 DIR"
  run_job "$1" "$2"
fi

shards="" out="" cats="${CATS:-}" partition="" time_limit="" merge_time="01:00:00" cpus=1 max_parallel=""
rerun="" dry_run=0 extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --shards) shards="${2:?}"; shift 2 ;;
    --out) out="${2:?}"; shift 2 ;;
    --cats) cats="${2:?}"; shift 2 ;;
    --partition) partition="${2:?}"; shift 2 ;;
    --time) time_limit="${2:?}"; shift 2 ;;
    --merge-time) merge_time="${2:?}"; shift 2 ;;
    --cpus) cpus="${2:?}"; shift 2 ;;
    --max-parallel) max_parallel="${2:?}"; shift 2 ;;
    --sbatch) extra+=("${2:?}"); shift 2 ;;
    --sbatch=*) extra+=("${1#--sbatch=}"); shift ;;
    --rerun) rerun="${2:?}"; shift 2 ;;
    --dry-run) dry_run=1; shift ;;
    --) shift; break ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    *) die "unknown option '$1' (the sweep's arguments go after --)" ;;
  esac
done
[ -n "$out" ] || die "--out DIR is required"
[[ "$cpus" =~ ^[1-9][0-9]{0,3}$ ]] || die "--cpus: expected an integer 1 … 9999, got '$cpus'"
[ -z "$max_parallel" ] || [[ "$max_parallel" =~ ^[1-9][0-9]{0,6}$ ]] || die "--max-parallel: expected an integer >= 1"
mkdir -p "$out"
out="$(cd "$out" && pwd)"

if [ -n "$rerun" ]; then  # the sweep of an earlier submission into this DIR
  [ -f "$out/sweep-args" ] && [ -f "$out/shard-count" ] || die "--rerun: $out holds no earlier submission"
  [ $# -eq 0 ] || die "--rerun takes the sweep of $out/sweep-args: give no sweep arguments"
  shards="$(cat "$out/shard-count")"
  [[ "$rerun" =~ ^[1-9][0-9]*(,[1-9][0-9]*)*$ ]] || die "--rerun: expected K or K,K,…, got '$rerun'"
  IFS=, read -r -a ks <<< "$rerun"
  for k in "${ks[@]}"; do ((k <= shards)) || die "--rerun: shard $k of $shards does not exist"; done
  array="$rerun"
else
  [[ "$shards" =~ ^[1-9][0-9]{0,6}$ ]] && ((shards <= 1000000)) || die "--shards: expected an integer 1 … 1000000"
  [ $# -gt 0 ] || die "the sweep's arguments are missing: -- SCENARIO [cats sweep options]"
  for a in "$@"; do
    case "$a" in
      --out|--out=*|--shard|--shard=*|--jobs|--jobs=*) die "give no $a after --: this script sets it" ;;
    esac
  done
  if [ -z "$cats" ]; then cats="$(command -v cats || true)"; fi
  if [ -z "$cats" ] && [ -x "$(dirname "$0")/../build/cats" ]; then cats="$(dirname "$0")/../build/cats"; fi
  [ -n "$cats" ] && [ -x "$cats" ] || die "no cats executable: give --cats PATH or set CATS"
  cats="$(cd "$(dirname "$cats")" && pwd)/$(basename "$cats")"
  if ((dry_run == 0)); then
    mkdir -p "$out/logs" "$out/shards"
    printf '%s\0' "$@" > "$out/sweep-args"
    printf '%s\n' "$cats" > "$out/cats-path"
    printf '%s\n' "$shards" > "$out/shard-count"
  fi
  array="1-$shards"
fi
[ -z "$max_parallel" ] || array="$array%$max_parallel"

self="$(cd "$(dirname "$0")" && pwd)/$(basename "$0")"
common=(--parsable --chdir "$PWD")
[ -z "$partition" ] || common+=(--partition "$partition")
common+=("${extra[@]}")
shard_cmd=(sbatch "${common[@]}" --job-name cats-shard --array "$array" --cpus-per-task "$cpus"
           --output "$out/logs/shard-%a.out")
[ -z "$time_limit" ] || shard_cmd+=(--time "$time_limit")
shard_cmd+=("$self" --run-shard "$out")
if ((dry_run)); then
  printf '%q ' "${shard_cmd[@]}"; echo
  printf '%q ' sbatch "${common[@]}" --job-name cats-merge --dependency "afterany:<shard job>" --kill-on-invalid-dep=yes \
    --time "$merge_time" --output "$out/logs/merge.out" "$self" --run-merge "$out"; echo
  exit 0
fi
shard_job="$("${shard_cmd[@]}")"
shard_job="${shard_job%%;*}"
merge_job="$(sbatch "${common[@]}" --job-name cats-merge --dependency "afterany:$shard_job" --kill-on-invalid-dep=yes \
  --time "$merge_time" --output "$out/logs/merge.out" "$self" --run-merge "$out")"
merge_job="${merge_job%%;*}"
printf 'shards %s (array %s)\nmerge %s\n' "$shard_job" "$array" "$merge_job" >> "$out/jobs"
echo "slurm-sweep.sh: shards: job $shard_job (array $array), logs in $out/logs/shard-K.out"
echo "slurm-sweep.sh: merge: job $merge_job after them; the result lands in $out/sweep (log: $out/logs/merge.out)"
echo "$shard_job $merge_job"
