#!/usr/bin/env bash
# The Python example client (deploy/examples/submit_and_query.py) against a real coordinator and
# worker on loopback. usage: python_client_test.sh MCSWEEP_BINARY SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
py=/usr/bin/python3
if ! $py -c 'import zmq, google.protobuf' 2>/dev/null; then
  echo "python3-zmq or python3-protobuf missing (deploy/install-deps.sh installs them)"
  exit 1
fi
tmp=$(mktemp -d)
cleanup() {
  kill "${worker:-}" "${coordinator:-}" 2>/dev/null || true
  wait 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT
protoc --python_out="$tmp" -I "$src/proto" "$src/proto/mcsweep.proto"
"$bin" coordinator --db "$tmp/r.db" --bind 'tcp://127.0.0.1:*' > "$tmp/coord.out" 2> "$tmp/coord.err" &
coordinator=$!
for _ in $(seq 100); do
  endpoint=$(sed -n 's/^listening on //p' "$tmp/coord.out")
  [ -n "$endpoint" ] && break
  sleep 0.05
done
[ -n "$endpoint" ] || { echo "coordinator did not start"; cat "$tmp/coord.err"; exit 1; }
"$bin" worker --connect "$endpoint" --threads 2 2> "$tmp/worker.err" &
worker=$!
cat > "$tmp/sweep.yaml" <<'YAML'
name: python-client
algorithm: qlearning
episodes: 100
seeds: [1, 2]
parameters:
  alpha: [0.25, 0.5]
YAML
out=$(PYTHONPATH="$tmp" timeout 60 $py "$src/deploy/examples/submit_and_query.py" "$endpoint" "$tmp/sweep.yaml" 50)
echo "$out"
echo "$out" | grep -q "^sweep 1 submitted$"
[ "$(echo "$out" | grep -c ' done episodes=100 ')" -eq 4 ]
echo "python client: 1 passed, 0 failed"
