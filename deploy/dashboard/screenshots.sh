#!/usr/bin/env bash
# Remakes the dashboard's screenshots in docs/ from real sweeps: the paper's policy experiment
# (its random-policy runs take thousands of steps an episode, so a symlog axis shows what a linear
# one squashes), a small TPE search (its history, importance and parameters), and the paper's DQN
# setting against ours on one set of axes. Needs a build (cmake --build build) and chromium.
# usage: deploy/dashboard/screenshots.sh [BUILD_DIR]   (about 3 minutes on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/../.."
bin="${1:-build}/client/mcsweep"
tmp="$(mktemp -d)"
trap 'kill "${dash:-}" 2>/dev/null || true; rm -rf "$tmp"' EXIT
db="$tmp/shots.db"

"$bin" run deploy/sweeps/qlearning-policy.yaml --db "$db" > /dev/null
cat > "$tmp/search.yaml" <<'YAML'
name: qlearning-tpe-small
algorithm: qlearning
method: tpe
count: 32
seed: 1
episodes: 3000
seeds: [1, 2]
parameters:
  alpha: {log_uniform: [0.01, 1.0]}
  gamma: {uniform: [0.95, 1.0]}
  epsilon: {uniform: [0.1, 1.0]}
  bins: {choice: [10, 20, 40]}
  eval_every: 500
  eval_episodes: 20
tpe: {batch: 8, metric: eval}
YAML
"$bin" run "$tmp/search.yaml" --db "$db" > /dev/null
# The paper's DQN (table 3) and ours (deploy/sweeps/dqn-tuned.yaml), 800 episodes, seeds 1-2.
sed -e 's/^name: .*/name: dqn-paper-800/; s/^episodes: .*/episodes: 800/; s/^seeds: .*/seeds: [1, 2]/' \
  deploy/sweeps/dqn-baseline.yaml > "$tmp/paper.yaml"
sed -e 's/^name: .*/name: dqn-ours-800/; s/^seeds: .*/seeds: [1, 2]/; s/eval_every: .*/eval_every: 0/' \
  deploy/sweeps/dqn-tuned.yaml > "$tmp/ours.yaml"
"$bin" run "$tmp/paper.yaml" --db "$db" > /dev/null
"$bin" run "$tmp/ours.yaml" --db "$db" > /dev/null

"$bin" dashboard --db "$db" --listen 127.0.0.1:0 > "$tmp/dash.out" &
dash=$!
for _ in $(seq 100); do
  url=$(sed -n 's/^dashboard on //p' "$tmp/dash.out")
  [ -n "$url" ] && break
  sleep 0.05
done
[ -n "$url" ] || { echo "the dashboard did not start"; exit 1; }
shot() {  # shot FILE QUERY HEIGHT
  chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --window-size=1400,"$3" \
    --virtual-time-budget=6000 --screenshot="docs/$1" "${url}?$2" 2> /dev/null
  echo "docs/$1"
}
shot dashboard-curves.png "sweep=1&y=symlog" 1000
shot dashboard-search.png "sweep=2" 2300
shot dashboard-compare.png "sweep=3&compare=4&y=symlog" 900
