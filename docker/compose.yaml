# Three graspd replicas behind HAProxy (least connections, active health checks on /readyz).
# From the repository root:
#
#   cp docker/.env.example docker/.env     # then put real keys in it (16+ printable characters each)
#   docker compose -f docker/compose.yaml up --build -d
#   podman-compose -f docker/compose.yaml up --build -d       (Podman: podman-compose from PyPI)
#   clients/curl/run-all.sh http://127.0.0.1:8080     (with GRASPD_API_KEY=one of the keys)
#
# Settings: docker/graspd.toml, mounted read-only (edit, then `docker compose restart graspd`).
# API keys: GRASPD_API_KEYS from the shell or docker/.env; compose refuses to start without it (and
# graspd.toml's require_api_keys stops a replica that has none).
# HAProxy's status page: http://127.0.0.1:8404/ (loopback only).
name: graspd

services:
  graspd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
      # The Dockerfile's default, said for Podman 4.3, which leaves ARG defaults out when it picks
      # the stages to build (docker/README.md).
      args:
        GRASPD_BINARY: build
    image: graspd:0.1.0
    deploy:
      # podman-compose starts `replicas` only with an explicit mode (Docker's default is replicated).
      mode: replicated
      replicas: 3
      resources:
        limits:
          cpus: "2"
          memory: 2g
    command: ["serve", "--config", "/etc/graspd/graspd.toml"]
    environment:
      GRASPD_API_KEYS: ${GRASPD_API_KEYS:?set GRASPD_API_KEYS="cell-a:KEY,cell-b:KEY" in the shell or docker/.env (see docker/.env.example)}
      # On SIGTERM a replica keeps serving with /readyz failing for 5 s before it stops accepting:
      # HAProxy's checks (every 2 s, two failures) take it out first, so no request reaches it as it
      # closes (Kubernetes' preStop sleep does the same in docker/k8s).
      GRASPD_SHUTDOWN_DELAY_MS: "5000"
    volumes:
      - ./graspd.toml:/etc/graspd/graspd.toml:ro
    # Reached only through the load balancer: no published port.
    expose:
      - "8080"
    healthcheck:
      test: ["CMD", "/usr/local/bin/graspd-healthcheck", "8080", "/healthz"]
      interval: 10s
      timeout: 3s
      start_period: 5s
      retries: 3
    # Longer than shutdown_delay_ms (5 s) plus shutdown_grace_ms (30 s), so in-flight plans finish
    # before a stop turns into a kill.
    stop_grace_period: 40s
    read_only: true
    cap_drop:
      - ALL
    security_opt:
      - no-new-privileges:true
    restart: unless-stopped

  lb:
    image: haproxy:3.0
    depends_on:
      graspd:
        condition: service_healthy
    volumes:
      - ./haproxy.cfg:/usr/local/etc/haproxy/haproxy.cfg:ro
    # GRASPD_LB_PORT / GRASPD_STATS_PORT move the host ports (docker/image-ci.sh uses free ones).
    ports:
      - "${GRASPD_LB_PORT:-8080}:8080"
      - "127.0.0.1:${GRASPD_STATS_PORT:-8404}:8404"
    read_only: true
    cap_drop:
      - ALL
    security_opt:
      - no-new-privileges:true
    restart: unless-stopped
