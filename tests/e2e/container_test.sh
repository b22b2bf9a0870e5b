#!/usr/bin/env bash
# The container path end to end: the image built from Debian packages alone
# (deploy/container/build.sh), a coordinator and two workers in containers on a podman network
# of their own, a sweep submitted from a container, and the database checked from the host: every
# job done, both workers used, every episode equal to the same sweep run embedded on the host.
# Then the systemd units: a container booted with systemd (podman run --systemd=always) with
# both units installed as their comments say; both start, a sweep completes across a
# `systemctl restart mcsweep-coordinator`, and nothing is lost or doubled.
# .ci/run calls it after the test suite (the image build takes minutes). Exit 77 (skipped)
# without podman or mmdebstrap.
#
# usage: container_test.sh path/to/mcsweep SOURCE_DIR
set -euo pipefail
bin=$(readlink -f "$1")
src=$(cd "$2" && pwd)
for tool in podman mmdebstrap; do
  command -v "$tool" > /dev/null || { echo "SKIP: $tool is not installed"; exit 77; }
done
export CONTAINERS_CONF=$src/deploy/container/containers.conf
image=localhost/mcsweep:latest
started=$(date +%s)
# MCSWEEP_PREBUILT (CI sets it to the binary under test) skips the image's build stage.
bash "$src/deploy/container/build.sh" "$image" > /tmp/mcsweep-container-build.log 2>&1 || {
  tail -40 /tmp/mcsweep-container-build.log; exit 1; }
echo "image built in $(( $(date +%s) - started )) s:"
podman image ls --format '{{.Repository}}:{{.Tag}} {{.Size}}' | grep mcsweep

tag=mcsweep-test-$$
data=$(mktemp -d)
chmod 0777 "$data"  # the image's user (65534) writes the database here
cleanup() {
  podman rm -f "$tag-c" "$tag-w1" "$tag-w2" "$tag-systemd" > /dev/null 2>&1 || true
  podman network rm -f "$tag" > /dev/null 2>&1 || true
  rm -rf "$data"
}
trap cleanup EXIT
podman network create "$tag" > /dev/null
podman run -d --name "$tag-c" --network "$tag" -v "$data:/data" "$image" \
  coordinator --db /data/results.db --bind tcp://0.0.0.0:5555 --insecure --heartbeat-ms 200 > /dev/null
address=$(podman inspect -f "{{(index .NetworkSettings.Networks \"$tag\").IPAddress}}" "$tag-c")
[ -n "$address" ] || { echo "no address for the coordinator"; exit 1; }
endpoint=tcp://$address:5555
for w in w1 w2; do
  podman run -d --name "$tag-$w" --network "$tag" "$image" \
    worker --connect "$endpoint" --threads 1 --name "$w" --heartbeat-ms 200 > /dev/null
done
cat > "$data/grid.yaml" <<'YAML'
name: containers
algorithm: qlearning
episodes: 300
seeds: [1, 2]
parameters:
  alpha: [0.25, 0.5, 1.0]
  gamma: 0.9
YAML
id=$(podman run --rm --network "$tag" -v "$data:/data" "$image" \
  submit /data/grid.yaml --coordinator "$endpoint")
[ "$id" = "1" ] || { echo "submit printed '$id'"; podman logs "$tag-c"; exit 1; }

finished=""
for _ in $(seq 1 600); do
  line=$("$bin" status 1 --db "$data/results.db" 2>/dev/null | sed -n 2p || true)
  if printf '%s\n' "$line" | grep -q "1800/1800"; then finished=yes; break; fi
  sleep 0.1
done
[ -n "$finished" ] || { echo "the sweep did not finish: $line"; podman logs "$tag-c"; exit 1; }

# Every job done, by both workers.
"$bin" results 1 --db "$data/results.db" --format csv > "$data/results.csv"
done_jobs=$(awk -F, 'NR > 1 && $0 ~ /,done,/' "$data/results.csv" | wc -l)
[ "$done_jobs" -eq 6 ] || { echo "$done_jobs of 6 jobs done"; cat "$data/results.csv"; exit 1; }
# The logs go to a file first: `podman logs | grep -q` fails under pipefail when grep stops
# reading at its first match and podman dies of SIGPIPE.
for w in w1 w2; do
  podman logs "$tag-$w" > "$data/$w.log" 2>&1
  grep -q "done after 300 episodes" "$data/$w.log" || {
    echo "worker $w ran no job"; cat "$data/$w.log"; exit 1; }
