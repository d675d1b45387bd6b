#!/usr/bin/env bash
# Fault test (issue 5), real processes under netns-run: SIGKILL the simulator mid-run →
# the controller reports its safe reaction within 2× the watchdog age; a re-arm through
# the ~/rearm service (std_srvs/Trigger, `hybrid-smc call rearm`) is refused with the
# reason; restart the simulator → no silent resume, re-arm through the service accepted,
# converge again; then SIGKILL/restart the controller → the simulator keeps integrating
# (re-arms there through the /hybrid_smc/rearm topic, std_msgs/Empty).
. "$(dirname "$0")/lib/env.sh"
need_peer
run_peer 150 15 fault_kill_restart.py --parts sim,controller --logdir "$LOGDIR" "$@"
