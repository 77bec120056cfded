#!/usr/bin/env bash
# Measures every target of issue 10 and prints them as one markdown table.
#
#   bench/targets.sh [CATS [CATS_TIME]]     defaults: build/cats, build/bench/cats_time
#   QUICK=1 bench/targets.sh                smaller sweep (10^3 runs) and fewer repeats
#
# CATS is the command to measure (e.g. /work/old/cats-13623c5 for a "before" column); CATS_TIME
# is bench/cats_time for the in-process times (always of the current tree). Needs perf and
# /usr/bin/time (GNU time). The machine's load average is printed first: the figures are only
# comparable on an idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
CATS="${1:-build/cats}"
CATS_TIME="${2:-build/bench/cats_time}"
QUICK="${QUICK:-0}"
for tool in perf /usr/bin/time "$CATS" "$CATS_TIME"; do
  command -v "$tool" >/dev/null || { echo "targets.sh: $tool not found" >&2; exit 2; }
done
REPEAT=20; SWEEP_RUNS=10000; SMALL_SWEEP=400
if [ "$QUICK" = 1 ]; then REPEAT=5; SWEEP_RUNS=1000; SMALL_SWEEP=100; fi
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT

rows=()
row() { rows+=("| $1 | $2 | $3 | $4 |"); }

ms() { awk -v s="$1" 'BEGIN {printf "%.1f ms", s * 1000}'; }
json() { sed -n "s/.*\"$2\": \\([^,}]*\\).*/\\1/p" <<<"$1"; }

echo "targets.sh: $(uname -n), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')" >&2
echo "targets.sh: load average at start: $(cut -d' ' -f1-3 /proc/loadavg)" >&2

for c in pid dobapc; do
  s=$(perf stat -r "$REPEAT" "$CATS" run scenarios/paper.toml --controller "$c" --out "$TMP/run-$c" 2>&1 >/dev/null |
      awk '/seconds time elapsed/ {print $1}')
  row "whole process, \`cats run scenarios/paper.toml --controller $c\` (mean of $REPEAT, perf stat)" "≤ 15 ms" "$(ms "$s")" \
      "$( awk -v s="$s" 'BEGIN {print (s <= 0.015 ? "yes" : "no")}')"
done
s=$(perf stat -r "$REPEAT" "$CATS" run scenarios/paper.toml --set scenario.duration_s=0.001 --out "$TMP/triv" 2>&1 >/dev/null |
    awk '/seconds time elapsed/ {print $1}')
row "trivial run, \`--set scenario.duration_s=0.001\` (mean of $REPEAT)" "(start-up)" "$(ms "$s")" ""

for c in pid dobapc; do
  /usr/bin/time -v "$CATS" run scenarios/paper.toml --controller "$c" --set scenario.duration_s=1000 \
      --out "$TMP/long-$c" >/dev/null 2>"$TMP/time-$c" || true
  rss=$(awk -F: '/Maximum resident set size/ {printf "%.0f", $2 / 1024}' "$TMP/time-$c")
  cpu=$(awk -F: '/User time/ {u = $2} /System time/ {s = $2} END {printf "%.2f", u + s}' "$TMP/time-$c")
  row "1000 s $c run at 1 ms output: peak RSS (/usr/bin/time -v)" "≤ 30 MiB" "$rss MiB" "$([ "$rss" -le 30 ] && echo yes || echo no)"
  row "1000 s $c run at 1 ms output: CPU, user + sys" "≤ 1.5 s" "$cpu s" "$(awk -v c="$cpu" 'BEGIN {print (c <= 1.5 ? "yes" : "no")}')"
  rm -rf "$TMP/long-$c"
done

for c in pid dobapc; do
  j=$("$CATS_TIME" scenarios/paper-rig.toml --controller "$c" --repeat 3)
  best=$(json "$j" best_s)
  f=$(awk -v d="$(json "$j" duration_s)" -v b="$best" 'BEGIN {printf "%.0f", d / b}')
  row "paper-rig.toml $c: real-time factor (duration / in-process run, cats_time best of 3)" "≥ 300×" "${f}×" \
      "$([ "$f" -ge 300 ] && echo yes || echo no)"
done

for c in dobapc pid; do
  j=$("$CATS_TIME" scenarios/paper.toml --controller "$c" --repeat "$REPEAT")
  row "paper.toml $c in-process run_scenario (cats_time best of $REPEAT; $(json "$j" steps) steps, $(json "$j" rhs_calls) RHS calls)" \
      "$([ "$c" = dobapc ] && echo "≤ 1 ms" || echo "")" "$(ms "$(json "$j" best_s)")" \
      "$([ "$c" = dobapc ] && awk -v s="$(json "$j" best_s)" 'BEGIN {print (s <= 0.001 ? "yes" : "no")}')"
done

# Sweeps over scenario.seed = 1 … N: the paper scenario has no noise, so each is the same full run.
sweep() {  # jobs runs -> seconds
  local start end seeds
  seeds=$(seq -s, 1 "$2")
  start=$(date +%s.%N)
  "$CATS" sweep scenarios/paper.toml --controllers dobapc --set "scenario.seed=$seeds" --jobs "$1" --no-figures \
      --out "$TMP/sweep" >/dev/null 2>"$TMP/sweep.err" || { echo "targets.sh: sweep failed:" >&2; cat "$TMP/sweep.err" >&2; exit 1; }
  end=$(date +%s.%N)
  rm -rf "$TMP/sweep"
  awk -v a="$start" -v b="$end" 'BEGIN {printf "%.3f", b - a}'
}
t=$(sweep 2 "$SWEEP_RUNS")
row "sweep of $SWEEP_RUNS runs of paper.toml dobapc, --jobs 2 (whole process)" "≤ 15 s (10^4)" "$t s" \
    "$(awk -v t="$t" -v n="$SWEEP_RUNS" 'BEGIN {print (t * 10000 / n <= 15 ? "yes" : "no")}')"
t1=$(sweep 1 "$SMALL_SWEEP")
t2=$(sweep 2 "$SMALL_SWEEP")
eff=$(awk -v a="$t1" -v b="$t2" 'BEGIN {printf "%.0f", 100 * a / (2 * b)}')
row "parallel efficiency, $SMALL_SWEEP runs: t(--jobs 1) / (2·t(--jobs 2)) = $t1 s / (2·$t2 s)" "≥ 90 %" "$eff %" \
    "$([ "$eff" -ge 90 ] && echo yes || echo no)"

echo "targets.sh: load average at end: $(cut -d' ' -f1-3 /proc/loadavg)" >&2
echo "| target | goal | measured | met |"
echo "|---|---|---|---|"
printf '%s\n' "${rows[@]}"
