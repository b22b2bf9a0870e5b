#!/usr/bin/env bash
# Runs a sweep file in full (its scheduler section removed) and under each scheduler, every run
# in embedded mode into a database of its own, and prints one Markdown row per run: env steps
# (the steps of every stored episode), how many times fewer than the full run, wall time, jobs
# done and stopped, the best score among the configurations that ran to the end, and where the
# full run's best 3 configurations ended up. Scores and rankings are mcsweep's own, read from
# `mcsweep results --by-config --format csv`: the sweep's objective, as every view ranks it.
#
#   deploy/schedulers/compare.sh SWEEP.yaml [OUT_DIR] [LABEL='{scheduler mapping}' ...]
#
# Without LABEL arguments: median, successive_halving, hyperband and asha with the first rung at
# a tenth of the episodes (median: grace_episodes and interval a tenth each). MCSWEEP names the
# binary (default build/client/mcsweep); THREADS the trainers (default: every core).
set -euo pipefail
sweep=${1:?usage: compare.sh SWEEP.yaml [OUT_DIR] [LABEL=MAPPING ...]}
out=${2:-out/schedulers}
shift $(( $# >= 2 ? 2 : 1 ))
mcsweep=${MCSWEEP:-build/client/mcsweep}
threads=${THREADS:-$(nproc)}
mkdir -p "$out"
base=$(basename "$sweep" .yaml)
# The file without its scheduler section (the section runs to the end of the file or to the
# next top-level key).
plain=$(awk '/^scheduler:/ { skip = 1; next } skip && /^[^ #]/ { skip = 0 } !skip' "$sweep")
episodes=$(sed -n 's/^episodes: *\([0-9]*\).*/\1/p' <<<"$plain")
[[ -n "$episodes" ]] || { echo "compare.sh: $sweep: needs a top-level episodes:" >&2; exit 2; }
tenth=$(( episodes / 10 ))
variants=("$@")
if (( ${#variants[@]} == 0 )); then
  variants=("median={type: median, grace_episodes: $tenth, interval: $tenth}"
            "successive_halving={type: successive_halving, min_episodes: $tenth}"
            "hyperband={type: hyperband, min_episodes: $tenth}"
            "asha={type: asha, min_episodes: $tenth}")
fi

# run LABEL SCHEDULER: one run; prints its wall time.
run() {
  local label=$1 scheduler=$2 file="$out/$base-$1.yaml" db="$out/$base-$1.db"
  { sed "s/^name: *\(.*\)/name: \1-$label/" <<<"$plain"
    [[ -n "$scheduler" ]] && echo "scheduler: $scheduler"; } > "$file"
  rm -f "$db" "$db-wal" "$db-shm"
  "$mcsweep" run "$file" --db "$db" --threads "$threads" > "$out/$base-$label.out" \
    2> "$out/$base-$label.err"
  sed -n 's/.* episodes stored in \([0-9.]*\) s.*/\1/p' "$out/$base-$label.err" | tail -1
}

q() { sqlite3 -batch -noheader "$1" "$2"; }
# 4079490177 -> 4,079,490,177
thousands() { sed -e ':a' -e 's/\([0-9]\)\([0-9]\{3\}\)\($\|,\)/\1,\2\3/' -e 'ta' <<<"$1"; }

full_db="$out/$base-full.db"
full_time=$(run full "")
full_steps=$(q "$full_db" "SELECT SUM(steps) FROM episodes")
# configs DB: the run's configurations best first, as mcsweep ranks them (CSV).
configs() { "$mcsweep" results 1 --db "$1" --by-config --format csv; }
# summary FULL_CSV RUN_CSV: the best score among the run's finished configurations, then the
# fate in the run of each of the full run's best 3 (configurations matched by their parameters).
summary() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import csv, sys
def rows(path):
    with open(path) as f:
        table = list(csv.reader(f))
    head, body = table[0], table[1:]
    cut = head.index("metric")
    return [(tuple(r[:cut]), dict(zip(head[cut:], r[cut:]))) for r in body]
full, run = rows(sys.argv[1]), dict(rows(sys.argv[2]))
finished = [r for _, r in rows(sys.argv[2]) if r["complete"] == "true" and r["mean"]]
top = "%.4g" % float(finished[0]["mean"]) if finished else "none"
fates = []
for key, _ in full[:3]:
    r = run.get(key)
    fates.append("missing" if r is None else "finished" if r["complete"] == "true"
                 else "stopped at " + r["episodes"])
print(top + "\t" + ", ".join(fates))
PY
}
configs "$full_db" > "$out/$base-full.csv"

echo "| $base | env steps | fewer than full | wall time | jobs by status | best score finished | the full run's best 3 configurations |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
row() {
  local label=$1 db=$2 secs=$3 steps counts top fates
  steps=$(q "$db" "SELECT SUM(steps) FROM episodes")
  # Each status the jobs ended in, with its count, as the store names them ("done 12, stopped 30").
  counts=$(q "$db" "SELECT group_concat(status || ' ' || n, ', ') FROM
    (SELECT status, COUNT(*) AS n FROM jobs GROUP BY status ORDER BY status)")
  configs "$db" > "$db.csv"
  IFS=$'\t' read -r top fates < <(summary "$out/$base-full.csv" "$db.csv")
  printf "| %s | %s | %sx | %s s | %s | %s | %s |\n" "$label" "$(thousands "$steps")" \
    "$(awk -v a="$full_steps" -v b="$steps" 'BEGIN { printf "%.1f", a / b }')" "$secs" \
    "$counts" "$top" "$fates"
}
row "none (full grid)" "$full_db" "$full_time"
for v in "${variants[@]}"; do
  label=${v%%=*}
  secs=$(run "$label" "${v#*=}")
  row "$label" "$out/$base-$label.db" "$secs"
done
