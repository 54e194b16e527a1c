# Sourced by docker/image-ci.sh and docker/build-full.sh (after they set SCRIPT, SCRIPT_PATH, REPO,
# WORK and MIRROR): Podman as root with everything under $WORK (its storage, run dirs and network
# configuration through CONTAINERS_CONF / CONTAINERS_STORAGE_CONF / CONTAINERS_REGISTRIES_CONF),
# the packages installed from Debian when missing, a bookworm minbase root from debootstrap
# imported as debian:bookworm-slim, each phase timed, and at exit (whatever happened) every
# container, image and root deleted and the free space printed. `unavailable` says loudly that the
# image was not built, and fails under CI=true.

say() { echo "== $SCRIPT: $*"; }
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
    echo "!! $SCRIPT: THE CONTAINER IMAGE WAS NOT BUILT AND NOT TESTED"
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
    exec sudo -n --preserve-env=CI,GRASPD_BIN,DEPLOY_VENV,DEBIAN_MIRROR bash "$SCRIPT_PATH" "$@"
  fi
  unavailable "not root, and no password-less sudo: Podman, debootstrap and their packages need root"
fi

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
  [ -d "$WORK" ] && say "$WORK holds $(du -sh --one-file-system "$WORK" 2>/dev/null | cut -f1) before the cleanup"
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

