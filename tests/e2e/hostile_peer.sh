#!/usr/bin/env bash
# Hostile Python cyclonedds peer against the real controller (issue 5): NaN/Inf, wrong
# lengths, wrong/unknown/duplicated names, out-of-order stamps, unknown wrench frame,
# 20 kHz bursts, absurd setpoints. Passes only if the controller stays up, every torque
# it publishes is finite and within limits, and /diagnostics counts each rejection.
# Fails loudly (never passes vacuously) when the binary, the venv or cyclonedds is missing.
set -euo pipefail
ROOT=$(d=$(cd "$(dirname "$0")" && pwd); while [ "$d" != / ] && ! [ -f "$d/Cargo.toml" -a -d "$d/crates" ]; do d=$(dirname "$d"); done; echo "$d")
NETNS_RUN=${NETNS_RUN:-$ROOT/../shared/tools/netns-run}
BIN=${HYBRID_SMC_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/hybrid-smc}
PY=${PYTHON:-$ROOT/.venv/bin/python}
fail() { echo "hostile_peer.sh: FAIL: $*" >&2; exit 1; }
[ -x "$BIN" ] || fail "no executable $BIN (build with cargo build --release)"
[ -x "$NETNS_RUN" ] || fail "no netns-run at $NETNS_RUN"
[ -x "$PY" ] || fail "no python at $PY (run tests/setup.sh; tests/requirements.txt must list cyclonedds)"
"$PY" -c "import cyclonedds" 2>/dev/null || fail "$PY cannot import cyclonedds (tests/requirements.txt)"
"$BIN" controller --print-params >/dev/null || fail "$BIN has no 'controller' subcommand"
LOG=$(mktemp /tmp/hostile_controller.XXXXXX.log)
set +e
timeout --kill-after=10 180 "$NETNS_RUN" "$PY" "$ROOT/tests/python/hostile_peer.py" --bin "$BIN" --log "$LOG" "$@"
rc=$?
set -e
if [ $rc -ne 0 ]; then
  echo "--- controller log (tail) ---"; tail -40 "$LOG"
  fail "hostile peer exit $rc"
fi
rm -f "$LOG"
echo "hostile_peer.sh: pass"
