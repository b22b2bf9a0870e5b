#!/usr/bin/env bash
# Summarises the per-run CSVs that deploy/paper/deep.sh leaves: one line per setting, over its
# seeds: mean reward of the last 100 episodes (mean and range across seeds), the range of the
# 100-episode moving average after episode 1,000 (DQN) or 500 (A2C), the share of the last 100
# episodes that reached the goal, how many seeds got stuck doing nothing, and wall time per run.
set -euo pipefail
out=${1:-out/paper}
echo "| setting | last 100 episodes: mean reward (range over seeds) | moving average (100) after convergence, min to max | reached goal (last 100) | seeds stuck doing nothing | wall time per run |"
echo "| --- | --- | --- | --- | --- | --- |"
for setting in $(ls "$out"/*.csv | sed -E 's/_s[0-9]+\.csv$//' | sort -u); do
  name=$(basename "$setting")
  for csv in "$setting"_s*.csv; do
    awk -F, -v secs="$(cat "${csv%.csv}.time")" -v name="$name" '
      NR == 1 { next }
      { n++; r[n] = $2; g[n] = $4 }
      END {
        from = n > 100 ? n - 99 : 1
        for (i = from; i <= n; i++) { s += r[i]; goal += g[i]; k++ }
        settle = name ~ /^dqn/ ? 1000 : 500
        lo = 1e18; hi = -1e18; w = 0
        for (i = 1; i <= n; i++) {
          w += r[i]; if (i > 100) w -= r[i - 100]
          if (i >= settle + 100) { m = w / 100; if (m < lo) lo = m; if (m > hi) hi = m }
        }
        # Stuck doing nothing: no goal in the last 100 episodes and almost no energy spent.
        stuck = (goal == 0 && s / k > -5) ? 1 : 0
        printf "%f %f %f %f %d %f\n", s / k, lo, hi, goal / k, stuck, secs
      }' "$csv"
  done | awk -v label="$name" '
    { m[NR] = $1; if (NR == 1 || $2 < lo) lo = $2; if (NR == 1 || $3 > hi) hi = $3
      goal += $4; stuck += $5; secs += $6 }
    END {
      a = m[1]; b = m[1]; s = 0
      for (i = 1; i <= NR; i++) { s += m[i]; if (m[i] < a) a = m[i]; if (m[i] > b) b = m[i] }
      printf "| %s | %.1f (%.1f to %.1f) | %.1f to %.1f | %.0f%% | %d of %d | %.0f s |\n",
             label, s / NR, a, b, lo, hi, 100 * goal / NR, stuck, NR, secs / NR
    }'
done
