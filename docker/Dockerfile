# hybrid-smc container image, for users whose Docker can pull base images.
#
#   docker build -f docker/Dockerfile -t hybrid-smc/hybrid-smc:latest .     (from the repo root)
#   docker compose -f docker/compose.yaml up                                 (does the same build)
#
# Stage 1 builds the workspace's one binary with the official Rust image; stage 2 is
# debian:bookworm-slim with that binary, the config baked in at /opt/hybrid-smc/config
# (the working directory is /opt/hybrid-smc; mount a directory over config/ to override), and an unprivileged user. Nothing else: the binary
# needs only glibc and libgcc_s, both in the slim image.
#
# Not built on the project's CI machines (they cannot pull images); there the same
# layout is produced by docker/build-offline.sh (docker/offline/runtime.Dockerfile).
ARG RUST_IMAGE=rust:1-bookworm
ARG RUNTIME_IMAGE=debian:bookworm-slim

FROM ${RUST_IMAGE} AS builder
WORKDIR /src
# Sources only (see docker/Dockerfile.dockerignore): manifests, lock file, crates, and
# the files the crates may embed at compile time.
COPY Cargo.toml Cargo.lock ./
COPY crates/ crates/
COPY config/ config/
COPY msg/ msg/
RUN cargo build --release --locked -p hybrid-smc \
 && strip --strip-debug -o /hybrid-smc target/release/hybrid-smc \
 && /hybrid-smc --version

FROM ${RUNTIME_IMAGE} AS runtime
RUN groupadd --system --gid 10001 hybrid \
 && useradd --system --uid 10001 --gid hybrid --home-dir /var/lib/hybrid-smc --create-home \
      --shell /usr/sbin/nologin hybrid
COPY --from=builder /hybrid-smc /usr/local/bin/hybrid-smc
COPY config/ /opt/hybrid-smc/config/
ENV HOME=/var/lib/hybrid-smc \
    ROS_DOMAIN_ID=0 \
    RUST_LOG=info
USER hybrid
# the working directory holds config/ like the repository root, so the nodes' default
# relative paths (config/arm4dof.urdf, config/scenarios/...) resolve unchanged
WORKDIR /opt/hybrid-smc
ENTRYPOINT ["/usr/local/bin/hybrid-smc"]
CMD ["--help"]
