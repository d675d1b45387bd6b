#!/usr/bin/env bash
# CI wrapper for the offline docker compose test (tests/docker/run.sh): the simulator
# and the controller in two containers, a Python cyclonedds peer in a third, on an
# internal Docker network. Exit 77 (skip) when no Docker engine answers; else 0/1.
# DDS runs only inside the containers, on that internal network: nothing here needs
# netns-run, and no DDS packet leaves the machine.
set -uo pipefail
cd "$(dirname "$0")/../.."
if ! command -v docker >/dev/null 2>&1; then
  echo "SKIP docker_compose: no docker command on this machine"; exit 77
fi
if ! timeout 20 docker version --format '{{.Server.Version}}' >/dev/null 2>&1; then
  echo "SKIP docker_compose: no Docker engine answers (docker version failed)"; exit 77
fi
if [ "$(id -u)" != 0 ]; then
  echo "docker_compose: FAIL: needs root (debootstrap, and one iptables rule for multicast on the internal network)"; exit 1
fi
exec timeout 840 bash tests/docker/run.sh
