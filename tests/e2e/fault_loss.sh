#!/usr/bin/env bash
# Message loss and delay (issue 5): simulator + controller under netns-run with random
# UDP loss (nftables inside the namespace) of 1 %, 5 %, 20 % and measurement delays of
# 1 ms and 5 ms (sim sensors.delay_s). Prints the degradation table (settle time, force
# error, s1, joint speed, command gaps) and FAILS if any published torque is non-finite
# or beyond its limit, a node dies, or no torque is published. Extra arguments go to
# tests/python/fault_loss.py (e.g. --require-joint-limits once the node has the supervisor).
. "$(dirname "$0")/lib/env.sh"
need_peer
command -v nft >/dev/null || fail "nft not installed (Debian nftables; tests/setup.sh installs it)"
[ "$(id -u)" = 0 ] || fail "needs root (nft inside the namespace)"
"$BIN" sim --print-params | grep -q "sensors.delay_s" || fail "the sim node has no sensors.delay_s option"
run_peer 420 5 fault_loss.py --logdir "$LOGDIR" --json "$LOGDIR/result.json" "$@"
