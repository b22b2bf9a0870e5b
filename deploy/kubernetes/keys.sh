#!/usr/bin/env bash
# The CURVE keys of a coordinator, its workers and one client, as the Kubernetes objects the
# manifests mount: the Secrets mcsweep-keys (coordinator.key) and mcsweep-worker-key
# (worker.key), and the ConfigMap mcsweep-pub (the three .pub files; public keys are not
# secret). The keys are made in DIR with `mcsweep keygen` (kept when already there: client.key
# is yours, for submit and results); the objects are written to DIR/keys.yaml.
#
#   deploy/kubernetes/keys.sh DIR && kubectl apply -f DIR/keys.yaml
set -euo pipefail
dir=${1:?usage: keys.sh DIR}
mcsweep=${MCSWEEP:-mcsweep}
mkdir -p "$dir"
cd "$dir"
for name in coordinator worker client; do
  [ -f "$name.key" ] || "$mcsweep" keygen "$name" > /dev/null
done
# Written here rather than by `kubectl create --dry-run=client -o yaml` (the same objects), so
# that no kubectl is needed to make them.
secret() {  # NAME FILE
  printf 'apiVersion: v1\nkind: Secret\nmetadata:\n  name: %s\ntype: Opaque\ndata:\n  %s: %s\n' \
    "$1" "$2" "$(base64 -w0 < "$2")"
}
{
  secret mcsweep-keys coordinator.key
  echo ---
  secret mcsweep-worker-key worker.key
  echo ---
  printf 'apiVersion: v1\nkind: ConfigMap\nmetadata:\n  name: mcsweep-pub\ndata:\n'
  for name in coordinator worker client; do
    printf '  %s.pub: |\n' "$name"
    sed 's/^/    /' "$name.pub"
  done
} > keys.yaml
echo "$dir/keys.yaml: the Secrets mcsweep-keys, mcsweep-worker-key and the ConfigMap mcsweep-pub"
