"""An API server that answers only discovery, for the Kubernetes test: what
`kubectl apply --dry-run=client` asks before it prints (the kinds deploy/kubernetes/ uses). Every
object is absent (404), so each manifest is a create. No cluster is at hand on the test machines;
a kind or API version the manifests get wrong is still refused.

usage: kube_fake_api.py PORT   (prints "ready" once it listens on 127.0.0.1:PORT)"""
import json
import sys
from http.server import BaseHTTPRequestHandler, HTTPServer

GROUPS = {
    "v1": ["services", "secrets", "configmaps", "persistentvolumeclaims", "pods"],
    "apps/v1": ["statefulsets", "deployments"],
}
KINDS = {"services": "Service", "secrets": "Secret", "configmaps": "ConfigMap",
         "persistentvolumeclaims": "PersistentVolumeClaim", "pods": "Pod",
         "statefulsets": "StatefulSet", "deployments": "Deployment"}


def resources(group_version):
    return {"kind": "APIResourceList", "apiVersion": "v1", "groupVersion": group_version,
            "resources": [{"name": r, "singularName": "", "namespaced": True,
                           "kind": KINDS[r], "verbs": ["create", "get", "list", "patch"]}
                          for r in GROUPS[group_version]]}


class Handler(BaseHTTPRequestHandler):
    def log_message(self, *args):
        pass

    def reply(self, code, body):
        data = json.dumps(body).encode()
        self.send_response(code)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        self.wfile.write(data)

    def do_GET(self):
        path = self.path.split("?")[0]
        if path == "/api":
            return self.reply(200, {"kind": "APIVersions", "versions": ["v1"],
                                    "serverAddressByClientCIDRs": []})
        if path == "/apis":
            return self.reply(200, {"kind": "APIGroupList", "apiVersion": "v1", "groups": [
                {"name": "apps", "versions": [{"groupVersion": "apps/v1", "version": "v1"}],
                 "preferredVersion": {"groupVersion": "apps/v1", "version": "v1"}}]})
        if path == "/api/v1":
            return self.reply(200, resources("v1"))
        if path == "/apis/apps/v1":
            return self.reply(200, resources("apps/v1"))
        return self.reply(404, {"kind": "Status", "apiVersion": "v1", "status": "Failure",
                                "reason": "NotFound", "code": 404})


server = HTTPServer(("127.0.0.1", int(sys.argv[1])), Handler)
print("ready", flush=True)
server.serve_forever()
