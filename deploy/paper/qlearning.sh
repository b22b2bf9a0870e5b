#!/usr/bin/env bash
# Reproduces the paper's Q-learning experiments (sections 5 and 6) with `mcsweep train` and prints
# a Markdown table: per setting, over seeds 1-3, the mean reward of the last 1,000 episodes (mean
# and range across seeds), the share of those episodes that reached the goal, the first episode's
# reward, and the wall time of one 5,000-episode run.
#
# usage: deploy/paper/qlearning.sh [path/to/mcsweep] [seeds...]
set -euo pipefail
bin=${1:-build/client/mcsweep}
shift || true
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(1 2 3)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

run() {  # run LABEL --set k=v ...
  local label=$1
  shift
  local stats=()
  for seed in "${seeds[@]}"; do
    local csv="$tmp/run.csv"
    local start end
    start=$(date +%s.%N)
    "$bin" train --algo qlearning --seed "$seed" --quiet --out "$csv" "$@"
    end=$(date +%s.%N)
    stats+=("$(awk -F, -v secs="$(echo "$end - $start" | bc)" '
      NR == 1 { next }
      { n++; r[n] = $2; g[n] = $4 }
      END {
        from = n > 1000 ? n - 999 : 1
        for (i = from; i <= n; i++) { s += r[i]; goal += g[i]; k++ }
        printf "%.1f %.3f %d %.3f\n", s / k, goal / k, r[1], secs
      }' "$csv")")
  done
  printf '%s\n' "${stats[@]}" | awk -v label="$label" '
    { m[NR] = $1; goal += $2; first += $3; secs += $4 }
    END {
      lo = m[1]; hi = m[1]; s = 0
      for (i = 1; i <= NR; i++) { s += m[i]; if (m[i] < lo) lo = m[i]; if (m[i] > hi) hi = m[i] }
      printf "| %s | %.0f (%.0f to %.0f) | %.0f%% | %.0f | %.2f s |\n", label, s / NR, lo, hi,
             100 * goal / NR, first / NR, secs / NR
    }'
}

echo "| setting | last 1,000 episodes: mean reward (range over ${#seeds[@]} seeds) | reached goal | first episode | time per run |"
echo "| --- | --- | --- | --- | --- |"
run "baseline (alpha 0.5, gamma 0.8, epsilon 0.5)"
for a in 0.01 0.25 0.5 0.75 1.0; do run "alpha $a" --set alpha=$a; done
for g in 0.1 0.25 0.5 0.75 0.99 1.0; do run "gamma $g (alpha 0.25)" --set alpha=0.25 --set gamma=$g; done
for e in 0.25 0.5 0.75 1.0; do
  run "epsilon $e (alpha 0.25, gamma 1)" --set alpha=0.25 --set gamma=1 --set epsilon=$e
done
for p in random greedy epsilon_greedy; do
  run "policy $p (alpha 0.25, gamma 1)" --set alpha=0.25 --set gamma=1 --set policy=$p
done
