#!/usr/bin/env bash
# The controller's parameter services answer over DDS (ros2-client's Fast DDS request
# layout, as `ros2 param get` with rmw_fastrtps): a value given with -p comes back, a
# wrong expectation fails. Guards the polled spinner (crates/node/src/dds.rs). ~3 s.
set -uo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
NETNS_RUN="${NETNS_RUN:-$ROOT/../shared/tools/netns-run}"
TD="${CARGO_TARGET_DIR:-$ROOT/target}/release"
BIN="${HYBRID_SMC_BIN:-$TD/hybrid-smc}"
PROBE="$TD/examples/param_probe"
[ -x "$BIN" ] || { echo "ros_params: no binary at $BIN (cargo build --release)"; exit 77; }
[ -x "$PROBE" ] || { echo "ros_params: no $PROBE (cargo build --release -p node --examples)"; exit 77; }
[ -x "$NETNS_RUN" ] || { echo "ros_params: netns-run not found"; exit 77; }
export BIN PROBE
timeout 60 "$NETNS_RUN" bash -c '
  cd "'"$ROOT"'"
  export RUST_LOG=warn
  "$BIN" controller --ros-args --params-file config/controller.yaml -p rate_hz:=500.0 & ctl=$!
  sleep 0.5
  rc=0
  "$PROBE" /hybrid_smc_controller rate_hz 500 15 || { echo "ros_params: FAIL: rate_hz not answered as 500"; rc=1; }
  if "$PROBE" /hybrid_smc_controller rate_hz 1000 5 2>/dev/null; then echo "ros_params: FAIL: probe accepted a wrong value"; rc=1; fi
  kill -0 $ctl 2>/dev/null || { echo "ros_params: FAIL: controller died"; rc=1; }
  kill -INT $ctl; wait
  exit $rc' || exit 1
echo "ros_params: PASS"
