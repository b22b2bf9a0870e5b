#!/usr/bin/env bash
# Runs the paper's DQN experiments (baseline; initial epsilon 0.25, 0.5, 0.75, 1.0) and its A2C
# learning-rate grid (actor 1e-4, 5e-5, 1e-5 x critic 5e-3, 8e-4, 5.6e-4), three seeds each, plus
# our A2C setting beyond the paper, with `mcsweep train`, two runs at a time. Leaves one CSV per
# run in OUT (default out/paper) and a `.time` file with its wall seconds, then prints the table
# (deploy/paper/summarize.sh).
#
# usage: deploy/paper/deep.sh [path/to/mcsweep] [OUT]
set -euo pipefail
bin=$(readlink -f "${1:-build/client/mcsweep}")
out=${2:-out/paper}
mkdir -p "$out"
jobs=()
for seed in 1 2 3; do
  for eps in 0.25 0.5 0.75 1.0; do
    jobs+=("dqn_eps${eps}_s${seed} --algo dqn --seed $seed --set epsilon=$eps")
  done
  for alr in 1e-4 5e-5 1e-5; do
    for clr in 5e-3 8e-4 5.6e-4; do
      jobs+=("a2c_a${alr}_c${clr}_s${seed} --algo a2c --seed $seed --set actor_lr=$alr --set critic_lr=$clr")
    done
  done
  jobs+=("a2cplus_s${seed} --algo a2c --seed $seed --set scale_inputs=true --set entropy=0.1 --set clip_actions=true --set max_std=1")
done
run_one() {
  local bin=$1 out=$2 name=$3
  shift 3
  [ -s "$out/$name.csv" ] && return 0
  local start end
  start=$(date +%s.%N)
  "$bin" train "$@" --quiet --out "$out/$name.csv.part"
  end=$(date +%s.%N)
  mv "$out/$name.csv.part" "$out/$name.csv"
  echo "$end - $start" | bc > "$out/$name.time"
}
export -f run_one
printf '%s\n' "${jobs[@]}" | xargs -P 2 -I{} bash -c "run_one $bin $out {}"
bash "$(dirname "$0")/summarize.sh" "$out"
