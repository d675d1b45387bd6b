#!/usr/bin/env bash
# The docker compose test, offline: builds the local images (docker/build-offline.sh),
# brings sim + controller up in their own containers on an internal network, and checks
# across containers with the Python cyclonedds peer (a third container):
#   1. convergence at the initial setpoint; a new force setpoint published like
#      `ros2 topic pub`; the controller takes it and the simulated wrench follows
#   2. `docker stop` the sim container: the controller stays up and shows its safe state
#   3. `docker start` the sim container: the controller recovers and converges again
# Tears everything down (containers, network, the multicast rule) whatever happens.
# Every step has a timeout. Exit 0 pass, 1 fail, 77 no Docker engine.
#   tests/docker/run.sh [--fake]    --fake: stand-in Python nodes (harness self-test)
# Environment: HSMC_TEST_MODE=realtime|lockstep (default realtime, as `compose up` runs),
#   HSMC_TEST_FORCE (new force setpoint, default 15 N), HSMC_TEST_REQUIRE_SAFE (default 1: fail,
#   instead of warn, when the controller shows no safe state with the sim stopped; 0 = warn),
#   HSMC_TEST_REARM_TOPIC (std_msgs/Empty topic that re-arms the controller when fresh data
#   are back and it is still in its safe state; default /hybrid_smc/rearm, empty = never),
#   HSMC_TEST_COMPOSE_EXTRA (more compose override files), HSMC_SIM_ARGS /
#   HSMC_CONTROLLER_ARGS (extra ROS arguments, see docker/compose.yaml).
set -uo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
fake=0
[ "${1:-}" = --fake ] && fake=1

t_start=$(date +%s)
ts() { echo $(( $(date +%s) - t_start )); }
log() { printf '== [docker-test %3ss] %s\n' "$(ts)" "$*"; }

if ! timeout 20 docker version --format '{{.Server.Version}}' >/dev/null 2>&1; then
  echo "SKIP: no Docker engine answers (docker version failed)"; exit 77
fi
if docker compose version >/dev/null 2>&1; then
  DC=(docker compose)
elif command -v docker-compose >/dev/null; then
  DC=(docker-compose)
else
  echo "SKIP: Docker engine present but neither 'docker compose' nor 'docker-compose'"; exit 77
fi

FORCE1=${HSMC_TEST_FORCE:-15.0}
REARM_TOPIC=${HSMC_TEST_REARM_TOPIC-/hybrid_smc/rearm}   # empty: never re-arm
id=$$
export COMPOSE_PROJECT_NAME=hsmctest$id
export HSMC_BRIDGE=hsmc$((id % 100000000))        # Linux: at most 15 characters
export ROS_DOMAIN_ID=${HSMC_TEST_DOMAIN:-$(( id % 200 + 1 ))}
export HSMC_CONFIG_DIR=$ROOT/config
files=(-f docker/compose.yaml -f docker/compose.offline.yaml)
[ $fake = 1 ] && files+=(-f tests/docker/compose.fake.yaml)
for f in ${HSMC_TEST_COMPOSE_EXTRA:-}; do files+=(-f "$f"); done   # more overrides, space-separated
# watchdog.max_age 0.25 s instead of the default 0.05: this VM freezes now and then for
# 0.1-0.3 s (a bare C loop saw 181 ms), which faulted the controller mid-test; stopping the
# sim container (part 2) is still seen within 0.25 s
export HSMC_CONTROLLER_ARGS="${HSMC_CONTROLLER_ARGS:-} -p watchdog.max_age:=0.25"
case ${HSMC_TEST_MODE:-realtime} in   # realtime = what `docker compose up` runs
  realtime) ;;
  lockstep) export HSMC_SIM_ARGS="${HSMC_SIM_ARGS:-} -p mode:=lockstep"
            export HSMC_CONTROLLER_ARGS="${HSMC_CONTROLLER_ARGS:-} -p trigger:=measurement";;
  *) echo "HSMC_TEST_MODE must be realtime or lockstep" >&2; exit 2;;
