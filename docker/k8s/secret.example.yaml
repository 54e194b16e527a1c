# EXAMPLE ONLY: the keys below are placeholders. It is not in kustomization.yaml, so
# `kubectl apply -k docker/k8s` never installs them, and the pods do not start until a real
# graspd-api-keys Secret exists. Make one with real keys (16+ printable characters each):
#
#   kubectl create secret generic graspd-api-keys \
#     --from-literal=GRASPD_API_KEYS="cell-a:$(openssl rand -hex 16),cell-b:$(openssl rand -hex 16)"
#
# or copy this file, replace the keys, and apply the copy (keep it out of version control).
apiVersion: v1
kind: Secret
metadata:
  name: graspd-api-keys
  labels:
    app.kubernetes.io/name: graspd
type: Opaque
stringData:
  GRASPD_API_KEYS: "cell-a:replace-me-cell-a-0000000000000000,cell-b:replace-me-cell-b-0000000000000000"
