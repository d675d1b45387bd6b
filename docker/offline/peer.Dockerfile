# Offline Python DDS peer (built by docker/build-offline.sh with --network none):
# pybase (Debian python3 + pip) + the cyclonedds wheel and its dependencies, downloaded
# by the host's pip into wheels/ and installed here without any index; plus docker/peer/
# (message types, the convergence monitor). Same layout as docker/peer.Dockerfile.
ARG BASE=hybrid-smc/pybase:local
FROM ${BASE}
COPY wheels/ /tmp/wheels/
RUN python3 -m pip install --no-index --find-links /tmp/wheels --break-system-packages \
      --no-compile --disable-pip-version-check -q cyclonedds \
 && rm -rf /tmp/wheels /root/.cache \
 && python3 -c 'import cyclonedds.domain, cyclonedds.idl; print("cyclonedds ok")' \
 && groupadd --system --gid 10001 peer \
 && useradd --system --uid 10001 --gid peer --create-home --shell /usr/sbin/nologin peer
COPY peer/ /opt/hybrid-smc/peer/
ENV PYTHONPATH=/opt/hybrid-smc/peer PYTHONUNBUFFERED=1
USER peer
WORKDIR /home/peer
CMD ["python3", "/opt/hybrid-smc/peer/monitor.py"]
