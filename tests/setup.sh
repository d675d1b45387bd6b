#!/usr/bin/env bash
# Installs what the tests need on a fresh machine (idempotent): Debian packages, the
# Python venv for the DDS test peers, and a real ROS 2 Jazzy (tests/ros2-setup.sh: an
# installed one, else built once per machine into a cache, ~22 min). Writes the path of
# its setup.bash to target/ros2-setup.path (tests/run-all.sh exports it as
# HYBRID_SMC_ROS_SETUP for tests/e2e/ros2_*.sh). A ROS 2 that cannot be found or built is
# a failure.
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

echo "== ROS 2 (tests/ros2-setup.sh)"
ros_setup=$(bash tests/ros2-setup.sh)
[ -f "$ros_setup" ] || { echo "setup: tests/ros2-setup.sh gave no setup.bash ($ros_setup)" >&2; exit 1; }
mkdir -p target
echo "$ros_setup" > target/ros2-setup.path
echo "   $ros_setup"
