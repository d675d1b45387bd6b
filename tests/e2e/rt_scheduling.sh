#!/usr/bin/env bash
# The controller tries SCHED_FIFO for its control thread by default (rt.priority auto = 50
# with the timer trigger, as ros2_control's controller manager does; normal scheduling with
# trigger measurement) and falls back to normal scheduling with a
# warning when refused; `--rt-priority N` makes a refusal fatal. Checked on the thread's
# real policy (ps), as root and as an unprivileged user (setpriv; skipped if not root).
source "$(dirname "$0")/lib/env.sh"
[ -x "$BIN" ] || fail "no executable $BIN (cargo build --release)"
[ -x "$NETNS_RUN" ] || fail "no netns-run at $NETNS_RUN"
[ "$(id -u)" = 0 ] || { echo "$NAME: FAIL: needs root (SCHED_FIFO and setpriv)"; exit 1; }
command -v setpriv >/dev/null || { echo "$NAME: FAIL: no setpriv"; exit 1; }
dir=$(mktemp -d /tmp/rt_scheduling.XXXXXX)
trap 'rm -rf "$dir"' EXIT
cp "$BIN" "$dir/hybrid-smc"
cp "$ROOT/config/controller.yaml" "$ROOT/config/arm4dof.urdf" "$dir/"
chmod 755 "$dir" "$dir/hybrid-smc"
chmod 644 "$dir"/*.yaml "$dir"/*.urdf
export dir
set +e
timeout --kill-after=5 60 "$NETNS_RUN" bash -c '
  cd "$dir"
  # policy of the controller thread named "control" (ps: FF = SCHED_FIFO, TS = normal)
  policy() { ps -L -o comm=,cls=,rtprio= -p "$1" | awk "\$1 == \"control\" {print \$2, \$3}"; }
  args="--ros-args --params-file controller.yaml -p urdf:=arm4dof.urdf"
  RUST_LOG=info ./hybrid-smc controller $args > root.log 2>&1 & pid=$!
  sleep 1.5; p=$(policy $pid); kill -INT $pid; wait $pid
  echo "root, defaults: control thread $p"
  [ "$p" = "FF 50" ] || { echo "expected SCHED_FIFO 50 as root"; cat root.log; exit 1; }
  grep -q "SCHED_FIFO priority 50" root.log || { echo "no scheduling report in the log"; exit 1; }

  ./hybrid-smc controller $args -p trigger:=measurement > meas.log 2>&1 & pid=$!
  sleep 1.5; p=$(policy $pid); kill -INT $pid; wait $pid
  echo "root, trigger measurement (auto: normal scheduling): control thread $p"
  [ "${p%% *}" = TS ] || { echo "expected normal scheduling with trigger measurement"; exit 1; }

  RUST_LOG=info setpriv --reuid=65534 --regid=65534 --clear-groups ./hybrid-smc controller $args > user.log 2>&1 & pid=$!
  sleep 1.5; p=$(policy $pid); alive=$(kill -0 $pid 2>/dev/null && echo yes); kill -INT $pid; wait $pid
  echo "unprivileged, defaults: control thread $p, running: ${alive:-no}"
  [ "$alive" = yes ] || { echo "the controller died when SCHED_FIFO was refused"; cat user.log; exit 1; }
  [ "${p%% *}" = TS ] || { echo "expected normal scheduling"; exit 1; }
  grep -q "SCHED_FIFO refused" user.log || { echo "no warning for the refusal"; cat user.log; exit 1; }

  setpriv --reuid=65534 --regid=65534 --clear-groups timeout -s INT 10 ./hybrid-smc controller --rt-priority 50 $args > req.log 2>&1
  rc=$?
  echo "unprivileged, --rt-priority 50: exit $rc: $(tail -1 req.log)"
  [ $rc -ne 0 ] && [ $rc -ne 124 ] || { echo "expected a fatal refusal"; exit 1; }
  grep -q "SCHED_FIFO refused" req.log || exit 1
'
rc=$?
set -e
[ $rc -eq 0 ] || fail "exit $rc"
echo "$NAME: pass"
