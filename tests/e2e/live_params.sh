#!/usr/bin/env bash
# ros2 param set at run time (issue 4 item 5), real processes under netns-run: the
# simulator and the controller converge; `hybrid-smc param get/set` (a ros2-client
# parameter client) changes live gains (get returns them, the control thread applies
# them between steps, the loop converges again) and setpoint limits (a lowered
# limits.force_max refuses a setpoint, limits.ramp_policy refuse/stretch refuses or
# stretches a too-fast step); out-of-range, cross-parameter and start-only values are
# refused with the reason. ≈ 15 s.
. "$(dirname "$0")/lib/env.sh"
need_peer
run_peer 150 15 live_params.py --logdir "$LOGDIR" "$@"
