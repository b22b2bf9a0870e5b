# The workers: a Deployment, scaled by its replicas (kubectl scale deployment mcsweep-worker
# --replicas=N). Each pod offers the CPUs and memory its limits give it: --threads counts them
# (the kubelet's CFS quota bounds CPU time, not which cores, so nothing is pinned; with the
# static CPU manager policy a pod gets cores of its own, and --cpus pins to them), and
# --memory-mib stays a little under limits.memory, so a job past its bound fails with its reason
# instead of the pod being OOM-killed. A worker holds nothing the coordinator has not
# acknowledged: a pod deleted mid-job costs that job at most one checkpoint interval.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mcsweep-worker
spec:
  replicas: 2
  selector:
    matchLabels: {app: mcsweep-worker}
  template:
    metadata:
      labels: {app: mcsweep-worker}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 65534, runAsGroup: 65534}
      containers:
        - name: worker
          image: localhost/mcsweep:latest
          imagePullPolicy: IfNotPresent
          workingDir: /tmp
          args:
            - worker
            - --connect=tcp://mcsweep-coordinator-0.mcsweep-coordinator:5555
            - --threads=2
            - --memory-mib=3500
            - --curve-server-key=/etc/mcsweep/pub/coordinator.pub
            - --curve-key=/etc/mcsweep/keys/worker.key
          resources:
            requests: {cpu: "2", memory: 4Gi}
            limits: {cpu: "2", memory: 4Gi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: keys, mountPath: /etc/mcsweep/keys, readOnly: true}
            - {name: pub, mountPath: /etc/mcsweep/pub, readOnly: true}
            - {name: tmp, mountPath: /tmp}
      volumes:
        - name: keys
          secret: {secretName: mcsweep-worker-key, defaultMode: 0400, optional: false}
        - name: pub
          configMap: {name: mcsweep-pub}
        - name: tmp
          emptyDir: {}
