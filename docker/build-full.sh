#!/usr/bin/env bash
# The whole of docker/Dockerfile built with Podman, as a user would build it (on demand; CI builds
# only the runtime stage, from its own binary: docker/image-ci.sh):
#
#   docker/build-full.sh          from the repository root; root or sudo; needs crates.io
#
# With no image registry, the two bases are local stand-ins: debian:bookworm-slim is a bookworm
# minbase root from debootstrap (docker/podman-lib.sh), rust:1.95-slim-bookworm is the host's Rust
# toolchain on it (docker/standins/rust.Containerfile; the host's rustc must be 1.95). Then:
#   1. the cold build: `podman build --pull=never --format docker -f docker/Dockerfile .` (the
#      crates downloaded and everything compiled in the build stage's cache mounts);
#   2. a warm build after one source file changed (a fresh copy of the context, the caches kept);
#   3. the debug file out of the `debug` target (`--target debug --output type=local,dest=...`);
#   4. docker/tests/test_image.py against the image built;
#   5. docker/compose.yaml under podman-compose (docker/tests/test_compose.py), the image of step 1
#      as compose's graspd:0.1.0.
# Each phase is timed; everything is deleted at the end, as in docker/image-ci.sh.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
REPO=$PWD
WORK="$REPO/target/containers-full"
VENV="${DEPLOY_VENV:-target/deploy-venv}"
MIRROR="${DEBIAN_MIRROR:-http://deb.debian.org/debian}"
IMAGE=localhost/graspd:0.1.0
SCRIPT=docker/build-full.sh
SCRIPT_PATH="$REPO/docker/build-full.sh"
# shellcheck source=docker/podman-lib.sh
. docker/podman-lib.sh

phase "rust:1.95-slim-bookworm stand-in (host toolchain $(rustc --version | cut -d' ' -f2))"
case "$(rustc --version)" in
  "rustc 1.95."*) ;;
  *) echo "$SCRIPT: the host's rustc is not 1.95 ($(rustc --version)); the stand-in would lie" >&2; exit 1 ;;
esac
mkdir -p "$WORK/rust-context"
cp -a "$(rustc --print sysroot)" "$WORK/rust-context/toolchain"
rm -rf "$WORK/rust-context/toolchain/share/doc"
cp "${SSL_CERT_FILE:-/etc/ssl/certs/ca-certificates.crt}" "$WORK/rust-context/ca-certificates.crt"
podman build --pull=never --network host -t docker.io/library/rust:1.95-slim-bookworm \
  -f docker/standins/rust.Containerfile "$WORK/rust-context"
rm -rf "$WORK/rust-context"

# A copy of the context (what .dockerignore lets through is what the build sees anyway), so the
# warm build's one changed file is not a change to the working tree.
phase "context copy"
mkdir -p "$WORK/src"
git ls-files -z --cached --others --exclude-standard | tar --null -T - -c | tar -C "$WORK/src" -x
cp .dockerignore "$WORK/src/"

# GRASPD_BINARY=build is the Dockerfile's default, but Podman 4.3 (buildah 1.28) leaves ARG defaults
# out when it works out which stages `FROM ${GRASPD_BINARY}` needs: it skips the build stage, then
# looks for an image named "build". Said explicitly, it works.
full_build() {
  podman build --pull=never --format docker --network host --build-arg GRASPD_BINARY=build \
    -f docker/Dockerfile -t "$IMAGE" "$WORK/src"
}
phase "podman build, cold (whole Dockerfile)"
full_build
phase "podman build, warm (src/main.rs touched, caches kept)"
echo "// warm build $(date +%s)" >>"$WORK/src/src/main.rs"
full_build
size=$(podman image inspect --format '{{.Size}}' "$IMAGE")
say "image $IMAGE: $((size / 1000 / 1000)) MB ($size bytes)"

phase "the debug target (--target debug --output type=local)"
podman build --pull=never --format docker --network host --build-arg GRASPD_BINARY=build \
  -f docker/Dockerfile --target debug \
  --output "type=local,dest=$WORK/debug" "$WORK/src"
ls -l "$WORK/debug"

phase "smoke checks (docker/tests/test_image.py) on the full build"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r docker/tests/requirements.txt
fi
GRASPD_IMAGE="$IMAGE" IMAGE_REQUIRED=1 "$VENV/bin/python" -m pytest -v -p no:cacheprovider docker/tests/test_image.py

phase "haproxy:3.0 stand-in and podman-compose"
podman build --pull=never --network host -t docker.io/library/haproxy:3.0 \
  -f docker/standins/haproxy.Containerfile "$WORK/empty"
python3 -m venv "$WORK/compose-venv"
"$WORK/compose-venv/bin/python" -m pip install --quiet --disable-pip-version-check -r docker/tests/compose-requirements.txt
phase "compose stack (docker/tests/test_compose.py)"
PODMAN_COMPOSE="$WORK/compose-venv/bin/podman-compose" IMAGE_REQUIRED=1 \
  "$VENV/bin/python" -m pytest -v -p no:cacheprovider docker/tests/test_compose.py
phase ""
