# syntax=docker/dockerfile:1
# dcr in a container: built in the Rust image, run as a non-root user in a slim Debian.
#
#   docker build -f docker/Dockerfile -t dcr:local .        (from the repository root)
#   docker run --rm -p 8080:8080 -v dcr-data:/data dcr:local

FROM rust:1.95-bookworm AS build
WORKDIR /src
# The whole crate (see .dockerignore): cargo checks every target the manifest names
# (benches, examples), and the binary embeds presets/, web/ and migrations/.
COPY . .
RUN --mount=type=cache,target=/usr/local/cargo/registry \
    --mount=type=cache,target=/src/target \
    cargo build --release --locked --bin dcr \
    && install -m 0755 target/release/dcr /usr/local/bin/dcr

FROM debian:bookworm-slim
# curl for the health check. (The PostgreSQL client is built without TLS: reach the
# database over a private network, as in compose.yaml.)
RUN apt-get update \
    && apt-get install -y --no-install-recommends curl \
    && rm -rf /var/lib/apt/lists/* \
    && groupadd --system --gid 10001 dcr \
    && useradd --system --uid 10001 --gid dcr --home-dir /data --no-create-home --shell /usr/sbin/nologin dcr \
    && mkdir -p /data \
    && chown dcr:dcr /data
COPY --from=build /usr/local/bin/dcr /usr/local/bin/dcr

# The SQLite database lives in the volume; set DCR_DATABASE_URL=postgres://… to share
# one PostgreSQL database between several nodes (docker/compose.yaml).
ENV DCR_BIND=0.0.0.0:8080 \
    DCR_DATABASE_URL=sqlite:///data/dcr.sqlite \
    RUST_LOG=info
VOLUME ["/data"]
WORKDIR /data
USER dcr:dcr
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s --start-period=10s --retries=3 \
    CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
# dcr handles SIGTERM itself (stops claiming, lets running jobs finish, then exits).
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/dcr"]
CMD ["serve"]
