#!/bin/bash
# The image's health check without curl: one HTTP/1.0 GET over bash's /dev/tcp; healthy (exit 0)
# only if the status line says 200. The runtime image carries no HTTP client, and graspd has no
# health subcommand, so this is the smallest check that asks the server itself.
#
#   graspd-healthcheck [PORT] [PATH] [HOST]     defaults: the port of GRASPD_BIND if set, else 8080
#                                               (docker/graspd.toml's bind); /healthz; 127.0.0.1
set -u
default_port=8080
if [ -n "${GRASPD_BIND:-}" ]; then
  default_port="${GRASPD_BIND##*:}"
fi
port="${1:-$default_port}"
path="${2:-/healthz}"
host="${3:-127.0.0.1}"

if ! exec 3<>"/dev/tcp/$host/$port"; then
  echo "unhealthy: nothing listens on $host:$port" >&2
  exit 1
fi
printf 'GET %s HTTP/1.0\r\nHost: %s\r\nConnection: close\r\n\r\n' "$path" "$host" >&3
status_line=""
if ! IFS= read -r -t 5 status_line <&3; then
  echo "unhealthy: no answer from $host:$port$path within 5 s" >&2
  exit 1
fi
case "$status_line" in
  "HTTP/1."?" 200 "*) exit 0 ;;
esac
echo "unhealthy: $host:$port$path answered ${status_line%$'\r'}" >&2
exit 1
