#!/usr/bin/env bash
# Message loss and delay (issue 5): simulator + controller under netns-run with random
# UDP loss (nftables inside the namespace) of 1 %, 5 %, 20 % and measurement delays of
# 1 ms and 5 ms (sim sensors.delay_s). Prints the degradation table (settle time, force
# error, s1, joint speed, command gaps) and FAILS if any published torque is non-finite
# or beyond its limit, a node dies, or no torque is published. Extra arguments go to
# tests/python/fault_loss.py (e.g. --require-joint-limits once the node has the supervisor).
set -euo pipefail
ROOT=$(d=$(cd "$(dirname "$0")" && pwd); while [ "$d" != / ] && ! [ -f "$d/Cargo.toml" -a -d "$d/crates" ]; do d=$(dirname "$d"); done; echo "$d")
NETNS_RUN=${NETNS_RUN:-$ROOT/../shared/tools/netns-run}
BIN=${HYBRID_SMC_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/hybrid-smc}
PY=${PYTHON:-$ROOT/.venv/bin/python}
fail() { echo "fault_loss.sh: FAIL: $*" >&2; exit 1; }
[ -x "$BIN" ] || fail "no executable $BIN (cargo build --release)"
[ -x "$NETNS_RUN" ] || fail "no netns-run at $NETNS_RUN"
[ -x "$PY" ] || fail "no python at $PY (tests/setup.sh)"
"$PY" -c "import cyclonedds" 2>/dev/null || fail "$PY cannot import cyclonedds (tests/requirements.txt)"
command -v nft >/dev/null || fail "nft not installed (Debian nftables; tests/setup.sh installs it)"
[ "$(id -u)" = 0 ] || fail "needs root (nft inside the namespace)"
"$BIN" sim --print-params | grep -q "sensors.delay_s" || fail "the sim node has no sensors.delay_s option"
LOGDIR=$(mktemp -d /tmp/fault_loss.XXXXXX)
set +e
timeout --kill-after=10 420 "$NETNS_RUN" "$PY" "$ROOT/tests/python/fault_loss.py" --bin "$BIN" --logdir "$LOGDIR" \
  --json "$LOGDIR/result.json" "$@"
rc=$?
set -e
if [ $rc -ne 0 ]; then
  for f in "$LOGDIR"/*.log; do echo "--- $f (tail)"; tail -5 "$f"; done
  fail "exit $rc"
fi
rm -rf "$LOGDIR"
echo "fault_loss.sh: pass"
