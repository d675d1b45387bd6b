#!/usr/bin/env bash
# Installs what the tests need on a fresh machine (idempotent): Debian packages and the
# Python venv for the DDS test peers.
set -euo pipefail
cd "$(dirname "$0")/.."
need_apt=()
# libfastrtps-dev fastddsgen g++: the Fast DDS peer of tests/e2e/fastdds_peer.sh
# (fastddsgen runs on Java but does not depend on a runtime)
for pkg in iproute2 nftables libfastrtps-dev fastddsgen g++; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
command -v java >/dev/null || need_apt+=(default-jre-headless)
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "== apt-get install ${need_apt[*]}"
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_apt[@]}"
fi
if [ -f tests/requirements.txt ]; then
  if [ ! -x .venv/bin/python ] || ! cmp -s tests/requirements.txt .venv/.requirements; then
    echo "== python venv"
    python3 -m venv .venv
    .venv/bin/pip install -q -r tests/requirements.txt
    cp tests/requirements.txt .venv/.requirements
  fi
fi
