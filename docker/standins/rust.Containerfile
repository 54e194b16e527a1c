# A local stand-in for rust:1.95-slim-bookworm, which docker/Dockerfile's build stage starts from,
# for machines without an image registry (docker/build-full.sh): the host's Rust toolchain (the
# context's toolchain/ folder, `rustc --print sysroot`) on the local debian:bookworm-slim, with what
# the official slim image adds (gcc, libc6-dev, ca-certificates) and its CARGO_HOME. The host's
# certificate bundle (the context's ca-certificates.crt) replaces Debian's, so behind a proxy that
# re-signs TLS the build reaches crates.io as the host does.
FROM debian:bookworm-slim
RUN apt-get update -qq \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
       ca-certificates gcc libc6-dev >/dev/null \
    && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin
ENV RUSTUP_HOME=/usr/local/rustup CARGO_HOME=/usr/local/cargo \
    PATH=/usr/local/cargo/bin:/usr/local/rust/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
COPY ca-certificates.crt /etc/ssl/certs/ca-certificates.crt
COPY toolchain /usr/local/rust
RUN mkdir -p /usr/local/cargo/bin && cargo --version && rustc --version