esac
dc() { timeout "${TO:-60}" "${DC[@]}" "${files[@]}" "$@"; }
LOGDIR=${HSMC_TEST_LOGDIR:-$ROOT/target/docker-test}
mkdir -p "$LOGDIR"
: > "$LOGDIR/compose-cmd.log"

teardown() {
  local rc=$?
  trap - EXIT INT TERM
  if [ "${failed:-0}" = 1 ] || [ $rc -ne 0 ]; then
    log "logs of the failed run -> $LOGDIR/compose.log (tail below)"
    TO=30 dc logs --no-color --timestamps > "$LOGDIR/compose.log" 2>&1
    tail -n 60 "$LOGDIR/compose.log"
  fi
  log "teardown"
  TO=60 dc --profile peer --profile demo down --volumes --remove-orphans --timeout 5 >/dev/null 2>&1
  bash docker/offline-net.sh down "$HSMC_BRIDGE" >/dev/null 2>&1
  exit $rc
}
trap teardown EXIT
trap 'exit 1' INT TERM
failed=0
fail() { log "FAIL: $*"; failed=1; exit 1; }

if [ $fake = 0 ] && [ -z "${HSMC_TEST_COMPOSE_EXTRA:-}" ]; then
  for f in "${HSMC_SIM_PARAMS:-config/sim.yaml}" "${HSMC_CONTROLLER_PARAMS:-config/controller.yaml}"; do
    [ -f "$f" ] || { echo "FAIL: $f is missing (docker/compose.yaml passes it to the node as --params-file)"; exit 1; }
  done
fi

# --- images -----------------------------------------------------------------------------
log "images (docker/build-offline.sh)"
tb=$(date +%s)
timeout 900 bash docker/build-offline.sh || fail "build-offline.sh"
t_images=$(( $(date +%s) - tb ))
sizes=$(docker image ls --format '{{.Repository}}:{{.Tag}} {{.Size}}' | grep '^hybrid-smc/' | sort | tr '\n' ' ')
runtime_bytes=$(docker image inspect -f '{{.Size}}' hybrid-smc/runtime:local)
log "images ready in ${t_images}s: $sizes"
[ "$runtime_bytes" -lt 100000000 ] || fail "runtime image is $runtime_bytes bytes (target < 100 MB)"

# --- stack up ---------------------------------------------------------------------------
log "network + multicast rule (bridge $HSMC_BRIDGE, project $COMPOSE_PROJECT_NAME, ROS_DOMAIN_ID $ROS_DOMAIN_ID)"
dc up --no-start --no-build sim controller >>"$LOGDIR/compose-cmd.log" 2>&1 || fail "compose up --no-start"
bash docker/offline-net.sh up "$HSMC_BRIDGE" || fail "offline-net.sh up"
[ "$(docker network inspect -f '{{.Internal}}' "${COMPOSE_PROJECT_NAME}_dds")" = true ] || fail "network is not internal"
dc up -d --no-build sim >>"$LOGDIR/compose-cmd.log" 2>&1 || fail "start sim"
sleep 1   # stagger the DDS participants (see shared ROS2-NOTES)
dc up -d --no-build --no-deps controller >>"$LOGDIR/compose-cmd.log" 2>&1 || fail "start controller"
cid() { dc ps -q "$1" 2>/dev/null; }
running() { [ "$(docker inspect -f '{{.State.Running}}' "$(cid "$1")" 2>/dev/null)" = true ]; }

sleep 3
for s in sim controller; do
  running $s || fail "the $s container exited at start (its log is below)"
done

