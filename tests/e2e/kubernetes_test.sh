#!/usr/bin/env bash
# deploy/kubernetes/ played for real with `podman kube play` (podman 4.3), on the image
# deploy/container/build.sh made: the coordinator's Pod template (its StatefulSet played as a
# Deployment of one) on its volume, the workers' Deployment, the CURVE keys of
# deploy/kubernetes/keys.sh. A sweep submitted from the host with the client key; the workers
# scaled from 1 to 2 mid-sweep; the coordinator's process killed with SIGKILL, which its restart
# policy brings back on the same volume; then every episode as the same sweep run embedded on the
# host gives. What podman 4.3 cannot take is changed by tests/e2e/kube_render.py, and said there.
# .ci/run calls it after the container test. Exit 77 (skipped) without podman or the image.
#
# usage: kubernetes_test.sh path/to/mcsweep SOURCE_DIR
set -euo pipefail
bin=$(readlink -f "$1")
src=$(cd "$2" && pwd)
command -v podman > /dev/null || { echo "SKIP: podman is not installed"; exit 77; }
export CONTAINERS_CONF=$src/deploy/container/containers.conf
podman image exists localhost/mcsweep:latest || { echo "SKIP: no localhost/mcsweep image"; exit 77; }
command -v catatonit > /dev/null || { echo "SKIP: catatonit (podman's pod pause) is not installed"; exit 77; }
started=$(date +%s)
work=$(mktemp -d)
cleanup() {
  for f in workers coordinator; do
    [ -f "$work/$f.yaml" ] && podman kube down "$work/$f.yaml" > /dev/null 2>&1 || true
  done
  # The volumes podman made for the ConfigMaps it was given, and the database's.
  podman volume rm -f mcsweep-data mcsweep-keys mcsweep-worker-key mcsweep-pub > /dev/null 2>&1 ||
    true
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "$1"; podman logs mcsweep-coordinator-pod-0-coordinator 2>&1 | tail -20; exit 1; }
podman volume rm -f mcsweep-data > /dev/null 2>&1 || true

MCSWEEP=$bin bash "$src/deploy/kubernetes/keys.sh" "$work/keys" > /dev/null

# kubectl's own client-side check, where kubectl is here, against an API server that answers
# discovery only (tests/e2e/kube_fake_api.py): every object would be created, and a misspelt kind
# is refused (so the check can fail).
if command -v kubectl > /dev/null; then
  port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  /usr/bin/python3 "$src/tests/e2e/kube_fake_api.py" "$port" > "$work/api.log" 2>&1 &
  api=$!
  for _ in $(seq 1 50); do grep -q ready "$work/api.log" && break; sleep 0.1; done
  dry() { kubectl --server="http://127.0.0.1:$port" apply --dry-run=client --validate=false "$@" 2>&1; }
  out=$(dry -f "$src/deploy/kubernetes/coordinator.yaml" -f "$src/deploy/kubernetes/workers.yaml" \
    -f "$work/keys/keys.yaml" || true)
  created=$(printf '%s\n' "$out" | grep -c "created (dry run)" || true)
  [ "$created" -eq 6 ] || { kill "$api"; echo "kubectl's dry run: $out"; exit 1; }
  sed 's/kind: StatefulSet/kind: StatefullSet/' "$src/deploy/kubernetes/coordinator.yaml" > "$work/bad.yaml"
  bad=$(dry -f "$work/bad.yaml" || true)
  printf '%s\n' "$bad" | grep -q 'no matches for kind "StatefullSet"' || {
    kill "$api"; echo "kubectl took a misspelt kind: $bad"; exit 1; }
  kill "$api"
  echo "kubectl apply --dry-run=client --validate=false: the 6 objects would be created"
else
  echo "no kubectl here: its dry run is skipped"
fi
/usr/bin/python3 "$src/tests/e2e/kube_render.py" "$src" "$work/keys/keys.yaml" "$work"
keys=(--curve-server-key "$work/keys/coordinator.pub" --curve-key "$work/keys/client.key")
podman kube play --configmap "$work/cm-mcsweep-keys.yaml" --configmap "$work/cm-mcsweep-pub.yaml" \
  "$work/coordinator.yaml" > /dev/null
