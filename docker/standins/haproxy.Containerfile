# A local stand-in for the haproxy:3.0 image compose.yaml names, for machines without an image
# registry (docker/image-ci.sh): Debian bookworm's HAProxy (2.6) on the local debian:bookworm-slim,
# laid out as the official image is (config at /usr/local/etc/haproxy/haproxy.cfg, user haproxy,
# foreground master-worker, SIGUSR1 to stop gracefully). docker/haproxy.cfg needs nothing newer.
FROM debian:bookworm-slim
RUN apt-get update -qq \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends haproxy >/dev/null \
    && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin \
    && mkdir -p /usr/local/etc/haproxy /usr/local/sbin \
    && ln -s /usr/sbin/haproxy /usr/local/sbin/haproxy
USER haproxy
STOPSIGNAL SIGUSR1
CMD ["haproxy", "-W", "-db", "-f", "/usr/local/etc/haproxy/haproxy.cfg"]
