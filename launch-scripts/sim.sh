#!/usr/bin/env bash
# Starts the simulator node `constrained_arm_sim` with config/sim.yaml.
# Extra arguments go after --ros-args, e.g.  launch-scripts/sim.sh -p mode:=lockstep
# Alone it runs in its own network namespace; use both.sh to run it with the controller,
# or HYBRID_SMC_NO_NETNS=1 to reach ROS 2 tools on the host network.
set -euo pipefail
. "$(dirname "$0")/common.sh"
ensure_built
cd "$ROOT"
netns "$BIN" sim --ros-args --params-file config/sim.yaml "$@"
