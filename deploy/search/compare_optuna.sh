#!/bin/sh
# docs/search.md's comparison with Optuna 3.1 for one objective: mcsweep's random search, TPE
# (one proposal at a time, and in batches of 8) and CMA-ES against Optuna's RandomSampler,
# TPESampler and CmaEsSampler, at the same budget and startup, on Branin (2-D), Hartmann-6 (6-D)
# and a log-scaled learning rate with an integer width. Prints the median regret (the best found
# minus the known minimum) over the search seeds, a markdown row per function.
#   usage: deploy/search/compare_optuna.sh [TRIALS=60] [SEEDS=10] [STARTUP=10]
# Needs Debian's python3-optuna (apt-get install python3-optuna) and a configured build/.
set -eu
trials=${1:-60} seeds=${2:-10} startup=${3:-10}
here=$(cd "$(dirname "$0")/../.." && pwd)
cmake -S "$here" -B "$here/build" -DMCSWEEP_BUILD_BENCH=ON >/dev/null
cmake --build "$here/build" --target mcsweep_single_quality -j2 >/dev/null
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$here/build/tests/bench/mcsweep_single_quality" "$trials" "$seeds" "$startup" > "$out/ours.tsv"
/usr/bin/python3 "$here/deploy/search/optuna_single.py" "$trials" "$seeds" "$startup" > "$out/optuna.tsv"
/usr/bin/python3 - "$out/ours.tsv" "$out/optuna.tsv" <<'PY'
import collections, statistics, sys
def medians(path):
    runs = collections.defaultdict(list)
    for line in open(path):
        function, sampler, seed, regret = line.split("\t")
        runs[(function, sampler)].append(float(regret))
    return {k: statistics.median(v) for k, v in runs.items()}
ours, optuna = medians(sys.argv[1]), medians(sys.argv[2])
print("| function | random (ours / Optuna) | TPE ours, 1 at a time | TPE ours, batches of 8 | TPE Optuna | CMA-ES ours / Optuna |")
print("| --- | --- | --- | --- | --- | --- |")
for f in ("branin", "hartmann6", "lr_width"):
    print("| %s | %.4g / %.4g | %.4g | %.4g | %.4g | %.4g / %.4g |" % (
        f, ours[(f, "random")], optuna[(f, "random")], ours[(f, "tpe_1")], ours[(f, "tpe_8")],
        optuna[(f, "tpe")], ours[(f, "cmaes")], optuna[(f, "cmaes")]))
PY
