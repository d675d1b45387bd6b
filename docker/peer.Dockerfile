# Python DDS peer for the compose `demo` profile (and for scripting without ROS 2):
# Cyclone DDS' Python binding, the ROS 2 message types as IDL structs, and the monitor
# that prints convergence. For users whose Docker can pull images; offline the same
# image is docker/offline/peer.Dockerfile, built by docker/build-offline.sh.
#   docker build -f docker/peer.Dockerfile -t hybrid-smc/pypeer:latest docker
ARG PYTHON_IMAGE=python:3.11-slim-bookworm
FROM ${PYTHON_IMAGE}
ARG CYCLONEDDS_VERSION=11.0.1
RUN pip install --no-cache-dir --disable-pip-version-check "cyclonedds==${CYCLONEDDS_VERSION}" \
 && groupadd --system --gid 10001 peer \
 && useradd --system --uid 10001 --gid peer --create-home --shell /usr/sbin/nologin peer
COPY peer/ /opt/hybrid-smc/peer/
ENV PYTHONPATH=/opt/hybrid-smc/peer PYTHONUNBUFFERED=1
USER peer
WORKDIR /home/peer
CMD ["python3", "/opt/hybrid-smc/peer/monitor.py"]
