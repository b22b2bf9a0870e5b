#!/usr/bin/env bash
# deploy/heldout/check.sh on a tiny Q-learning recipe: the recipe is trained with the 20
# held-out seeds 7001-7020 (its own replaced), every agent is driven 100 times from seed 9001's
# starts, and the row it prints holds the median, its interval, the worst and the share above
# the target of those 20 agents' means as the stored evaluation episodes give them. A recipe
# without a seeds: line is refused with exit 2.
#
#   heldout_check_test.sh MCSWEEP SOURCE_DIR
set -euo pipefail
mcsweep=${1:?usage: heldout_check_test.sh MCSWEEP SOURCE_DIR}
src=${2:?usage: heldout_check_test.sh MCSWEEP SOURCE_DIR}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cat > "$dir/tiny.yaml" <<'YAML'
name: tiny
algorithm: qlearning
episodes: 3000
max_steps: 1000
seeds: [1, 2]
parameters:
  bins: 20
  alpha: 0.3
  epsilon_decay: 0.001
YAML
row=$(MCSWEEP="$mcsweep" THREADS=2 bash "$src/deploy/heldout/check.sh" "$dir/tiny.yaml" "$dir/out" -190)
echo "$row"
db="$dir/out/tiny-heldout.db"
seeds=$(sqlite3 "$db" "SELECT group_concat(seed) FROM (SELECT seed FROM jobs ORDER BY seed)")
[[ "$seeds" == "$(seq -s, 7001 7020)" ]] || fail "trained with seeds $seeds"
# The 20 agents' means over their 100 episodes from seed 9001, as stored.
read -r median low high worst above < <(/usr/bin/python3 - "$db" <<'PY'
import sqlite3, sys
db = sqlite3.connect(sys.argv[1])
rows = db.execute("""SELECT AVG(x.total_reward), COUNT(*), MIN(x.seed), MAX(x.seed)
                     FROM evaluations e JOIN evaluation_episodes x ON x.evaluation_id = e.id
                     GROUP BY e.job_id""").fetchall()
assert len(rows) == 20, rows
assert all(n == 100 and lo == 9001 and hi == 9001 for _, n, lo, hi in rows), rows
v = sorted(r[0] for r in rows)
print(f"{(v[9] + v[10]) / 2:.2f} {v[5]:.2f} {v[14]:.2f} {v[0]:.2f} "
      f"{100 * sum(x > -190 for x in v) / 20:.0f}%")
PY
)
expected="| \`tiny\` | **$median** [$low, $high] |"
[[ "$row" == "$expected"* ]] || fail "row '$row' does not start '$expected'"
[[ "$row" == *"| $worst | $above |"* ]] || fail "row '$row' lacks '| $worst | $above |'"

grep -v '^seeds:' "$dir/tiny.yaml" > "$dir/noseeds.yaml"
set +e
MCSWEEP="$mcsweep" bash "$src/deploy/heldout/check.sh" "$dir/noseeds.yaml" "$dir/out2" -190 \
  2> "$dir/err"
code=$?
set -e
[[ $code == 2 ]] || fail "a recipe without seeds: exited $code"
grep -q "has no seeds: line" "$dir/err" || fail "no message: $(cat "$dir/err")"
echo "PASS"