done
# Every episode as the same sweep run embedded on the host gives (wall times aside).
"$bin" run "$data/grid.yaml" --db "$data/host.db" > /dev/null 2>&1
# The wall time left out, found by its header (which parameters come before it varies).
strip() {
  "$bin" export 1 --db "$1" |
    awk -F, -v OFS=, -f "$src/tests/e2e/without_seconds.awk"
}
if ! diff <(strip "$data/results.db") <(strip "$data/host.db") > "$data/diff.txt"; then
  echo "the containers' episodes differ from the host's:"; head -20 "$data/diff.txt"; exit 1
fi
echo "ok: 6 jobs, 1800 episodes from containers equal to the host's, in $(( $(date +%s) - started )) s"

# --- systemd -------------------------------------------------------------------------------
# Tagged by its package list, as build.sh tags its bases: a list that changes makes a new one.
systemd_packages=systemd,systemd-sysv,passwd,libzmq5,libprotobuf32,libspdlog1.10,libfmt9,libsqlite3-0,libyaml-cpp0.7,libcpp-httplib0.11,libssl3,libbrotli1,libonnx1
systemd_base=localhost/mcsweep-systemd-base:$(printf '%s' "$systemd_packages" | sha256sum | cut -c1-12)
if ! podman image exists "$systemd_base"; then
  mmdebstrap --variant=essential --include="$systemd_packages" \
    bookworm "$data/systemd.tar" http://deb.debian.org/debian > "$data/mmdebstrap.log" 2>&1 || {
      tail -20 "$data/mmdebstrap.log"; exit 1; }
  podman import "$data/systemd.tar" "$systemd_base" > /dev/null
  rm -f "$data/systemd.tar"
fi
podman tag "$systemd_base" localhost/mcsweep-systemd-base:latest
podman build -q -f "$src/tests/e2e/systemd_container/Containerfile" -t localhost/mcsweep-systemd:test \
  "$src" > /dev/null
podman run -d --name "$tag-systemd" --systemd=always localhost/mcsweep-systemd:test > /dev/null
in_box() { podman exec "$tag-systemd" "$@"; }
active=""
for _ in $(seq 1 100); do
  if in_box systemctl is-active --quiet mcsweep-coordinator mcsweep-worker@127.0.0.1 2> /dev/null; then
    active=yes; break
  fi
  sleep 0.1
done
[ -n "$active" ] || { in_box systemctl status mcsweep-coordinator mcsweep-worker@127.0.0.1 --no-pager || true
  in_box journalctl --no-pager | tail -30; exit 1; }
echo "systemd: both units active"
# Jobs of a second or so (a random policy), so the restart comes mid-sweep.
in_box sh -c 'printf "name: boxed\nalgorithm: qlearning\nepisodes: 2000\nseeds: [1, 2, 3]\nparameters:\n  policy: random\n  alpha: [0.1, 0.5]\n" > /root/boxed.yaml'
id=$(in_box mcsweep submit /root/boxed.yaml --coordinator tcp://127.0.0.1:5555 2> /dev/null)
[ "$id" = "1" ] || { echo "submit in the box printed '$id'"; exit 1; }
box_db=/var/lib/mcsweep/results.db
restarted=""
for _ in $(seq 1 300); do
  stored=$(in_box mcsweep status 1 --db "$box_db" 2> /dev/null | awk 'NR == 2 { split($11, e, "/"); print e[1] }')
  if [ "${stored:-0}" -gt 0 ]; then in_box systemctl restart mcsweep-coordinator; restarted=yes; break; fi
  sleep 0.1
done
[ -n "$restarted" ] || { echo "no episode stored before the restart"; exit 1; }
finished=""
for _ in $(seq 1 900); do
  if in_box mcsweep status 1 --db "$box_db" 2> /dev/null | sed -n 2p | grep -q "12000/12000"; then
    finished=yes; break
  fi
  sleep 0.1
done
[ -n "$finished" ] || { echo "the sweep did not finish after the restart"; in_box journalctl --no-pager | tail -30; exit 1; }
in_box mcsweep run /root/boxed.yaml --db /root/embedded.db > /dev/null 2>&1
# The wall time left out, found by its header (the parameters before it vary with the sweep: a
# random policy's jobs have no epsilon).
box_strip() {
  in_box mcsweep export 1 --db "$1" |
    awk -F, -v OFS=, -f "$src/tests/e2e/without_seconds.awk"
}
if ! diff <(box_strip "$box_db") <(box_strip /root/embedded.db) > "$data/box-diff.txt"; then
  echo "episodes differ after the restart:"; head -20 "$data/box-diff.txt"; exit 1
fi
restarts=$(in_box journalctl -u mcsweep-coordinator --no-pager | grep -c "listening on tcp://127.0.0.1:5555")
[ "$restarts" -ge 2 ] || { echo "the coordinator did not restart"; exit 1; }
echo "ok: systemd units active; 6 jobs, 12000 episodes across a coordinator restart, equal to an embedded run"

