#!/usr/bin/env bash
# Runs shipped sweeps with `mcsweep run`, renders each one's report, and screenshots its learning
# curves into docs/ with headless Chromium: the figures docs/paper.md shows beside the paper's.
#
# usage: deploy/paper/figures.sh [path/to/mcsweep] SWEEP_NAME... (default: all of docs/)
# A sweep already in its database is not run again (`mcsweep run` resumes it), only re-rendered.
set -euo pipefail
bin=$(readlink -f "${1:-build/client/mcsweep}")
shift || true
sweeps=("$@")
# By default every figure in docs/: about an hour on two cores, most of it the A2C grid.
[ ${#sweeps[@]} -gt 0 ] || sweeps=(qlearning-paper qlearning-baseline qlearning-alpha qlearning-gamma
  qlearning-epsilon qlearning-policy dqn-epsilon a2c-beyond a2c-grid)
root=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$root/docs" "$root/out/figures"
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
for name in "${sweeps[@]}"; do
  db="$root/out/figures/$name.db"
  "$bin" run "$root/deploy/sweeps/$name.yaml" --db "$db" > /dev/null
  # What each figure shows: the report's options and how much of the page the screenshot takes.
  options=()
  height=560
  case "$name" in
    qlearning-alpha|qlearning-gamma) options=(--zoom-from 500); height=960 ;;
    qlearning-paper) height=1300 ;;  # the first three of its five facets
    a2c-grid) options=(--facet-by none); height=960 ;;  # nine settings in one plot, and steps
  esac
  "$bin" report 1 --db "$db" --out "$root/out/figures/$name.html" "${options[@]}" > /dev/null
  chromium --headless --no-sandbox --disable-gpu --disable-background-networking \
    --disable-component-update --disable-sync --no-first-run --user-data-dir="$profile" \
    --hide-scrollbars --window-size=960,$height --screenshot="$root/docs/$name.png" \
    "file://$root/out/figures/$name.html" 2> /dev/null
  echo "docs/$name.png"
done
