# Node drains take graspd pods one at a time, so the cells keep a planner.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: graspd
  labels:
    app.kubernetes.io/name: graspd
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: graspd
