#!/usr/bin/env bash
# Fault test (issue 5), real processes under netns-run: SIGKILL the controller mid-run →
# the simulator keeps integrating and publishing; restart the controller → it picks up
# the running simulator (no simulator restart). Every torque finite and within limits,
# both nodes exit 0 on SIGINT. Fails loudly when the binary, venv or cyclonedds is missing.
# The simulator runs with its default drive-side command watchdog (command_timeout 0.1 s:
# it holds the arm while no controller commands it), so the restarted controller must
# reconverge (--require-reconverge). The simulator-kill half is fault_kill_restart.sh.
set -euo pipefail
ROOT=$(d=$(cd "$(dirname "$0")" && pwd); while [ "$d" != / ] && ! [ -f "$d/Cargo.toml" -a -d "$d/crates" ]; do d=$(dirname "$d"); done; echo "$d")
NETNS_RUN=${NETNS_RUN:-$ROOT/../shared/tools/netns-run}
BIN=${HYBRID_SMC_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/hybrid-smc}
PY=${PYTHON:-$ROOT/.venv/bin/python}
fail() { echo "fault_controller_restart.sh: FAIL: $*" >&2; exit 1; }
[ -x "$BIN" ] || fail "no executable $BIN (cargo build --release)"
[ -x "$NETNS_RUN" ] || fail "no netns-run at $NETNS_RUN"
[ -x "$PY" ] || fail "no python at $PY (tests/setup.sh)"
"$PY" -c "import cyclonedds" 2>/dev/null || fail "$PY cannot import cyclonedds (tests/requirements.txt)"
LOGDIR=$(mktemp -d /tmp/fault_ctl.XXXXXX)
set +e
timeout --kill-after=10 150 "$NETNS_RUN" "$PY" "$ROOT/tests/python/fault_kill_restart.py" --bin "$BIN" \
  --parts controller --logdir "$LOGDIR" --require-reconverge "$@"
rc=$?
set -e
if [ $rc -ne 0 ]; then
  for f in "$LOGDIR"/*.log; do echo "--- $f (tail)"; tail -15 "$f"; done
  fail "exit $rc"
fi
rm -rf "$LOGDIR"
echo "fault_controller_restart.sh: pass"
