#!/usr/bin/env bash
# Starts the controller node `hybrid_smc_controller` with config/controller.yaml.
# Extra arguments go after --ros-args, e.g.  launch-scripts/controller.sh -p gains.k2:=50.0
set -euo pipefail
. "$(dirname "$0")/common.sh"
ensure_built
cd "$ROOT"
netns "$BIN" controller --ros-args --params-file config/controller.yaml "$@"
