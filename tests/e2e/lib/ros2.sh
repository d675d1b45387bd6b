# Shared by the real-ROS 2 e2e tests (tests/e2e/ros2_*.sh): the stock `ros2` CLI, rclpy,
# colcon and ros2 launch of a real ROS 2 Jazzy against the real nodes, on each RMW.
# Source it first thing; it re-executes the calling script inside netns-run (every DDS
# participant of these tests, the ros2 CLI and its daemon included, stays in one private
# network namespace), bounded by ROS2_TEST_TIMEOUT seconds (default 240).
#
#   ROS setup.bash: $HYBRID_SMC_ROS_SETUP (tests/setup.sh runs tests/ros2-setup.sh, run-all.sh
#   exports it), else tests/ros2-setup.sh with HYBRID_SMC_ROS_NO_BUILD=1: a missing ROS 2
#   is a failure, never a skip, and a test never starts the 20-minute build itself.
#   RMWs: $HYBRID_SMC_RMWS (default "rmw_cyclonedds_cpp rmw_fastrtps_cpp").
#
# API (after `. lib/ros2.sh`):
#   ros2_msgs               hybrid_smc_msgs built by colcon (cached by content) and sourced
#   for_each_rmw FN         runs FN once per RMW with RMW_IMPLEMENTATION exported, fresh
#                           LOGDIR/$RMW, the ros2 daemon started before and stopped after
#   start_nodes [SIM_ARGS -- CTL_ARGS]   sim + controller in the background (logs in $RLOG)
#   stop_nodes              SIGINT both, wait; a node that does not exit is a failure
#   r2 NAME SECS [--sigint S] CMD...   (--sigint: stopped by SIGINT after S s, as a user's
#                           Ctrl-C, which is a success: `ros2 topic hz`)
#                           runs CMD (a ros2 command, rclpy script...) bounded by SECS;
#                           stdout in $RLOG/NAME.out, stderr in $RLOG/NAME.err; a non-zero
#                           exit or an unexpected stderr line (lib/ros2-warnings.allow) is a
#                           failed check; returns CMD's exit code (stdin passes through:
#                           `r2 x 30 python3 - <<'PY'` works)
#   check NAME OK DETAIL    records one result (OK = 0 passes)
#   finish                  prints the result table; exit 1 if any check failed
# Results: one TSV line per check in $LOGDIR/results.tsv (rmw, check, ok|FAIL, seconds,
# detail), appended to $HYBRID_SMC_ROS2_RESULTS too when set (docs/ROS2-COMPAT.md).
. "$(dirname "$0")/lib/env.sh"
if [ "${NETNS_RUN_INSIDE:-}" != 1 ]; then
  [ -x "$NETNS_RUN" ] || fail "no netns-run at $NETNS_RUN"
  set +e
  timeout --kill-after=10 "${ROS2_TEST_TIMEOUT:-240}" "$NETNS_RUN" bash "$0" "$@"
  rc=$?
  [ $rc -eq 124 ] && echo "$NAME: FAIL: timed out after ${ROS2_TEST_TIMEOUT:-240} s" >&2
  exit $rc
fi
[ -x "$BIN" ] || fail "no executable $BIN (cargo build --release, or HYBRID_SMC_BIN)"
if [ -z "${HYBRID_SMC_ROS_SETUP:-}" ]; then
  HYBRID_SMC_ROS_SETUP=$(HYBRID_SMC_ROS_NO_BUILD=1 bash "$ROOT/tests/ros2-setup.sh") \
    || fail "no ROS 2 (run tests/setup.sh, which builds it once per machine)"
fi
[ -f "$HYBRID_SMC_ROS_SETUP" ] || fail "ROS 2 setup file $HYBRID_SMC_ROS_SETUP missing"
set +u
# shellcheck disable=SC1090
. "$HYBRID_SMC_ROS_SETUP" || fail "sourcing $HYBRID_SMC_ROS_SETUP failed"
set -u
command -v ros2 >/dev/null || fail "no ros2 after sourcing $HYBRID_SMC_ROS_SETUP"
export HYBRID_SMC_BIN=$BIN            # the launch file's binary
export PYTHONUNBUFFERED=1 RCUTILS_COLORIZED_OUTPUT=0 NO_COLOR=1
export RUST_LOG=${RUST_LOG:-info,rustdds=error,ros2_client=warn}
LOGDIR=$(mktemp -d "/tmp/${NAME%.sh}.XXXXXX")
export ROS_LOG_DIR=$LOGDIR/roslog
RESULTS=$LOGDIR/results.tsv
: >"$RESULTS"
RMW=none
RLOG=$LOGDIR
ALLOW=$ROOT/tests/e2e/lib/ros2-warnings.allow
ROS2_T0=$(date +%s.%N)
SIM_PID=""; CTL_PID=""

now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }
check() {
  local name=$1 ok=$2 detail=${3:-} st=ok
  [ "$ok" = 0 ] || st=FAIL
  printf '%s\t%s\t%s\t%s\t%s\n' "$RMW" "$name" "$st" "${CHECK_SECS:-}" "$detail" | tr -d '\r' >>"$RESULTS"
  echo "$NAME [$RMW] $st $name ${CHECK_SECS:+(${CHECK_SECS} s)} $detail"
  CHECK_SECS=""
}

