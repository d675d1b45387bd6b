#!/usr/bin/env bash
# ros2 param set at run time (issue 4 item 5), real processes under netns-run: the
# simulator and the controller converge; `hybrid-smc param get/set` (a ros2-client
# parameter client) changes live gains (get returns them, the control thread applies
# them between steps, the loop converges again) and setpoint limits (a lowered
# limits.force_max refuses a setpoint, limits.ramp_policy refuse/stretch refuses or
# stretches a too-fast step); out-of-range, cross-parameter and start-only values are
# refused with the reason. ≈ 15 s.
set -euo pipefail
ROOT=$(d=$(cd "$(dirname "$0")" && pwd); while [ "$d" != / ] && ! [ -f "$d/Cargo.toml" -a -d "$d/crates" ]; do d=$(dirname "$d"); done; echo "$d")
NETNS_RUN=${NETNS_RUN:-$ROOT/../shared/tools/netns-run}
BIN=${HYBRID_SMC_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/hybrid-smc}
PY=${PYTHON:-$ROOT/.venv/bin/python}
fail() { echo "live_params.sh: FAIL: $*" >&2; exit 1; }
[ -x "$BIN" ] || fail "no executable $BIN (cargo build --release)"
[ -x "$NETNS_RUN" ] || fail "no netns-run at $NETNS_RUN"
[ -x "$PY" ] || fail "no python at $PY (tests/setup.sh)"
"$PY" -c "import cyclonedds" 2>/dev/null || fail "$PY cannot import cyclonedds (tests/requirements.txt)"
LOGDIR=$(mktemp -d /tmp/live_params.XXXXXX)
set +e
timeout --kill-after=10 150 "$NETNS_RUN" "$PY" "$ROOT/tests/python/live_params.py" --bin "$BIN" \
  --logdir "$LOGDIR" "$@"
rc=$?
set -e
if [ $rc -ne 0 ]; then
  for f in "$LOGDIR"/*.log; do echo "--- $f (tail)"; tail -15 "$f"; done
  fail "exit $rc"
fi
rm -rf "$LOGDIR"
echo "live_params.sh: pass"