coordinator=mcsweep-coordinator-pod-0-coordinator
address=""
for _ in $(seq 1 100); do
  if podman logs "$coordinator" 2>&1 | grep -q "listening on"; then
    infra=$(podman pod inspect mcsweep-coordinator-pod-0 --format '{{.InfraContainerID}}')
    address=$(podman inspect "$infra" \
      --format '{{(index .NetworkSettings.Networks "podman-default-kube-network").IPAddress}}')
    break
  fi
  sleep 0.1
done
[ -n "$address" ] || fail "the coordinator did not listen"
endpoint=tcp://$address:5555
sed -i "s/@COORDINATOR@/$address/" "$work/workers.yaml"
play_workers() {  # the workers' Deployment with $1 replicas (its pods made again)
  podman kube down "$work/workers.yaml" > /dev/null 2>&1 || true
  sed -i "s/^  replicas: .*/  replicas: $1/" "$work/workers.yaml"
  podman kube play --configmap "$work/cm-mcsweep-worker-key.yaml" \
    --configmap "$work/cm-mcsweep-pub.yaml" "$work/workers.yaml" > /dev/null
}
play_workers 1

cat > "$work/grid.yaml" <<'YAML'
name: kubernetes
algorithm: qlearning
episodes: 1500
seeds: [1, 2]
parameters:
  alpha: [0.1, 0.25, 0.5, 1.0]
YAML
id=$("$bin" submit "$work/grid.yaml" --coordinator "$endpoint" "${keys[@]}")
[ "$id" = "1" ] || fail "submit printed '$id'"
stored() {
  "$bin" status 1 --coordinator "$endpoint" "${keys[@]}" --timeout-ms 2000 2>/dev/null |
    awk 'NR == 2 { split($(NF - 1), e, "/"); print e[1] }'
}
wait_stored() {  # until at least $1 episodes are stored
  for _ in $(seq 1 1200); do
    n=$(stored || true)
    [ -n "$n" ] && [ "$n" -ge "$1" ] && return 0
    sleep 0.1
  done
  fail "fewer than $1 episodes stored"
}
wait_stored 1000
# Scaled from 1 to 2: the Deployment played again with 2 replicas (the first pod's jobs resume).
play_workers 2
podman ps --format '{{.Names}}' | grep -q mcsweep-worker-pod-1-worker || fail "no second worker"
wait_stored 4000
# The coordinator killed: its restart policy (Always) brings it back on the same volume.
kill -9 "$(podman inspect "$coordinator" --format '{{.State.Pid}}')"
restarted=""
for _ in $(seq 1 300); do
  count=$(podman inspect "$coordinator" --format '{{.RestartCount}}' 2>/dev/null || echo 0)
  if [ "$count" -ge 1 ] && [ -n "$(stored || true)" ]; then restarted=yes; break; fi
  sleep 0.1
done
[ -n "$restarted" ] || fail "the coordinator did not come back"
wait_stored 12000
done_jobs() {
  "$bin" status 1 --coordinator "$endpoint" "${keys[@]}" --timeout-ms 2000 2>/dev/null |
    awk 'NR == 2 { print $7 }'
}
for _ in $(seq 1 300); do [ "$(done_jobs || true)" = "8" ] && break; sleep 0.1; done
[ "$(done_jobs || true)" = "8" ] || fail "the sweep's 8 jobs are not all done"

# The database on the coordinator's volume (with its write-ahead log: it is open in WAL mode).
data=$(podman volume inspect mcsweep-data --format '{{.Mountpoint}}')
for suffix in "" -wal -shm; do
  [ -f "$data/results.db$suffix" ] && cp "$data/results.db$suffix" "$work/k8s.db$suffix"
done
"$bin" run "$work/grid.yaml" --db "$work/host.db" > /dev/null 2>&1
strip() {
  "$bin" export 1 --db "$1" |
    awk -F, -v OFS=, -f "$src/tests/e2e/without_seconds.awk"
}
if ! diff <(strip "$work/k8s.db") <(strip "$work/host.db") > "$work/diff.txt"; then
  echo "the pods' episodes differ from the host's:"; head -20 "$work/diff.txt"; exit 1
fi
episodes=$(strip "$work/k8s.db" | tail -n +2 | wc -l)
[ "$episodes" -eq 12000 ] || fail "$episodes episodes stored, not 12000"
echo "ok: 8 jobs, 12000 episodes from pods of deploy/kubernetes/ (workers scaled 1 -> 2, the" \
  "coordinator killed and restarted) equal to the host's, in $(( $(date +%s) - started )) s"
