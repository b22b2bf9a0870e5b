#!/usr/bin/env bash
# Population-based training measured the way the tuned files were: for each search seed, the PBT
# sweep in embedded mode into a database of its own; its best job (by its last greedy evaluation)
# replayed (mcsweep replay) and that schedule trained again with seeds 101-105; those five agents
# evaluated on seeds 1000-1019, 100 episodes each (mcsweep evaluate). Prints one Markdown row per
# search seed: env steps of the search, its wall time, the best job and its last evaluation, the
# replayed member's own evaluation, and the schedule's five agents' mean [95% interval] and median.
#
#   deploy/pbt/compare.sh PBT_SWEEP.yaml OUT_DIR SEED [SEED ...]
#
# MCSWEEP names the binary (default build/client/mcsweep); THREADS the trainers (default: every
# core).
set -euo pipefail
sweep=${1:?usage: compare.sh PBT_SWEEP.yaml OUT_DIR SEED [SEED ...]}
out=${2:?usage: compare.sh PBT_SWEEP.yaml OUT_DIR SEED [SEED ...]}
shift 2
(( $# > 0 )) || { echo "compare.sh: give at least one search seed" >&2; exit 2; }
mcsweep=${MCSWEEP:-build/client/mcsweep}
threads=${THREADS:-$(nproc)}
mkdir -p "$out"
base=$(basename "$sweep" .yaml)
echo "| search seed | env steps | wall time | best job (last eval) | replayed member, seeds 1000-1019 | schedule with seeds 101-105, seeds 1000-1019: mean [95%] | median |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
for seed in "$@"; do
  file="$out/$base-$seed.yaml" db="$out/$base-$seed.db"
  sed "s/^seed: .*/seed: $seed/; s/^name: *\(.*\)/name: \1-$seed/" "$sweep" > "$file"
  rm -f "$db" "$db-wal" "$db-shm"
  start=$(date +%s.%N)
  "$mcsweep" run "$file" --db "$db" --threads "$threads" > "$out/$base-$seed.log" 2>&1
  wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')
  steps=$(sqlite3 "$db" "SELECT SUM(steps) FROM episodes")
  read -r best eval < <(sqlite3 -separator ' ' "$db" "
    SELECT j.id, (SELECT eval_reward FROM episodes e WHERE e.job_id = j.id AND
                  e.eval_reward IS NOT NULL ORDER BY e.episode DESC LIMIT 1) AS last
    FROM jobs j ORDER BY last DESC, j.id LIMIT 1")
  replay="$out/$base-$seed-replay.yaml"
  "$mcsweep" replay "$best" --db "$db" --out "$replay" > /dev/null
  # The member itself, replayed bit for bit, then its schedule with five new seeds.
  "$mcsweep" run "$replay" --db "$out/$base-$seed-member.db" --threads "$threads" > /dev/null 2>&1
  member=$("$mcsweep" evaluate 1 --db "$out/$base-$seed-member.db" --seeds 1000-1019 \
             --episodes 100 --threads "$threads" --format csv | awk -F, 'NR == 2 { print $4 }')
  schedule="$out/$base-$seed-schedule.yaml"
  sed 's/^seeds: .*/seeds: [101, 102, 103, 104, 105]/; s/^name: *"\(.*\)"$/name: "\1-schedule"/' \
    "$replay" > "$schedule"
  "$mcsweep" run "$schedule" --db "$out/$base-$seed-schedule.db" --threads "$threads" \
    > /dev/null 2>&1
  row=$("$mcsweep" evaluate 1 --db "$out/$base-$seed-schedule.db" --seeds 1000-1019 \
          --episodes 100 --threads "$threads" --format csv | sed -n 2p)
  IFS=, read -r _ _ _ mean median low high _ <<<"$row"
  printf '| %s | %s | %.0f s | %s (%.1f) | %.1f | %.1f [%.1f, %.1f] | %.1f |\n' "$seed" \
    "$(printf "%'d" "$steps")" "$wall" "$best" "$eval" "$member" "$mean" "$low" "$high" "$median"
done