# Lines of FILE that are not allowed by lib/ros2-warnings.allow (regex per line, # comments).
unexpected_stderr() {
  local pats
  pats=$(grep -v '^\s*#' "$ALLOW" | sed 's/\s\+#.*$//' | grep -v '^\s*$' || true)
  if [ -n "$pats" ]; then grep -v '^\s*$' "$1" | grep -Ev -f <(printf '%s\n' "$pats") || true
  else grep -v '^\s*$' "$1" || true; fi
}

r2() {
  local name=$1 secs=$2 rc t0 bad sig=TERM
  shift 2
  if [ "$1" = --sigint ]; then sig=INT; secs=$2; shift 2; fi
  t0=$(now)
  set +e
  timeout -s $sig --kill-after=5 "$secs" "$@" >"$RLOG/$name.out" 2>"$RLOG/$name.err"
  rc=$?
  set -e
  [ $sig = INT ] && [ $rc -eq 124 ] && rc=0
  CHECK_SECS=$(since "$t0")
  bad=$(unexpected_stderr "$RLOG/$name.err")
  if [ $rc -ne 0 ]; then
    check "$name" 1 "exit $rc: $(tail -c 300 "$RLOG/$name.err" | tr '\n' ' ')"
  elif [ -n "$bad" ]; then
    check "$name" 1 "$(echo "$bad" | wc -l) unexpected stderr line(s), first: $(echo "$bad" | head -1 | cut -c1-240)"
  else
    check "$name" 0 ""
  fi
  return $rc
}

# r2q: r2 that does not record (for polling loops); returns CMD's exit code.
r2q() {
  local name=$1 secs=$2
  shift 2
  set +e
  timeout --kill-after=5 "$secs" "$@" >"$RLOG/$name.out" 2>"$RLOG/$name.err" </dev/null
  local rc=$?
  set -e
  return $rc
}

# hybrid_smc_msgs: colcon build --base-paths msg into a cache directory keyed by msg/'s
# content and the ROS prefix (once per content, shared by the tests of a run), sourced.
ros2_msgs() {
  local key ws
  key=$( (cd "$ROOT" && find msg -type f | sort | xargs sha256sum; echo "$HYBRID_SMC_ROS_SETUP") | sha256sum | cut -c1-16)
  ws=${HYBRID_SMC_MSGS_CACHE:-/tmp/hybrid-smc-msgs}/$key
  mkdir -p "$ws"
  (
    exec 8>"$ws.lock"; flock 8
    if [ ! -f "$ws/install/setup.bash" ]; then
      cd "$ws" && rm -rf build install log
      colcon build --base-paths "$ROOT/msg" --event-handlers console_cohesion- status- >"$ws/colcon.log" 2>&1 \
        || { tail -30 "$ws/colcon.log" >&2; exit 1; }
    fi
  ) || { check colcon_build_msgs 1 "colcon build --base-paths msg failed (log $ws/colcon.log)"; return 1; }
  set +u; . "$ws/install/setup.bash"; set -u
  MSGS_WS=$ws
}

for_each_rmw() {
  local fn=$1 rmw
  for rmw in ${HYBRID_SMC_RMWS:-rmw_cyclonedds_cpp rmw_fastrtps_cpp}; do
    RMW=$rmw
    export RMW_IMPLEMENTATION=$rmw
    RLOG=$LOGDIR/$rmw
    mkdir -p "$RLOG"
    echo "== $NAME on $rmw"
    ros2 daemon stop >/dev/null 2>&1 || true
    ros2 daemon start >"$RLOG/daemon.out" 2>&1 || check daemon_start 1 "$(cat "$RLOG/daemon.out")"
    # FN runs with errexit off: a failed check is recorded and the next one still runs; a
    # failed precondition (start_nodes) is recorded by itself and FN returns early
    "$fn" || true
    stop_nodes
    ros2 daemon stop >/dev/null 2>&1 || true
  done
  RMW=none
}

