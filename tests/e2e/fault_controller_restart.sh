#!/usr/bin/env bash
# Fault test (issue 5), real processes under netns-run: SIGKILL the controller mid-run →
# the simulator keeps integrating and publishing; restart the controller → it picks up
# the running simulator (no simulator restart). Every torque finite and within limits,
# both nodes exit 0 on SIGINT. Fails loudly when the binary, venv or cyclonedds is missing.
# The simulator runs with its default drive-side command watchdog (command_timeout 0.1 s:
# it holds the arm while no controller commands it), so the restarted controller must
# reconverge (--require-reconverge). The simulator-kill half is fault_kill_restart.sh.
. "$(dirname "$0")/lib/env.sh"
need_peer
run_peer 150 15 fault_kill_restart.py --parts controller --logdir "$LOGDIR" --require-reconverge "$@"
