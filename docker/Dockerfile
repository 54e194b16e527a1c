# graspd as a container: a release build in the Rust image, then only the binary, the settings
# file and the health check in a slim Debian image of the same release (same glibc), as a non-root
# user. Build from the repository root (the context needs the whole workspace and Cargo.lock):
#
#   docker build -f docker/Dockerfile -t graspd:0.1.0 .
#   podman build --format docker --build-arg GRASPD_BINARY=build -f docker/Dockerfile -t graspd:0.1.0 .
#     (the docker format keeps HEALTHCHECK; Podman 4.3 needs the default build argument said: it
#     leaves ARG defaults out when it works out which stages `FROM ${GRASPD_BINARY}` needs)
#   docker run --rm -p 8080:8080 -e GRASPD_API_KEYS="cell-a:$(openssl rand -hex 16)" graspd:0.1.0
#
# docker/graspd.toml becomes /etc/graspd/graspd.toml. It holds no keys and sets require_api_keys:
# without GRASPD_API_KEYS the container exits at once (GRASPD_REQUIRE_API_KEYS=false serves openly).
#
# The runtime stage takes the binary from the stage GRASPD_BINARY names: `build` (the default,
# compiled below) or `prebuilt`, a binary built outside and put with its debug file in the
# context's prebuilt/ folder (docker/ci.sh does that with CI's release build, so the stage CI tests
# is the stage shipped). The line tables stay out of the image: `--target debug --output
# type=local,dest=DIR` writes graspd.debug (docker/split-debug.sh) to DIR.

ARG RUST_VERSION=1.95
ARG DEBIAN_RELEASE=bookworm
ARG GRASPD_BINARY=build

FROM rust:${RUST_VERSION}-slim-${DEBIAN_RELEASE} AS build
WORKDIR /src
COPY . .
# The caches keep the crates.io downloads and the build between image builds; the binary is copied
# out of the cached target dir (stripped, its line tables beside it) because a cache mount is not
# part of the layer.
RUN --mount=type=cache,target=/usr/local/cargo/registry \
    --mount=type=cache,target=/src/target \
    cargo build --release --locked --bin graspd \
    && sh docker/split-debug.sh target/release/graspd /out

FROM scratch AS prebuilt
COPY prebuilt/graspd prebuilt/graspd.debug /out/

FROM ${GRASPD_BINARY} AS binary

FROM scratch AS debug
COPY --from=binary /out/graspd.debug /graspd.debug

FROM debian:${DEBIAN_RELEASE}-slim AS runtime
# A fixed numeric uid, so Kubernetes' runAsNonRoot can verify it (docker/k8s/deployment.yaml).
RUN groupadd --system --gid 10001 graspd \
    && useradd --system --uid 10001 --gid 10001 --no-create-home --home-dir /nonexistent \
       --shell /usr/sbin/nologin graspd
COPY --from=binary /out/graspd /usr/local/bin/graspd
COPY --chmod=0755 docker/healthcheck.sh /usr/local/bin/graspd-healthcheck
COPY --chmod=0644 docker/graspd.toml /etc/graspd/graspd.toml
USER 10001:10001
EXPOSE 8080
# graspd finishes in-flight requests on SIGTERM (shutdown_grace_ms), then exits 0.
STOPSIGNAL SIGTERM
# GET /healthz on 127.0.0.1, at the port of GRASPD_BIND when that is set, else 8080 (graspd.toml).
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
    CMD ["/usr/local/bin/graspd-healthcheck"]
ENTRYPOINT ["/usr/local/bin/graspd"]
CMD ["serve", "--config", "/etc/graspd/graspd.toml"]
