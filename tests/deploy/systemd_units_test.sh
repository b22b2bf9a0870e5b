#!/usr/bin/env bash
# The systemd units of deploy/systemd/, checked as systemd itself reads them: staged in a root
# of their own with the binary where they expect it, `systemd-analyze verify` must say nothing
# (it reports errors on stderr with exit 0), and `systemd-analyze security` must rate each 5 or
# lower. Exit 77 (skipped) without systemd-analyze.
#
# usage: systemd_units_test.sh path/to/mcsweep SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
if ! command -v systemd-analyze > /dev/null || [ ! -d /usr/lib/systemd/system ]; then
  echo "SKIP: systemd-analyze is not installed"
  exit 77
fi
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
mkdir -p "$root/etc/systemd/system" "$root/usr/local/bin" "$root/usr/lib/systemd" "$root/tmp"
chmod 1777 "$root/tmp"
ln -s usr/lib "$root/lib"
cp -r /usr/lib/systemd/system "$root/usr/lib/systemd/"  # the targets the units name
cp "$src"/deploy/systemd/*.service "$root/etc/systemd/system/"
install -m 0755 "$bin" "$root/usr/local/bin/mcsweep"

units=(mcsweep-coordinator.service mcsweep-worker@coordinator-host.service)
out=$(systemd-analyze verify --man=no --generators=no --root="$root" "${units[@]}" 2>&1) || {
  echo "systemd-analyze verify failed:"; echo "$out"; exit 1; }
if [ -n "$out" ]; then
  echo "systemd-analyze verify reported:"; echo "$out"; exit 1
fi
echo "verify: clean"
for unit in "${units[@]}"; do
  report=$(systemd-analyze security --offline=yes --root="$root" "$unit" 2>&1) || true
  line=$(printf '%s\n' "$report" | grep "Overall exposure level")
  echo "$line"
  score=$(printf '%s\n' "$line" | sed -E 's/.*: ([0-9.]+) .*/\1/')
  if ! awk -v s="$score" 'BEGIN { exit !(s <= 5.0) }'; then
    echo "$unit: exposure $score, above 5:"; printf '%s\n' "$report"; exit 1
  fi
done
# The worker's instance is the coordinator's host; its port comes from the environment.
grep -q 'ExecStart=/usr/local/bin/mcsweep worker --connect tcp://%i:${MCSWEEP_PORT}' \
  "$src/deploy/systemd/mcsweep-worker@.service"
echo "ok"
