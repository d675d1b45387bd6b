# Sourced by the e2e scripts that start the nodes (tests/e2e/*.sh; this folder is not run
# by tests/run-all.sh). Finds the repo root, the release binary, netns-run and the test
# venv, and makes a missing piece a loud failure, never a vacuous pass.
#   NAME ROOT NETNS_RUN BIN PY LOGDIR   fail MSG   need_peer   run_peer SECS TAIL SCRIPT ARGS...
set -euo pipefail
NAME=$(basename "$0")
ROOT=$(d=$(cd "$(dirname "$0")" && pwd); while [ "$d" != / ] && ! [ -f "$d/Cargo.toml" -a -d "$d/crates" ]; do d=$(dirname "$d"); done; echo "$d")
NETNS_RUN=${NETNS_RUN:-$ROOT/../shared/tools/netns-run}
BIN=${HYBRID_SMC_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/hybrid-smc}
PY=${PYTHON:-$ROOT/.venv/bin/python}
fail() { echo "$NAME: FAIL: $*" >&2; exit 1; }

# The binary, netns-run and a venv with cyclonedds (tests/setup.sh makes it).
need_peer() {
  [ -x "$BIN" ] || fail "no executable $BIN (cargo build --release)"
  [ -x "$NETNS_RUN" ] || fail "no netns-run at $NETNS_RUN"
  [ -x "$PY" ] || fail "no python at $PY (tests/setup.sh)"
  "$PY" -c "import cyclonedds" 2>/dev/null || fail "$PY cannot import cyclonedds (tests/requirements.txt)"
  LOGDIR=$(mktemp -d "/tmp/${NAME%.sh}.XXXXXX")
}

# run_peer SECS TAIL SCRIPT ARGS...: tests/python/SCRIPT --bin $BIN ARGS inside one
# netns-run (the peer starts the nodes itself), bounded by SECS; on failure the last TAIL
# lines of every log in $LOGDIR, then exit 1; on success $LOGDIR is removed.
run_peer() {
  local secs=$1 tail_n=$2 script=$3 rc
  shift 3
  set +e
  timeout --kill-after=10 "$secs" "$NETNS_RUN" "$PY" "$ROOT/tests/python/$script" --bin "$BIN" "$@"
  rc=$?
  set -e
  if [ $rc -ne 0 ]; then
    for f in "$LOGDIR"/*.log; do [ -f "$f" ] && { echo "--- $f (tail)"; tail -"$tail_n" "$f"; }; done
    fail "exit $rc"
  fi
  rm -rf "$LOGDIR"
  echo "$NAME: pass"
}
