# graspd's settings file, mounted at /etc/graspd/graspd.toml. The same values as docker/graspd.toml
# (docker/tests/test_deploy.py checks it): the keys come from the graspd-api-keys Secret as
# GRASPD_API_KEYS, and require_api_keys stops a pod that somehow has none.
apiVersion: v1
kind: ConfigMap
metadata:
  name: graspd-config
  labels:
    app.kubernetes.io/name: graspd
data:
  graspd.toml: |
    # Listen on every interface of the pod; the Service decides who reaches it.
    bind = "0.0.0.0:8080"

    max_body_bytes = 33554432        # 32 MiB
    max_pixels = 40000000            # checked from the image header, before decoding
    max_side_px = 8192
    max_triplets = 1000000
    request_timeout_ms = 30000       # a plan over this is cancelled: 503 plan_timeout

    # 0 = one plan per core the container may use (its CPU limit).
    max_concurrent_plans = 0
    max_queued_plans = 32
    queue_timeout_ms = 5000
    retry_after_s = 1

    shutdown_grace_ms = 30000
    log_format = "json"
    log_filter = "info"

    require_api_keys = true
