#!/usr/bin/env bash
# What the service costs over its bare trainers on the main job: the README's first sweep
# (deploy/sweeps/qlearning-paper.yaml, 105 Q-learning jobs of 5,000 episodes) through
# `mcsweep run` (embedded coordinator, worker, SQLite store) against the same 105 runs of
# `mcsweep train` (no database, its CSV to /dev/null) run back to back, as many at once as the
# machine has cores. The two alternate ROUNDS times on the same cores; each round prints both
# wall times and their ratio, and the last line the median ratio.
#
# usage: tests/bench/main_job_overhead.sh path/to/mcsweep [ROUNDS]
set -euo pipefail
bin=$(readlink -f "$1")
rounds=${2:-3}
src=$(cd "$(dirname "$0")/../.." && pwd)
sweep=$src/deploy/sweeps/qlearning-paper.yaml
cores=$(nproc)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The sweep's grid, written out here as `train` arguments (the sweep file's fixed values too).
jobs=$work/jobs.txt
for alpha in 0.01 0.25 0.5 0.75 1.0; do
  for gamma in 0.1 0.25 0.5 0.75 0.8 0.99 1.0; do
    for seed in 1 2 3; do
      echo "--set alpha=$alpha --set gamma=$gamma --seed $seed"
    done
  done
done > "$jobs"
[ "$(wc -l < "$jobs")" -eq 105 ] || { echo "expected 105 jobs" >&2; exit 1; }
grep -q 'alpha: \[0.01, 0.25, 0.5, 0.75, 1.0\]' "$sweep" &&
  grep -q 'gamma: \[0.1, 0.25, 0.5, 0.75, 0.8, 0.99, 1.0\]' "$sweep" ||
  { echo "$sweep no longer has the grid this script writes out" >&2; exit 1; }

# Each side's wall seconds and CPU seconds (user + system, of all its processes).
TIMEFORMAT='%R %U %S'
ratios=()
for ((r = 1; r <= rounds; ++r)); do
  rm -f "$work/run.db"
  { time "$bin" run "$sweep" --db "$work/run.db" --threads "$cores" > /dev/null 2>&1; } 2> "$work/run.t"
  { time xargs -P "$cores" -L 1 -a "$jobs" sh -c 'exec "$0" train --algo qlearning --episodes 5000 \
    --max-steps 25000 --set epsilon=0.5 --set epsilon_decay=0.002 --set epsilon_min=0.01 \
    --set bins=25 "$@" --quiet > /dev/null' "$bin"; } 2> "$work/train.t"
  read -r rw ru rs < "$work/run.t"
  read -r tw tu ts < "$work/train.t"
  ratio=$(awk -v a="$rw" -v b="$tw" 'BEGIN { print a / b }')
  ratios+=("$ratio")
  awk -v r="$r" -v rw="$rw" -v rc="$(awk -v u="$ru" -v s="$rs" 'BEGIN { print u + s }')" \
      -v tw="$tw" -v tc="$(awk -v u="$tu" -v s="$ts" 'BEGIN { print u + s }')" 'BEGIN {
    printf "round %d: run %.1f s wall %.1f s CPU; train x105 %.1f s wall %.1f s CPU; ratio wall %.3f CPU %.3f\n",
      r, rw, rc, tw, tc, rw / tw, rc / tc }'
done
printf 'median wall ratio %.3f over %d rounds\n' \
  "$(printf '%s\n' "${ratios[@]}" | sort -g | awk '{a[NR]=$1} END{print a[int((NR+1)/2)]}')" "$rounds"
