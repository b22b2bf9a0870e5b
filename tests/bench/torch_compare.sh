#!/usr/bin/env bash
# mcsweep's DQN and A2C training steps against their PyTorch peers (tests/bench/torch_peers.py),
# one thread each, on the same machine: ROUNDS rounds (default 5), each measuring ours and then
# the peers for about a second apiece, so that both see the same moments of a shared machine;
# prints every round's ratio and their median. Installs nothing: without PyTorch (Debian's
# python3-torch) it says so and exits 77.
#
# usage: tests/bench/torch_compare.sh [build/tests/bench/mcsweep_trainer_bench]
set -euo pipefail
bench=${1:-build/tests/bench/mcsweep_trainer_bench}
rounds=${ROUNDS:-5}
here=$(cd "$(dirname "$0")" && pwd)
[ -x "$bench" ] || { echo "torch_compare: no $bench (build the benchmarks first)" >&2; exit 2; }
[[ "$rounds" =~ ^[1-9][0-9]?$ ]] || { echo "torch_compare: ROUNDS must be 1 to 99" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
peers() { OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 /usr/bin/python3 "$here/torch_peers.py" "$@"; }
ours() {
  "$bench" --benchmark_filter='^BM_(Dqn|A2c)TrainStep$' --benchmark_min_time=1 \
    --benchmark_out="$1" --benchmark_out_format=json > /dev/null 2>&1
}
status=0
peers --seconds 0.2 > /dev/null || status=$?
if [ "$status" -eq 77 ]; then
  echo "torch_compare: PyTorch is not installed (apt-get install python3-torch); ours only:"
  ours "$work/ours.json"
  /usr/bin/python3 -c 'import json,sys; [print(b["name"], round(b["items_per_second"]), "steps/s") for b in json.load(open(sys.argv[1]))["benchmarks"]]' "$work/ours.json"
  exit 77
fi
[ "$status" -eq 0 ] || exit "$status"
for r in $(seq "$rounds"); do
  ours "$work/ours$r.json"
  peers --seconds 1 > "$work/peers$r.json"
done
/usr/bin/python3 - "$work" "$rounds" <<'PY'
import json, statistics, sys
work, rounds = sys.argv[1], int(sys.argv[2])
rows = {"DQN": [], "A2C": []}
torch = ""
for r in range(1, rounds + 1):
    ours = {b["name"]: b["items_per_second"]
            for b in json.load(open(f"{work}/ours{r}.json"))["benchmarks"]}
    peers = json.load(open(f"{work}/peers{r}.json"))
    torch = peers["torch"]
    for name, bench, key in (("DQN", "BM_DqnTrainStep", "dqn_steps_per_second"),
                             ("A2C", "BM_A2cTrainStep", "a2c_steps_per_second")):
        rows[name].append((ours[bench], peers[key]))
print(f"PyTorch {torch}, one thread each, {rounds} rounds")
for name, pairs in rows.items():
    ratios = [o / p for o, p in pairs]
    each = ", ".join(f"{x:.1f}" for x in ratios)
    o = statistics.median(o for o, _ in pairs)
    p = statistics.median(p for _, p in pairs)
    print(f"{name} step: mcsweep {o:,.0f}/s, PyTorch {p:,.0f}/s (medians); "
          f"mcsweep / PyTorch {statistics.median(ratios):.1f} (median; rounds {each})")
PY
