#!/usr/bin/env bash
# System benchmarks of the ROS 2 nodes (real processes over DDS, inside netns-run), with
# the bare-C floor loop-jitter.c and ddsperf measured in the same run.
#   crates/node/benches/ros_bench.sh [SECONDS] [OUT_DIR]
# Needs: a release build (target/release/hybrid-smc or $HYBRID_SMC_BIN), cc, ddsperf
# (Debian cyclonedds-tools) for the round-trip reference, python3 for the summary.
# PARTS (default "loop rt") picks the parts: loop = the 1 kHz and 5 kHz control loops
# with loop-jitter.c, rt = the round trips with ddsperf. Takes about 2 × SECONDS + 90 s. The summary (summary.txt) puts every figure next to its
# same-run reference; the machine load (uptime) is recorded before each part.
set -uo pipefail
cd "$(dirname "$0")/../../.."
ROOT=$(pwd)
SECS=${1:-60}
OUT=${2:-/tmp/hybrid-smc-bench}
RT_SECS=${RT_SECS:-5}     # each round-trip measurement
RT_ROUNDS=${RT_ROUNDS:-3} # alternating rounds of ours and ddsperf's
PARTS=${PARTS:-loop rt}
has_part() { case " $PARTS " in *" $1 "*) return 0;; esac; return 1; }
mkdir -p "$OUT"
rm -f "$OUT"/*.json "$OUT"/*.txt
NETNS_RUN="${NETNS_RUN:-$ROOT/../shared/tools/netns-run}"
BIN="${HYBRID_SMC_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/hybrid-smc}"
JIT=/tmp/loop-jitter
cc -O2 "${LOOP_JITTER_SRC:-$ROOT/../shared/tools/anchors/loop-jitter.c}" -o $JIT
# CTL_FLAGS: extra controller flags for the loop parts, e.g. "--rt-priority 80 --lock-memory"
CTL_FLAGS=${CTL_FLAGS:-}
# JIT_ARGS: extra arguments of the C floor, "fifo" = SCHED_FIFO 80 (the controller tries
# SCHED_FIFO 50 by default, so that is the like-for-like floor when it gets it)
JIT_ARGS=${JIT_ARGS:-}
# CTL_PARAMS: extra controller parameters (loop and round-trip parts), e.g. "-p rt.priority:=0"
CTL_PARAMS=${CTL_PARAMS:-}
export BIN JIT SECS OUT CTL_FLAGS CTL_PARAMS JIT_ARGS PARTS RUST_LOG=warn
load() { echo "$1: $(uptime)" >> "$OUT/load.txt"; }
# per-thread on-CPU time (ns, /proc/<pid>/task/*/schedstat: exact, unlike the tick-sampled
# utime/stime) and voluntary context switches
cat > "$OUT/threads.sh" <<'EOF'
for t in /proc/$1/task/*; do
  echo "$(basename $t) $(tr ' ' _ < $t/comm) $(awk '{print $1}' $t/schedstat) $(awk '/^voluntary_ctxt_switches/{print $2}' $t/status)"
done
EOF
run_rate() {  # RATE: controller + realtime sim at RATE for SECS, loop-jitter beside it
  local rate=$1
  load "loop $rate Hz"
  "$NETNS_RUN" bash -c '
    cd "'"$ROOT"'"
    "$BIN" sim --ros-args --params-file config/sim.yaml -p rate_hz:='"$rate"' & sim=$!
    sleep 0.5
    HYBRID_SMC_BENCH_REPORT=$OUT/controller-'"$rate"'.json "$BIN" controller $CTL_FLAGS --ros-args --params-file config/controller.yaml \
        -p rate_hz:='"$rate"' -p watchdog.max_age:=0.5 $CTL_PARAMS & ctl=$!
    sleep 2
    c0=$(awk "{print \$14+\$15}" /proc/$ctl/stat); bash $OUT/threads.sh $ctl | sort > $OUT/.t0
    $JIT '"$rate"' $SECS $JIT_ARGS > $OUT/loop-jitter-'"$rate"'.txt
    c1=$(awk "{print \$14+\$15}" /proc/$ctl/stat); bash $OUT/threads.sh $ctl | sort > $OUT/.t1
    rss=$(awk "/VmRSS/{print \$2}" /proc/$ctl/status)
    join $OUT/.t0 $OUT/.t1 | awk -v s=$SECS "{printf \"%-16s %6.2f %% %7.0f wake-ups/s\n\", \$2, (\$6-\$3)/1e7/s, (\$7-\$4)/s; t+=(\$6-\$3)/1e7/s} END {printf \"total            %6.2f %%\n\", t}" > $OUT/threads-'"$rate"'.txt
    sched=$(awk "/^total/{print \$2}" $OUT/threads-'"$rate"'.txt)
    echo "{\"controller_cpu_percent\": $(echo "scale=2; ($c1-$c0)*100/$(getconf CLK_TCK)/$SECS" | bc), \"controller_cpu_percent_schedstat\": $sched, \"controller_rss_kb\": $rss}" > $OUT/cpu-'"$rate"'.json
    kill -INT $ctl; sleep 0.5; kill -INT $sim; wait'
}
if has_part loop; then
  run_rate 1000
  run_rate 5000
fi
# Round trip sim -> controller -> sim (lock-step: the sim steps once per command and
# publishes wrench + joint state; the controller steps once per joint state) against
# ddsperf ping-pong, in alternating rounds, each both back-to-back and paced at 200 Hz
# (ddsperf's usual rate; on this VM an idle period before each message costs wake-ups).
lockstep() {  # PACE_HZ (0 = back-to-back) TAG
  "$NETNS_RUN" bash -c '
    cd "'"$ROOT"'"
    HYBRID_SMC_SIM_BENCH_REPORT=$OUT/rt-'"$2"'.json "$BIN" sim --ros-args --params-file config/sim.yaml -p mode:=lockstep \
        -p plant.viscous:=[] -p dt:=0.001 '"$([ "$1" != 0 ] && echo "-p lockstep_pace_hz:=$1")"' & sim=$!
    sleep 0.5
    HYBRID_SMC_BENCH_REPORT=$OUT/rt-'"$2"'-controller.json "$BIN" controller --ros-args --params-file config/controller.yaml -p trigger:=measurement $CTL_PARAMS & ctl=$!
    sleep '"$RT_SECS"'
    kill -INT $ctl; sleep 0.3; kill -INT $sim; wait'
}
ddsperf_pp() {  # RATE ("" = back-to-back, "200Hz") TAG
  "$NETNS_RUN" bash -c '
    ddsperf -D '"$((RT_SECS + 1))"' pong > /dev/null 2>&1 & pong=$!
    sleep 0.5
    ddsperf -D '"$RT_SECS"' ping '"$1"' > $OUT/ddsperf-'"$2"'.txt 2>&1
    kill $pong 2>/dev/null; wait'
}
has_part rt || RT_ROUNDS=0
for r in $(seq 1 "$RT_ROUNDS"); do
  load "round trip, round $r"
  lockstep 0 b2b-$r
  ddsperf_pp "" b2b-$r
  lockstep 200 200hz-$r
  ddsperf_pp 200Hz 200hz-$r
done
python3 - "$OUT" > "$OUT/summary.txt" <<'EOF'
import glob, json, os, re, statistics, sys
out = sys.argv[1]
def js(p):
    try:
        return json.load(open(os.path.join(out, p)))
    except Exception:
        return None
def jitter(rate):
    try:
        t = open(os.path.join(out, f"loop-jitter-{rate}.txt")).read()
    except OSError:
        return None
    m = re.search(r"p50 ([\d.]+) p99 ([\d.]+).*overruns (\d+)", t)
    return tuple(float(x) for x in m.groups()) if m else None
def ddsperf_p50(path):
    # median of the per-second 50% figures (the first second includes matching)
    v = [float(x) for x in re.findall(r" 50% ([\d.]+)us", open(path).read())][1:]
    return statistics.median(v) if v else None
print(open(os.path.join(out, "load.txt")).read())
for rate in (1000, 5000):
    c, j, cpu = js(f"controller-{rate}.json"), jitter(rate), js(f"cpu-{rate}.json")
    if not c or not j:
        if "loop" in os.environ.get("PARTS", "loop rt").split():
            print(f"{rate} Hz: missing results")
        continue
    P = 1e6 / rate
    print(f"{rate} Hz: lateness p50 {c['lateness_us']['p50']} / p99 {c['lateness_us']['p99']} us, {c['overruns']} overruns;"
          f" loop-jitter.c p50 {j[0]} / p99 {j[1]} us, {int(j[2])} overruns -> ratio p50 {c['lateness_us']['p50']/max(j[0],1e-9):.2f}x,"
          f" p99 {c['lateness_us']['p99']/max(j[1],1e-9):.2f}x, overruns {c['overruns']/max(j[2],1):.2f}x")
    print(f"  arrival -> torque published p50 {c['age_us']['p50']} / p99 {c['age_us']['p99']} us (target p99 <= {P + 50:.0f} us);"
          f" phase locked: {c.get('phase_locked')}; compute p50 {c['compute_us']['p50']} / p99 {c['compute_us']['p99']} us")
    if 'js_write_to_receive_us' in c:
        print(f"  joint state: sim write -> RustDDS receive p50 {c['js_write_to_receive_us']['p50']} us, receive -> control thread p50 {c['js_receive_to_take_us']['p50']} us")
    if cpu:
        print(f"  CPU {cpu['controller_cpu_percent']} % (utime+stime), {cpu.get('controller_cpu_percent_schedstat')} % (schedstat); RSS {cpu['controller_rss_kb']/1024:.1f} MB")
for mode in ("b2b", "200hz"):
    ours, ref = [], []
    for f in sorted(glob.glob(os.path.join(out, f"rt-{mode}-[0-9].json"))):
        ours.append(json.load(open(f))["lockstep_round_trip_us"]["p50"])
    for f in sorted(glob.glob(os.path.join(out, f"ddsperf-{mode}-*.txt"))):
        v = ddsperf_p50(f)
        if v is not None:
            ref.append(v)
    for f in sorted(glob.glob(os.path.join(out, f"rt-{mode}-[0-9].json"))):
        s, c = json.load(open(f)), js(os.path.basename(f).replace(".json", "-controller.json")) or {}
        hops = f"sim -> controller write->receive p50 {c.get('js_write_to_receive_us', {}).get('p50')} us, controller -> sim {s.get('cmd_write_to_receive_us', {}).get('p50')} us"
        if 'dds_fast_sends' in s:
            hops += f"; sent from the writing thread / via the event loop: sim {s['dds_fast_sends']}/{s['dds_event_loop_sends']}, controller {c.get('dds_fast_sends')}/{c.get('dds_event_loop_sends')}"
        print(f"  {os.path.basename(f)}: {hops}")
    if ours and ref:
        ratios = [a / b for a, b in zip(ours, ref)]
        print(f"round trip {mode}: ours p50 per round {ours} us, ddsperf p50 {[round(x, 1) for x in ref]} us -> ratio per round "
              f"{[round(x, 2) for x in ratios]}, median {statistics.median(ratios):.2f}x (target <= 2x)")
EOF
echo "== results in $OUT"
cat "$OUT/summary.txt"
for f in "$OUT"/threads-*.txt; do [ -f "$f" ] || continue; echo "--- $(basename "$f")"; cat "$f"; done
