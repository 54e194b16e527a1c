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

say() { echo "== docker/image-ci.sh: $*"; }
free_space() { df -h --output=avail "$REPO" | tail -1 | tr -d ' '; }
timings=()
phase_name=""
phase_start=$SECONDS
phase() {
  if [ -n "$phase_name" ]; then
    timings+=("$(printf '%-34s %4d s' "$phase_name" $((SECONDS - phase_start)))")
  fi
  phase_name="$1"
  phase_start=$SECONDS
  [ -n "$1" ] && say "$1"
  return 0
}

unavailable() {
  {
    echo
    echo "!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!"
    echo "!! docker/image-ci.sh: THE CONTAINER IMAGE WAS NOT BUILT AND NOT TESTED"
    echo "!! $*"
    if [ "${CI:-}" = true ]; then
      echo "!! CI=true: this is a failure."
    else
      echo "!! (CI=true makes this a failure; here it is only reported.)"
    fi
    echo "!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!"
    echo
  } >&2
  if [ "${CI:-}" = true ]; then exit 1; fi
  exit 0
}

# Podman runs as root here (rootless needs subordinate ids and user namespaces set up for the user).
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
    say "re-running as root (sudo)"
    exec sudo -n --preserve-env=CI,GRASPD_BIN,DEPLOY_VENV,DEBIAN_MIRROR bash "$0" "$@"
  fi
  unavailable "not root, and no password-less sudo: Podman, debootstrap and their packages need root"
fi
[ -x "$BIN" ] || { echo "docker/image-ci.sh: no graspd binary at $BIN (cargo build --release --locked)" >&2; exit 1; }

say "free space before: $(free_space)"

# --- packages ---------------------------------------------------------------------------------
phase "packages (podman, runc, netavark, aardvark-dns, debootstrap, binutils)"
need=()
for pkg in podman runc netavark aardvark-dns debootstrap binutils; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ "${#need[@]}" -gt 0 ]; then
  if ! command -v apt-get >/dev/null 2>&1; then
    unavailable "missing ${need[*]} and no apt-get to install them"
  fi
  say "installing ${need[*]} (Debian)"
  # Another job may hold the dpkg lock for a while: wait for it instead of failing.
  if ! { apt-get -o DPkg::Lock::Timeout=600 update -qq &&
         DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y -qq \
           --no-install-recommends "${need[@]}" >/dev/null; }; then
    unavailable "apt-get could not install ${need[*]}"
  fi
fi
podman --version

# --- Podman's configuration, all of it under target/containers --------------------------------
cleanup() {
  local rc=$?
  set +e
  trap - EXIT INT TERM
  phase "cleanup (containers, images, roots)"
  if [ -f "$WORK/conf/containers.conf" ]; then
    podman pod rm -af -t 0 >/dev/null 2>&1
    podman rm -af -t 0 >/dev/null 2>&1
    podman rmi -af >/dev/null 2>&1
    podman system reset -f >/dev/null 2>&1
  fi
  # Whatever Podman left mounted (overlay layers, network namespaces) before the tree goes.
  if [ -d "$WORK" ]; then
    findmnt -rn -o TARGET | grep -F "$WORK/" | sort -r | while read -r mnt; do umount -l "$mnt"; done
    rm -rf --one-file-system "$WORK"
  fi
  phase ""
  say "phase times:"
  printf '   %s\n' "${timings[@]}"
  say "total $((SECONDS)) s; free space after: $(free_space)"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

rm -rf --one-file-system "$WORK"
mkdir -p "$WORK"/{conf,tmp,context/docker,context/prebuilt,empty}
# The rootful default nofile (1048576) and nproc are over what this kind of machine lets a process
# raise to: runc then fails with "error setting rlimit". Stay within the host's hard limits.
hard_nofile=$(ulimit -Hn)
[ "$hard_nofile" = unlimited ] && hard_nofile=1048576
nofile=$((hard_nofile < 65536 ? hard_nofile : 65536))
cat >"$WORK/conf/containers.conf" <<EOF
[containers]
default_ulimits = ["nofile=$nofile:$nofile", "nproc=4096:4096"]
[engine]
runtime = "runc"
cgroup_manager = "cgroupfs"
events_logger = "file"
events_logfile_path = "$WORK/run/events.log"
tmp_dir = "$WORK/run/libpod"
[network]
network_backend = "netavark"
network_config_dir = "$WORK/networks"
EOF
cat >"$WORK/conf/storage.conf" <<EOF
[storage]
driver = "overlay"
graphroot = "$WORK/storage"
runroot = "$WORK/run/storage"
EOF
# Short names (debian:bookworm-slim, haproxy:3.0) resolve to docker.io, found in local storage.
cat >"$WORK/conf/registries.conf" <<EOF
unqualified-search-registries = ["docker.io"]
short-name-mode = "permissive"
EOF
export CONTAINERS_CONF="$WORK/conf/containers.conf"
export CONTAINERS_STORAGE_CONF="$WORK/conf/storage.conf"
export CONTAINERS_REGISTRIES_CONF="$WORK/conf/registries.conf"
export TMPDIR="$WORK/tmp"

# --- the base: a bookworm minbase root as debian:bookworm-slim --------------------------------
phase "debootstrap bookworm minbase"
if ! debootstrap --variant=minbase bookworm "$WORK/rootfs" "$MIRROR" >"$WORK/debootstrap.log" 2>&1; then
  tail -20 "$WORK/debootstrap.log" >&2
  unavailable "debootstrap from $MIRROR failed (log above)"
fi
# What debian:bookworm-slim leaves out too: documentation, manuals, translations, apt's caches.
r="$WORK/rootfs"
rm -rf "$r"/usr/share/doc/* "$r"/usr/share/man/* "$r"/usr/share/info/* "$r"/var/cache/apt/*.bin \
  "$r"/var/cache/apt/archives/*.deb "$r"/var/lib/apt/lists/* "$r"/var/log/*
find "$r/usr/share/locale" -mindepth 1 -maxdepth 1 ! -name locale.alias -exec rm -rf {} +
phase "import the root as debian:bookworm-slim"
tar -C "$r" --numeric-owner -c . | podman import --quiet --change 'CMD ["bash"]' - docker.io/library/debian:bookworm-slim
rm -rf --one-file-system "$r"
if ! out=$(podman run --rm --network none debian:bookworm-slim true 2>&1); then
  unavailable "podman cannot run a container here: $out"
fi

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