peer() {  # peer PHASE ARGS... -> prints the peer's output, sets PEER_RESULT, returns its rc
  local out rc
  out=$(TO=$(( ${PEER_TIMEOUT:-90} + 30 )) dc --profile peer run --rm -T --no-deps \
        -v "$ROOT/tests/docker:/tests:ro" peer \
        python3 /tests/stack_check.py "$@" --timeout "${PEER_TIMEOUT:-90}" 2>&1)
  rc=$?
  printf '%s\n' "$out" | sed 's/^/   | /'
  PEER_RESULT=$(printf '%s\n' "$out" | sed -n 's/^RESULT //p' | tail -1)
  return $rc
}

# --- 1. convergence + new force setpoint --------------------------------------------------
log "1. convergence across containers, then force setpoint $FORCE1 N"
t1=$(date +%s)
PEER_TIMEOUT=120 peer converge --force "$FORCE1" || fail "convergence / setpoint"
r_converge=$PEER_RESULT
t_converge=$(( $(date +%s) - t1 ))
running sim && running controller || fail "a node container exited"

# --- 2. stop sim: safe reaction ---------------------------------------------------------
log "2. docker stop sim (peer watching)"
t2=$(date +%s)
safe_out=$LOGDIR/peer-safe.log
rm -f "$safe_out.rc"
( TO=80 dc --profile peer run --rm -T --no-deps -v "$ROOT/tests/docker:/tests:ro" peer \
    python3 /tests/stack_check.py safe --timeout 10 > "$safe_out" 2>&1; echo $? > "$safe_out.rc" ) &
safe_pid=$!
for _ in $(seq 1 120); do grep -q '^READY' "$safe_out" 2>/dev/null && break; [ -e "$safe_out.rc" ] && break; sleep 0.5; done
grep -q '^READY' "$safe_out" 2>/dev/null || { sed 's/^/   | /' "$safe_out"; fail "peer not ready before the stop"; }
TO=30 dc stop -t 5 sim >>"$LOGDIR/compose-cmd.log" 2>&1 || fail "stop sim"
wait $safe_pid
rc=$(cat "$safe_out.rc" 2>/dev/null || echo 1)
sed 's/^/   | /' "$safe_out"
r_safe=$(sed -n 's/^RESULT //p' "$safe_out" | tail -1)
running controller || fail "the controller container died when the sim stopped"
case $rc in
  0) safe_verdict="safe state shown";;
  3) safe_verdict="NO SAFE STATE VISIBLE (controller alive and publishing, but /hybrid_smc/state and /diagnostics do not show a safe state)"
     log "WARNING: $safe_verdict"
     [ "${HSMC_TEST_REQUIRE_SAFE:-1}" = 1 ] && fail "controller shows no safe state after the sim stopped";;
  *) fail "safe-reaction check failed (rc $rc)";;
esac
t_safe=$(( $(date +%s) - t2 ))

# --- 3. start sim: recovery -------------------------------------------------------------
log "3. docker start sim"
t3=$(date +%s)
TO=30 dc start sim >/dev/null 2>&1 || fail "start sim"
PEER_TIMEOUT=120 peer recover --force "$FORCE1" ${REARM_TOPIC:+--rearm-topic "$REARM_TOPIC"} || fail "recovery"
r_recover=$PEER_RESULT
t_recover=$(( $(date +%s) - t3 ))
running controller && running sim || fail "a node container exited during recovery"

log "PASS in $(ts)s (images ${t_images}s, converge+setpoint ${t_converge}s, safe ${t_safe}s, recover ${t_recover}s)"
{
  echo "date: $(date -u +%FT%TZ)  fake: $fake"
  echo "wall_s: $(ts)  images_s: $t_images  converge_s: $t_converge  safe_s: $t_safe  recover_s: $t_recover"
  echo "images: $sizes"
  echo "runtime_bytes: $runtime_bytes"
  echo "safe: $safe_verdict"
  echo "converge: $r_converge"
  echo "safe_result: $r_safe"
  echo "recover: $r_recover"
} | tee "$LOGDIR/summary.txt"
exit 0
