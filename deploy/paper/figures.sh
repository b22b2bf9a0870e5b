#!/usr/bin/env bash
# Runs shipped sweeps with `mcsweep run`, renders each one's report, and screenshots its learning
# curves into docs/ with headless Chromium: the figures the README shows beside the paper's.
#
# usage: deploy/paper/figures.sh [path/to/mcsweep] SWEEP_NAME... (default: the Q-learning ones)
set -euo pipefail
bin=$(readlink -f "${1:-build/client/mcsweep}")
shift || true
sweeps=("$@")
[ ${#sweeps[@]} -gt 0 ] || sweeps=(qlearning-baseline qlearning-alpha qlearning-gamma qlearning-epsilon qlearning-policy)
root=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$root/docs" "$root/out/figures"
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
for name in "${sweeps[@]}"; do
  db="$root/out/figures/$name.db"
  "$bin" run "$root/deploy/sweeps/$name.yaml" --db "$db" > /dev/null
  zoom=()
  case "$name" in qlearning-alpha|qlearning-gamma) zoom=(--zoom-from 500) ;; esac
  "$bin" report 1 --db "$db" --out "$root/out/figures/$name.html" "${zoom[@]}" > /dev/null
  height=560
  [ ${#zoom[@]} -gt 0 ] && height=960
  chromium --headless --no-sandbox --disable-gpu --disable-background-networking \
    --disable-component-update --disable-sync --no-first-run --user-data-dir="$profile" \
    --hide-scrollbars --window-size=960,$height --screenshot="$root/docs/$name.png" \
    "file://$root/out/figures/$name.html" 2> /dev/null
  echo "docs/$name.png"
done
