#!/usr/bin/env bash
# Starts the simulator and, 0.5 s later (staggered start, see ROS2-NOTES), the controller
# in ONE network namespace, then runs CMD in it (default: wait until Ctrl-C). Examples:
#   launch-scripts/both.sh
#   launch-scripts/both.sh --lockstep
#   launch-scripts/both.sh -- .venv/bin/python tests/python/ros_peer.py --check
set -euo pipefail
. "$(dirname "$0")/common.sh"
ensure_built
cd "$ROOT"
sim_extra=(); ctl_extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --lockstep) sim_extra+=(-p mode:=lockstep); ctl_extra+=(-p trigger:=measurement); shift;;
    --) shift; break;;
    *) echo "both.sh: unknown option $1 (use -- CMD...)" >&2; exit 2;;
  esac
done
export BIN
netns bash -c '
  set -m
  "$BIN" sim --ros-args --params-file config/sim.yaml '"${sim_extra[*]:-}"' & sim=$!
  sleep 0.5
  "$BIN" controller --ros-args --params-file config/controller.yaml '"${ctl_extra[*]:-}"' & ctl=$!
  trap "kill -INT $ctl $sim 2>/dev/null; wait" INT TERM EXIT
  if [ $# -gt 0 ]; then "$@"; rc=$?; else wait $ctl; rc=$?; fi
  exit $rc' both "$@"
