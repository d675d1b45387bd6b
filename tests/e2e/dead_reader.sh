#!/usr/bin/env bash
# A dead reliable command subscriber never stalls the torque stream (issue 11), real
# processes under netns-run: SIGKILL a reliable Cyclone subscriber of
# /effort_controller/commands, then the simulator; the commands keep reaching another
# reader at ≥ 95 % of the periods for 12 s each (past the 8.2 s at which RustDDS's send
# window used to fill), the controller reports no failed publish and latches no limit
# fault. RUSTDDS_KEEP_LAST_REPLACE=0 reproduces the stall (docs/SAFETY.md).
. "$(dirname "$0")/lib/env.sh"
need_peer
run_peer 100 30 dead_reader.py --logdir "$LOGDIR" "$@"
