#!/usr/bin/env python3
"""deploy/kubernetes/ rendered for `podman kube play` (podman 4.3), for the Kubernetes test.

usage: kube_render.py SOURCE_DIR KEYS_YAML OUT_DIR

What podman 4.3 cannot take is changed, and nothing else:
- the coordinator's StatefulSet is played as a Deployment of one with its Pod template as it is
  (podman plays no StatefulSet), its volume claim template as a PersistentVolumeClaim;
- the Secrets are given as ConfigMaps of the same names and contents (podman 4.3 writes a
  Secret's `data` into its volume still base64-encoded), one file each, as --configmap takes
  them;
- the workers' endpoint is left as @COORDINATOR@, for the coordinator pod's address (podman
  gives no cluster DNS).
"""
import base64
import os
import sys

import yaml

src, keys, out = sys.argv[1], sys.argv[2], sys.argv[3]


def load(path):
    with open(path) as f:
        return [d for d in yaml.safe_load_all(f) if d]


def secrets_as_configmaps(pod_spec):
    for volume in pod_spec.get("volumes", []):
        if "secret" in volume:
            volume["configMap"] = {"name": volume.pop("secret")["secretName"]}


coordinator = []
for d in load(os.path.join(src, "deploy", "kubernetes", "coordinator.yaml")):
    if d["kind"] != "StatefulSet":
        continue  # the headless Service: podman publishes the container's port itself
    template = d["spec"]["template"]
    secrets_as_configmaps(template["spec"])
    for claim in d["spec"].get("volumeClaimTemplates", []):
        name = "mcsweep-" + claim["metadata"]["name"]
        coordinator.append({"apiVersion": "v1", "kind": "PersistentVolumeClaim",
                            "metadata": {"name": name}, "spec": claim["spec"]})
        template["spec"]["volumes"].append(
            {"name": claim["metadata"]["name"], "persistentVolumeClaim": {"claimName": name}})
    coordinator.append({"apiVersion": "apps/v1", "kind": "Deployment",
                        "metadata": {"name": d["metadata"]["name"]},
                        "spec": {"replicas": 1, "selector": d["spec"]["selector"],
                                 "template": template}})
workers = []
for d in load(os.path.join(src, "deploy", "kubernetes", "workers.yaml")):
    secrets_as_configmaps(d["spec"]["template"]["spec"])
    for c in d["spec"]["template"]["spec"]["containers"]:
        c["args"] = ["--connect=tcp://@COORDINATOR@:5555" if a.startswith("--connect=") else a
                     for a in c["args"]]
    workers.append(d)
with open(os.path.join(out, "coordinator.yaml"), "w") as f:
    yaml.safe_dump_all(coordinator, f)
with open(os.path.join(out, "workers.yaml"), "w") as f:
    yaml.safe_dump_all(workers, f)
for d in load(keys):
    data = d.get("data", {})
    if d["kind"] == "Secret":
        data = {k: base64.b64decode(v).decode() for k, v in data.items()}
    with open(os.path.join(out, "cm-%s.yaml" % d["metadata"]["name"]), "w") as f:
        yaml.safe_dump({"apiVersion": "v1", "kind": "ConfigMap",
                        "metadata": {"name": d["metadata"]["name"]}, "data": data}, f)
