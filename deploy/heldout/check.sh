#!/usr/bin/env bash
# A recipe checked on seeds no search saw: the sweep file trained with the 20 held-out seeds
# 7001-7020 (its own seeds: replaced), each agent it keeps driven 100 times from the start
# states of seed 9001 (mcsweep evaluate: greedy, or A2C's mean action, at Gymnasium's limits).
# No search, PBT run or choice among results in this repository used these seeds. Prints one
# Markdown row: the file, the median of the 20 agents with its distribution-free 95% interval,
# the mean, the worst agent, the share above TARGET, the env steps trained and the wall time.
#
#   deploy/heldout/check.sh RECIPE.yaml OUT_DIR TARGET
#
# MCSWEEP names the binary (default build/client/mcsweep); THREADS the trainers (default: every
# core). The recipe must be one configuration (no search, no grid) and keep its models.
set -euo pipefail
recipe=${1:?usage: check.sh RECIPE.yaml OUT_DIR TARGET}
out=${2:?usage: check.sh RECIPE.yaml OUT_DIR TARGET}
target=${3:?usage: check.sh RECIPE.yaml OUT_DIR TARGET}
mcsweep=${MCSWEEP:-build/client/mcsweep}
threads=${THREADS:-$(nproc)}
mkdir -p "$out"
base=$(basename "$recipe" .yaml)
file="$out/$base-heldout.yaml" db="$out/$base-heldout.db"
grep -q '^seeds:' "$recipe" || { echo "check.sh: $recipe has no seeds: line" >&2; exit 2; }
sed 's/^seeds: .*/seeds: [7001, 7002, 7003, 7004, 7005, 7006, 7007, 7008, 7009, 7010, 7011, 7012, 7013, 7014, 7015, 7016, 7017, 7018, 7019, 7020]/' \
  "$recipe" > "$file"
rm -f "$db" "$db-wal" "$db-shm"
start=$(date +%s.%N)
"$mcsweep" run "$file" --db "$db" --threads "$threads" > "$out/$base-heldout.log" 2>&1
wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')
steps=$(sqlite3 "$db" "SELECT SUM(steps) FROM episodes")
row=$("$mcsweep" evaluate 1 --db "$db" --seeds 9001 --episodes 100 --above "$target" \
        --threads "$threads" --format csv | sed -n 2p)
IFS=, read -r jobs _ _ mean median _ _ _ _ low high worst above <<<"$row"
[[ "$jobs" == 20 ]] || { echo "check.sh: expected 20 agents of one configuration, got: $row" >&2; exit 1; }
printf '| `%s` | **%.2f** [%.2f, %.2f] | %.2f | %.2f | %.0f%% | %s | %.0f s |\n' "$base" \
  "$median" "$low" "$high" "$mean" "$worst" "$(awk -v a="$above" 'BEGIN { print 100 * a }')" \
  "$(sed ':a;s/\B[0-9]\{3\}\>/,&/;ta' <<<"$steps")" "$wall"
