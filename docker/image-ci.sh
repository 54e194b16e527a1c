#!/usr/bin/env bash
# The runtime image built and run, with Podman, from CI's release binary (docker/ci.sh runs this):
#
#   docker/image-ci.sh            from the repository root, after `cargo build --release --locked`
#                                 (GRASPD_BIN=path/to/graspd for another binary); root or sudo
#
# No image registry is needed: a bookworm minbase root made by debootstrap is imported as
# debian:bookworm-slim (the Dockerfile's runtime base), CI's binary is split by
# docker/split-debug.sh into the context's prebuilt/ folder, and `podman build --pull=never
# --build-arg GRASPD_BINARY=prebuilt` builds docker/Dockerfile's runtime stage from it: the stage
# shipped, only its binary built outside. docker/tests/test_image.py then runs the image over
# loopback (the smoke checks), and docker/tests/test_compose.py runs docker/compose.yaml under
# podman-compose (PyPI) with the committed haproxy.cfg, a local stand-in for haproxy:3.0 (Debian's
# HAProxy on the same base) in front of three replicas.
#
# Everything lives under target/containers (Podman's storage and run dirs through
# CONTAINERS_CONF / CONTAINERS_STORAGE_CONF, the debootstrap root, the build context) and is
# deleted at the end, whatever happened; free space is printed before and after, and each phase's
# time. When Podman cannot be installed or run, this says so loudly and exits 0, unless CI=true:
# then it fails.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
REPO=$PWD

BIN="${GRASPD_BIN:-$REPO/target/release/graspd}"
WORK="$REPO/target/containers"
VENV="${DEPLOY_VENV:-target/deploy-venv}"
MIRROR="${DEBIAN_MIRROR:-http://deb.debian.org/debian}"
IMAGE=localhost/graspd:0.1.0   # compose.yaml's image (a short name Podman finds under localhost/)

SCRIPT=docker/image-ci.sh
SCRIPT_PATH="$REPO/docker/image-ci.sh"
# shellcheck source=docker/podman-lib.sh
. docker/podman-lib.sh
[ -x "$BIN" ] || { echo "docker/image-ci.sh: no graspd binary at $BIN (cargo build --release --locked)" >&2; exit 1; }

# --- the image ---------------------------------------------------------------------------------
phase "split CI's binary (docker/split-debug.sh)"
sh docker/split-debug.sh "$BIN" "$WORK/context/prebuilt"
cp docker/healthcheck.sh docker/graspd.toml "$WORK/context/docker/"
ls -l "$BIN" "$WORK/context/prebuilt"

build() {
  podman build --pull=never --format docker --build-arg GRASPD_BINARY=prebuilt \
    -f docker/Dockerfile -t "$IMAGE" "$WORK/context"
}
phase "podman build (runtime stage, cold)"
build
phase "podman build (again: warm, every step cached)"
build
size=$(podman image inspect --format '{{.Size}}' "$IMAGE")
say "image $IMAGE: $((size / 1000 / 1000)) MB ($size bytes; base debian:bookworm-slim $(( $(podman image inspect --format '{{.Size}}' debian:bookworm-slim) / 1000 / 1000 )) MB)"
podman history --format '{{.Size}}\t{{.CreatedBy}}' "$IMAGE" | cut -c1-140

# --- the smoke checks --------------------------------------------------------------------------
phase "smoke checks (docker/tests/test_image.py)"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r docker/tests/requirements.txt
fi
GRASPD_IMAGE="$IMAGE" GRASPD_IMAGE_BINARY="$WORK/context/prebuilt/graspd" IMAGE_REQUIRED=1 \
  "$VENV/bin/python" -m pytest -v -p no:cacheprovider docker/tests/test_image.py

# --- the compose stack -------------------------------------------------------------------------
phase "haproxy:3.0 stand-in (Debian's HAProxy on the base)"
podman build --pull=never --network host -t docker.io/library/haproxy:3.0 \
  -f docker/standins/haproxy.Containerfile "$WORK/empty"
phase "podman-compose (PyPI)"
python3 -m venv "$WORK/compose-venv"
"$WORK/compose-venv/bin/python" -m pip install --quiet --disable-pip-version-check -r docker/tests/compose-requirements.txt
phase "compose stack (docker/tests/test_compose.py)"
PODMAN_COMPOSE="$WORK/compose-venv/bin/podman-compose" IMAGE_REQUIRED=1 \
  "$VENV/bin/python" -m pytest -v -p no:cacheprovider docker/tests/test_compose.py
phase ""
