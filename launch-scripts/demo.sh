#!/usr/bin/env bash
# The first command of the README: builds if needed, then runs `hybrid-smc demo`
# (simulator + controller as two processes over DDS, the paper scenario with a setpoint
# change half-way) inside a private network namespace. Exit 0 only if it converged.
#   launch-scripts/demo.sh                 # real time
#   launch-scripts/demo.sh --lockstep      # deterministic lock-step
#   launch-scripts/demo.sh --help
set -euo pipefail
. "$(dirname "$0")/common.sh"
ensure_built
cd "$ROOT"
netns "$BIN" demo "$@"
