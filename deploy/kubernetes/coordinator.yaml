# The coordinator: a StatefulSet of one (the database's only writer; a second one on the same
# file is no standby), its volume for the database, and a headless Service the workers reach it
# by (tcp://mcsweep-coordinator-0.mcsweep-coordinator:5555). Its CURVE keys come from the Secret
# mcsweep-keys (coordinator.key) and the ConfigMap mcsweep-pub (worker.pub, client.pub); make
# them with deploy/kubernetes/keys.sh. docs/kubernetes.md says what was run and what was not.
apiVersion: v1
kind: Service
metadata:
  name: mcsweep-coordinator
  labels: {app: mcsweep-coordinator}
spec:
  clusterIP: None
  selector: {app: mcsweep-coordinator}
  ports:
    - {name: zmq, port: 5555, targetPort: 5555}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: mcsweep-coordinator
spec:
  serviceName: mcsweep-coordinator
  replicas: 1
  selector:
    matchLabels: {app: mcsweep-coordinator}
  template:
    metadata:
      labels: {app: mcsweep-coordinator}
    spec:
      terminationGracePeriodSeconds: 30  # on SIGTERM it commits what it holds, then exits
      securityContext: {runAsNonRoot: true, runAsUser: 65534, runAsGroup: 65534, fsGroup: 65534}
      containers:
        - name: coordinator
          image: localhost/mcsweep:latest
          imagePullPolicy: IfNotPresent
          workingDir: /var/lib/mcsweep
          args:
            - coordinator
            - --db=/var/lib/mcsweep/results.db
            - --bind=tcp://0.0.0.0:5555
            - --curve-secret=/etc/mcsweep/keys/coordinator.key
            - --curve-workers=/etc/mcsweep/pub/worker.pub
            - --curve-clients=/etc/mcsweep/pub/client.pub
          ports:
            - {name: zmq, containerPort: 5555}
          # Ready once it listens; no liveness probe, which could kill it in a long commit.
          readinessProbe:
            tcpSocket: {port: 5555}
            periodSeconds: 2
          resources:
            requests: {cpu: "1", memory: 1Gi}
            limits: {memory: 2Gi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: data, mountPath: /var/lib/mcsweep}
            - {name: keys, mountPath: /etc/mcsweep/keys, readOnly: true}
            - {name: pub, mountPath: /etc/mcsweep/pub, readOnly: true}
      volumes:
        - name: keys
          secret: {secretName: mcsweep-keys, defaultMode: 0400, optional: false}
        - name: pub
          configMap: {name: mcsweep-pub}
  # A local block or file system with working POSIX locks (SQLite's WAL), not NFS.
  volumeClaimTemplates:
    - metadata: {name: data}
      spec:
        accessModes: [ReadWriteOnce]
        resources:
          requests: {storage: 5Gi}
