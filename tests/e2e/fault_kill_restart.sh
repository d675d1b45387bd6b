#!/usr/bin/env bash
# Fault test (issue 5), real processes under netns-run: SIGKILL the simulator mid-run →
# the controller reports its safe reaction within 2× the watchdog age; a re-arm through
# the ~/rearm service (std_srvs/Trigger, `hybrid-smc call rearm`) is refused with the
# reason; restart the simulator → no silent resume, re-arm through the service accepted,
# converge again; then SIGKILL/restart the controller → the simulator keeps integrating
# (re-arms there through the /hybrid_smc/rearm topic, std_msgs/Empty).
set -euo pipefail
ROOT=$(d=$(cd "$(dirname "$0")" && pwd); while [ "$d" != / ] && ! [ -f "$d/Cargo.toml" -a -d "$d/crates" ]; do d=$(dirname "$d"); done; echo "$d")
NETNS_RUN=${NETNS_RUN:-$ROOT/../shared/tools/netns-run}
BIN=${HYBRID_SMC_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/hybrid-smc}
PY=${PYTHON:-$ROOT/.venv/bin/python}
fail() { echo "fault_kill_restart.sh: FAIL: $*" >&2; exit 1; }
[ -x "$BIN" ] || fail "no executable $BIN (cargo build --release)"
[ -x "$NETNS_RUN" ] || fail "no netns-run at $NETNS_RUN"
[ -x "$PY" ] || fail "no python at $PY (tests/setup.sh)"
"$PY" -c "import cyclonedds" 2>/dev/null || fail "$PY cannot import cyclonedds (tests/requirements.txt)"
LOGDIR=$(mktemp -d /tmp/fault_kr.XXXXXX)
set +e
timeout --kill-after=10 150 "$NETNS_RUN" "$PY" "$ROOT/tests/python/fault_kill_restart.py" --bin "$BIN" \
  --parts sim,controller --logdir "$LOGDIR" "$@"
rc=$?
set -e
if [ $rc -ne 0 ]; then
  for f in "$LOGDIR"/*.log; do echo "--- $f (tail)"; tail -15 "$f"; done
  fail "exit $rc"
fi
rm -rf "$LOGDIR"
echo "fault_kill_restart.sh: pass"
