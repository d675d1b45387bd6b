#!/usr/bin/env bash
# End to end over DDS: hybrid-smc sim + controller (real processes) and a Cyclone DDS
# Python peer that publishes setpoints as `ros2 topic pub` would and asserts
# convergence; then the same with hostile inputs. Bounded in time; start-up staggered.
set -uo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
NETNS_RUN="${NETNS_RUN:-$ROOT/../shared/tools/netns-run}"
BIN="${HYBRID_SMC_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/hybrid-smc}"
PY="$ROOT/.venv/bin/python"
[ -x "$BIN" ] || { echo "ros_peer: no binary at $BIN (cargo build --release)"; exit 1; }
[ -x "$PY" ] && "$PY" -c "import cyclonedds" 2>/dev/null || { echo "ros_peer: no .venv with cyclonedds (tests/setup.sh)"; exit 1; }
[ -x "$NETNS_RUN" ] || { echo "ros_peer: netns-run not found"; exit 1; }
export BIN PY
run_case() {
  local mode=$1 trig=$2 extra=$3
  echo "== ros_peer: sim $mode, controller $trig $extra"
  timeout 120 "$NETNS_RUN" bash -c '
    cd "'"$ROOT"'"
    export RUST_LOG=warn
    "$BIN" sim --ros-args --params-file config/sim.yaml -p mode:='"$mode"' & sim=$!
    sleep 0.5
    # watchdog 0.25 s: this VM freezes now and then for 0.1-0.3 s (the watchdog is the
    # fault_* tests subject)
    "$BIN" controller --ros-args --params-file config/controller.yaml -p trigger:='"$trig"' -p watchdog.max_age:=0.25 & ctl=$!
    sleep 0.5
    (cd tests/python && timeout 90 "$PY" ros_peer.py '"$extra"'); rc=$?
    kill -0 $ctl 2>/dev/null || { echo "controller died"; rc=1; }
    kill -INT $ctl $sim 2>/dev/null; wait
    exit $rc'
}
run_case realtime timer "" || exit 1
run_case lockstep measurement "--hostile" || exit 1
echo "ros_peer: PASS"
