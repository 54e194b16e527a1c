# graspd pods: readiness on /readyz (503 from the start of shutdown, so the pod leaves the Service
# before it stops accepting), liveness on /healthz (answered by the async side even while every
# plan slot is busy), requests and limits, the settings from the graspd-config ConfigMap and the
# API keys from the graspd-api-keys Secret.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: graspd
  labels:
    app.kubernetes.io/name: graspd
spec:
  # The HorizontalPodAutoscaler owns the count after the first apply (3 to 12).
  replicas: 3
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: graspd
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: graspd
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      automountServiceAccountToken: false
      # preStop (5 s) + shutdown_grace_ms (30 s) + a margin.
      terminationGracePeriodSeconds: 40
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: graspd
      containers:
        - name: graspd
          # Build and push docker/Dockerfile, then point this at your registry
          # (or `kustomize edit set image graspd=REGISTRY/graspd:TAG`).
          image: graspd:0.1.0
          imagePullPolicy: IfNotPresent
          args: ["serve", "--config", "/etc/graspd/graspd.toml"]
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          env:
            - name: GRASPD_API_KEYS
              valueFrom:
                secretKeyRef:
                  name: graspd-api-keys
                  key: GRASPD_API_KEYS
          volumeMounts:
            - name: config
              mountPath: /etc/graspd
              readOnly: true
          startupProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 1
            failureThreshold: 30
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          lifecycle:
            # Endpoints are removed while SIGTERM is delivered; waiting first lets kube-proxy and
            # ingresses stop sending before graspd stops accepting.
            preStop:
              exec:
                command: ["sleep", "5"]
          # max_concurrent_plans = 0 gives one plan slot per CPU of the limit. A plan of a
          # max_pixels image needs a few hundred MB; stereo pairs more.
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
            limits:
              cpu: "2"
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
      volumes:
        - name: config
          configMap:
            name: graspd-config
