#!/usr/bin/env bash
# System benchmarks of the ROS 2 nodes (real processes over DDS, inside netns-run), with
# the bare-C floor loop-jitter.c and ddsperf measured in the same run.
#   crates/node/benches/ros_bench.sh [SECONDS] [OUT_DIR]
# Needs: a release build (target/release/hybrid-smc or $HYBRID_SMC_BIN), cc, ddsperf
# (Debian cyclonedds-tools) for the round-trip reference.
set -uo pipefail
cd "$(dirname "$0")/../../.."
ROOT=$(pwd)
SECS=${1:-60}
OUT=${2:-/tmp/hybrid-smc-bench}
mkdir -p "$OUT"
NETNS_RUN="${NETNS_RUN:-$ROOT/../shared/tools/netns-run}"
BIN="${HYBRID_SMC_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/hybrid-smc}"
JIT=/tmp/loop-jitter
cc -O2 "${LOOP_JITTER_SRC:-$ROOT/../shared/tools/anchors/loop-jitter.c}" -o $JIT
export BIN JIT SECS OUT RUST_LOG=warn
run_rate() {  # RATE: controller + realtime sim at RATE for SECS, loop-jitter beside it
  local rate=$1
  "$NETNS_RUN" bash -c '
    cd "'"$ROOT"'"
    "$BIN" sim --ros-args --params-file config/sim.yaml -p rate_hz:='"$rate"' & sim=$!
    sleep 0.5
    HYBRID_SMC_BENCH_REPORT=$OUT/controller-'"$rate"'.json "$BIN" controller --ros-args --params-file config/controller.yaml \
        -p rate_hz:='"$rate"' -p watchdog.max_age:=0.5 & ctl=$!
    sleep 2
    c0=$(awk "{print \$14+\$15}" /proc/$ctl/stat)
    $JIT '"$rate"' $SECS > $OUT/loop-jitter-'"$rate"'.txt
    c1=$(awk "{print \$14+\$15}" /proc/$ctl/stat)
    rss=$(awk "/VmRSS/{print \$2}" /proc/$ctl/status)
    echo "{\"controller_cpu_percent\": $(echo "scale=2; ($c1-$c0)*100/$(getconf CLK_TCK)/$SECS" | bc), \"controller_rss_kb\": $rss}" > $OUT/cpu-'"$rate"'.json
    kill -INT $ctl; sleep 0.5; kill -INT $sim; wait'
}
run_rate 1000
run_rate 5000
# lock-step round trip sim -> controller -> sim, and ddsperf ping-pong in the same namespace
"$NETNS_RUN" bash -c '
  cd "'"$ROOT"'"
  HYBRID_SMC_SIM_BENCH_REPORT=$OUT/sim-lockstep.json "$BIN" sim --ros-args --params-file config/sim.yaml -p mode:=lockstep -p plant.viscous:=[] -p dt:=0.001 & sim=$!
  sleep 0.5
  "$BIN" controller --ros-args --params-file config/controller.yaml -p trigger:=measurement & ctl=$!
  sleep 10
  kill -INT $ctl; sleep 0.3; kill -INT $sim; wait
  ddsperf -D 10 pong > /dev/null 2>&1 & pong=$!
  sleep 0.5
  ddsperf -D 10 ping 200Hz > $OUT/ddsperf.txt 2>&1
  kill $pong 2>/dev/null; wait'
echo "== results in $OUT"
for f in "$OUT"/*; do echo "--- $(basename "$f")"; cat "$f"; done
