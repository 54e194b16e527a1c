# One stable address for the cells. kube-proxy spreads connections without regard to load; for
# least-connections balancing put HAProxy (docker/haproxy.cfg) or an ingress that does it in front.
apiVersion: v1
kind: Service
metadata:
  name: graspd
  labels:
    app.kubernetes.io/name: graspd
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: graspd
  ports:
    - name: http
      port: 8080
      targetPort: http
      protocol: TCP
