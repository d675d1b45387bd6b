#!/usr/bin/env bash
# The std_srvs/Trigger services (simulator ~/reset, controller ~/rearm) in BOTH ROS 2
# service request layouts in one run: a Cyclone DDS Python client calls them exactly as
# rmw_cyclonedds would (16-byte request header {guid, seq}; `ros2 service call` on
# rmw_cyclonedds_cpp) and must get exactly one reply with its own guid and seq, while
# `hybrid-smc call` (ros2-client, rmw_fastrtps' layout) calls the same services alongside;
# each request must be executed once, in its layout (tests/python/services_cyclone.py).
# Everything DDS runs in ONE netns-run namespace. Extra arguments go to the peer:
# `--expect-guid-xor 1` must make it fail. Cost ≈ 5 s; bounded: namespace 40 s.
. "$(dirname "$0")/lib/env.sh"
need_peer
cd "$ROOT"
export BIN PY LOGDIR
t0=$(date +%s)
set +e
timeout --kill-after=5 40 "$NETNS_RUN" bash -c '
  cd "'"$ROOT"'"
  export RUST_LOG=info   # the nodes log one line per served request, with its layout
  "$BIN" sim --ros-args --params-file config/sim.yaml 2>"$LOGDIR/sim.log" & sim=$!
  sleep 0.5
  "$BIN" controller --ros-args --params-file config/controller.yaml 2>"$LOGDIR/controller.log" & ctl=$!
  timeout 30 "$PY" tests/python/services_cyclone.py --bin "$BIN" --sim-log "$LOGDIR/sim.log" --ctl-log "$LOGDIR/controller.log" "$@"; rc=$?
  kill -0 $ctl 2>/dev/null || { echo "controller died"; rc=1; }
  kill -0 $sim 2>/dev/null || { echo "simulator died"; rc=1; }
  kill -INT $ctl $sim 2>/dev/null; wait
  exit $rc' services_cyclone "$@"
rc=$?
set -e
t1=$(date +%s)
if [ $rc -ne 0 ]; then
  for f in "$LOGDIR"/*.log; do echo "--- $f (tail)"; tail -15 "$f"; done
  rm -rf "$LOGDIR"
  echo "services_cyclone: FAIL (exit $rc, $((t1-t0)) s)"
  exit 1
fi
rm -rf "$LOGDIR"
echo "services_cyclone: PASS ($((t1-t0)) s)"
