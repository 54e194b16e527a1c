#!/usr/bin/env bash
# CI for the deployment files, from the repository root after `cargo build --release --locked`:
#   docker/ci.sh            (GRASPD_BIN=path/to/graspd to test another binary)
# No docker engine or cluster: a virtual environment with pytest, PyYAML and kubernetes-validate
# runs docker/tests/test_deploy.py, which checks the Dockerfile, compose file, HAProxy config and
# Kubernetes manifests against each other and the service, and runs the live tests: the health-check
# script and both settings files against the real server, and HAProxy (installed here from Debian
# when missing) with the committed config in front of three local servers, also failing over under
# load. Then docker/image-ci.sh builds the image with Podman and runs it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

VENV="${DEPLOY_VENV:-target/deploy-venv}"
if [ ! -x "$VENV/bin/python" ]; then
  echo "== docker/ci.sh: virtual environment $VENV"
  python3 -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r docker/tests/requirements.txt

if ! command -v haproxy >/dev/null 2>&1; then
  echo "== docker/ci.sh: installing haproxy (Debian) for haproxy -c and the load-balancer test"
  apt_install=(apt-get install -y --no-install-recommends haproxy)
  if [ "$(id -u)" -eq 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive "${apt_install[@]}"
  elif command -v sudo >/dev/null 2>&1; then
    sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive "${apt_install[@]}"
  else
    echo "docker/ci.sh: haproxy is missing and neither root nor sudo is available" >&2
    exit 1
  fi
fi

echo "== docker/ci.sh: pytest docker/tests/test_deploy.py"
# -rP: what passing tests print, i.e. the failover figures (SIGTERM then SIGKILL under load), in the log.
DEPLOY_REQUIRE_LIVE=1 "$VENV/bin/python" -m pytest -q -rP -p no:cacheprovider docker/tests/test_deploy.py

# The image built with Podman from this binary and run: smoke checks, then compose.yaml under
# podman-compose. Loud when Podman cannot be had; a failure under CI=true.
DEPLOY_VENV="$VENV" bash docker/image-ci.sh