# start_nodes [SIM_ARGS... [-- CTL_ARGS...]]: the simulator, then (0.5 s later, see the
# launch scripts) the controller, with config/*.yaml (or the files $SIM_PARAMS,
# $CTL_PARAMS); waits until /hybrid_smc/state flows.
# The watchdog allows 0.25 s: this VM freezes now and then for 0.1-0.3 s (see ros_demo.sh).
start_nodes() {
  local sim_args=() ctl_args=()
  while [ $# -gt 0 ] && [ "$1" != -- ]; do sim_args+=("$1"); shift; done
  [ $# -gt 0 ] && shift
  ctl_args=("$@")
  cd "$ROOT"
  "$BIN" sim --ros-args --params-file "${SIM_PARAMS:-config/sim.yaml}" "${sim_args[@]}" >"$RLOG/sim.log" 2>&1 &
  SIM_PID=$!
  sleep 0.5
  "$BIN" controller --ros-args --params-file "${CTL_PARAMS:-config/controller.yaml}" -p watchdog.max_age:=0.25 "${ctl_args[@]}" \
    >"$RLOG/controller.log" 2>&1 &
  CTL_PID=$!
  wait_state 20 || { check start_nodes 1 "no /hybrid_smc/state within 20 s (logs $RLOG/*.log)"; return 1; }
  # a safety fault in the first seconds (seen under heavy CPU load: joint_velocity_limit
  # after overruns) is a failed check of its own; re-armed so that the other checks still run
  sleep 1.5
  r2q state 10 ros2 topic echo --once /hybrid_smc/state
  if grep -q 'phase_name: faulted' "$RLOG/state.out"; then
    check start_without_fault 1 "$(grep phase_name "$RLOG/state.out"), overruns $(grep overruns "$RLOG/state.out"); re-armed"
    r2q rearm_after_start 20 ros2 service call /hybrid_smc_controller/rearm std_srvs/srv/Trigger
  fi
}

# wait_state SECS: one /hybrid_smc/state sample (needs ros2_msgs) within SECS
wait_state() {
  local t_end=$(( $(date +%s) + $1 ))
  while [ "$(date +%s)" -lt "$t_end" ]; do
    if r2q wait_state 8 ros2 topic echo --once /hybrid_smc/state; then return 0; fi
    sleep 0.3
  done
  return 1
}

stop_nodes() {
  local p ok=0
  for p in $CTL_PID $SIM_PID; do kill -INT "$p" 2>/dev/null || true; done
  for p in $CTL_PID $SIM_PID; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$p" 2>/dev/null; then kill -KILL "$p" 2>/dev/null; ok=1; fi
    wait "$p" 2>/dev/null || true
  done
  [ -z "$CTL_PID$SIM_PID" ] || [ $ok -eq 0 ] || check stop_nodes 1 "a node ignored SIGINT for 5 s"
  SIM_PID=""; CTL_PID=""
}

# state_field EXPR: python expression over the last /hybrid_smc/state sample `s` (a dict
# from `ros2 topic echo --once` YAML), e.g. state_field 's["force"]'
state_py() {
  python3 - "$RLOG/state.out" "$1" <<'PY'
import sys, yaml
docs = [d for d in yaml.safe_load_all(open(sys.argv[1])) if d]
s = docs[-1]
print(eval(sys.argv[2], {"s": s, "abs": abs, "max": max}))
PY
}

# converge_state FORCE X Y SECS [NAME]: polls `ros2 topic echo --once /hybrid_smc/state`
# until |force - FORCE| <= max(5 % FORCE, 0.5 N) (the README's band) with force_setpoint
# == FORCE and the tool within 5 mm of (X, Y), or SECS pass; records NAME.
converge_state() {
  local f=$1 x=$2 y=$3 secs=$4 name=${5:-converged} t0 t_end last=""
  t0=$(now); t_end=$(( $(date +%s) + secs ))
  while [ "$(date +%s)" -lt "$t_end" ]; do
    if r2q state 8 ros2 topic echo --once /hybrid_smc/state; then
      last=$(state_py "'%s %.3f %.3f %.4f %.4f' % ('ok' if abs(s['force'] - $f) <= max(0.05 * $f, 0.5) and s['force_setpoint'] == $f and ((s['tool_position']['x'] - $x) ** 2 + (s['tool_position']['y'] - $y) ** 2) ** 0.5 < 0.005 else 'no', s['force'], s['force_setpoint'], s['tool_position']['x'], s['tool_position']['y'])" 2>&1) || true
      if [ "${last%% *}" = ok ]; then
        CHECK_SECS=$(since "$t0")
        check "$name" 0 "force, force_setpoint, x, y = ${last#ok }"
        return 0
      fi
    fi
    sleep 0.2
  done
  CHECK_SECS=$(since "$t0")
  check "$name" 1 "not within the band after $secs s; last: ${last:-no sample} $(tail -c 200 "$RLOG/state.err" | tr '\n' ' ')"
  return 1
}

finish() {
  stop_nodes
  ros2 daemon stop >/dev/null 2>&1 || true
  [ -n "${HYBRID_SMC_ROS2_RESULTS:-}" ] && sed "s/^/$NAME\t/" "$RESULTS" >>"$HYBRID_SMC_ROS2_RESULTS"
  local nfail npass
  nfail=$(awk -F'\t' '$3 == "FAIL"' "$RESULTS" | wc -l)
  npass=$(awk -F'\t' '$3 == "ok"' "$RESULTS" | wc -l)
  echo "$NAME: $npass checks passed, $nfail failed in $(since "$ROS2_T0") s"
  if [ "$nfail" -gt 0 ] || [ "$npass" -eq 0 ]; then
    awk -F'\t' '$3 == "FAIL" {print "  FAIL [" $1 "] " $2 ": " $5}' "$RESULTS"
    echo "$NAME: FAIL (logs kept in $LOGDIR)"
    exit 1
  fi
  rm -rf "$LOGDIR"
  echo "$NAME: pass"
}
trap 'stop_nodes; ros2 daemon stop >/dev/null 2>&1 || true' EXIT
