#!/usr/bin/env bash
# Hostile Python cyclonedds peer against the real controller (issue 5): NaN/Inf, wrong
# lengths, wrong/unknown/duplicated names, out-of-order stamps, unknown wrench frame,
# 20 kHz bursts, absurd setpoints. Passes only if the controller stays up, every torque
# it publishes is finite and within limits, and /diagnostics counts each rejection.
# Fails loudly (never passes vacuously) when the binary, the venv or cyclonedds is missing.
. "$(dirname "$0")/lib/env.sh"
need_peer
"$BIN" controller --print-params >/dev/null || fail "$BIN has no 'controller' subcommand"
run_peer 180 40 hostile_peer.py --log "$LOGDIR/controller.log" "$@"
