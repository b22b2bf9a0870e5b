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
{
  kubectl create secret generic mcsweep-keys --from-file=coordinator.key \
    --dry-run=client -o yaml
  echo ---
  kubectl create secret generic mcsweep-worker-key --from-file=worker.key \
    --dry-run=client -o yaml
  echo ---
  kubectl create configmap mcsweep-pub --from-file=coordinator.pub --from-file=worker.pub \
    --from-file=client.pub --dry-run=client -o yaml
} > keys.yaml
echo "$dir/keys.yaml: the Secrets mcsweep-keys, mcsweep-worker-key and the ConfigMap mcsweep-pub"
