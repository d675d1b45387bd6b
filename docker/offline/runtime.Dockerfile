# Offline runtime image (built by docker/build-offline.sh, context = a scratch dir with
# the stripped binary and config/). Same layout as the final stage of docker/Dockerfile.
ARG BASE=hybrid-smc/base:local
FROM ${BASE}
RUN groupadd --system --gid 10001 hybrid \
 && useradd --system --uid 10001 --gid hybrid --home-dir /var/lib/hybrid-smc --create-home \
      --shell /usr/sbin/nologin hybrid
COPY hybrid-smc /usr/local/bin/hybrid-smc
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
