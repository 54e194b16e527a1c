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

# The braces keep bash's own two lines about a refused connection out of the output (the group's
# stderr is redirected; the descriptor exec opens stays open after it).
if ! { exec 3<>"/dev/tcp/$host/$port"; } 2>/dev/null; then
  echo "unhealthy: nothing listens on $host:$port" >&2
  exit 1
fi
printf 'GET %s HTTP/1.0\r\nHost: %s\r\nConnection: close\r\n\r\n' "$path" "$host" >&3
status_line=""
# 2 s: under the Dockerfile's and compose's HEALTHCHECK timeout (3 s), so a slow answer is reported
# by this line instead of the engine killing the check.
if ! IFS= read -r -t 2 status_line <&3; then
  echo "unhealthy: no answer from $host:$port$path within 2 s" >&2
  exit 1
fi
case "$status_line" in
  "HTTP/1."?" 200 "*) exit 0 ;;
esac
echo "unhealthy: $host:$port$path answered ${status_line%$'\r'}" >&2
exit 1
