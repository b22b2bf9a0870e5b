#!/usr/bin/env bash
# mcsweep's DQN and A2C training steps against their PyTorch peers (tests/bench/torch_peers.py),
# one thread each, measured one after the other in the same run on the same machine; prints the
# steps per second of each and the ratios. Installs nothing: without PyTorch (Debian's
# python3-torch) it says so and exits 77.
#
# usage: tests/bench/torch_compare.sh [build/tests/bench/mcsweep_trainer_bench]
set -euo pipefail
bench=${1:-build/tests/bench/mcsweep_trainer_bench}
here=$(cd "$(dirname "$0")" && pwd)
[ -x "$bench" ] || { echo "torch_compare: no $bench (build the benchmarks first)" >&2; exit 2; }
ours=$(mktemp)
trap 'rm -f "$ours"' EXIT
"$bench" --benchmark_filter='^BM_(Dqn|A2c)TrainStep$' --benchmark_min_time=2 \
  --benchmark_out="$ours" --benchmark_out_format=json > /dev/null 2>&1
status=0
peers=$(OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 /usr/bin/python3 "$here/torch_peers.py" --seconds 2) || status=$?
if [ "$status" -eq 77 ]; then
  echo "torch_compare: PyTorch is not installed (apt-get install python3-torch); ours only:"
  /usr/bin/python3 -c 'import json,sys; [print(b["name"], round(b["items_per_second"]), "steps/s") for b in json.load(open(sys.argv[1]))["benchmarks"]]' "$ours"
  exit 77
fi
[ "$status" -eq 0 ] || exit "$status"
/usr/bin/python3 - "$ours" "$peers" <<'PY'
import json, sys
ours = {b["name"]: b["items_per_second"] for b in json.load(open(sys.argv[1]))["benchmarks"]}
peers = json.loads(sys.argv[2])
print(f"PyTorch {peers['torch']}, one thread each")
for name, bench, key in (("DQN", "BM_DqnTrainStep", "dqn_steps_per_second"),
                         ("A2C", "BM_A2cTrainStep", "a2c_steps_per_second")):
    o, p = ours[bench], peers[key]
    print(f"{name} step: mcsweep {o:,.0f}/s, PyTorch {p:,.0f}/s, mcsweep / PyTorch {o / p:.1f}")
PY
