#!/usr/bin/env bash
# End to end against eProsima Fast DDS (the DDS under rmw_fastrtps, ROS 2's default
# middleware): hybrid-smc sim + controller (real processes, ros2-client/RustDDS) and a
# C++ Fast DDS 2.x peer built here from tests/fastdds/ (fastddsgen at test time) that
# publishes setpoints as `ros2 topic pub` on rmw_fastrtps would, asserts convergence,
# calls the simulator's reset service (std_srvs/Trigger, rmw_fastrtps request layout),
# re-arms the controller through its ~/rearm service and asserts convergence again;
# here the start pose is checked with the URDF forward kinematics. Everything DDS runs in
# ONE netns-run namespace; our nodes start first, the Fast DDS peer 1 s later
# (start-up race, ../shared/ROS2-NOTES.md). Extra arguments go to the peer, e.g.
# `--expect-force 20` must make it fail. Cost: ≈ 6 s to generate and compile the peer
# (3 units in parallel; skipped when $CARGO_TARGET_DIR/fastdds-peer holds one built
# from the same sources), ≈ 4 s run; bounded: build 60 s, namespace 65 s.
set -uo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
NETNS_RUN="${NETNS_RUN:-$ROOT/../shared/tools/netns-run}"
TARGET="${CARGO_TARGET_DIR:-$ROOT/target}"
BIN="${HYBRID_SMC_BIN:-$TARGET/release/hybrid-smc}"
OUT="$TARGET/fastdds-peer"
[ -x "$BIN" ] || { echo "fastdds_peer: no binary at $BIN (cargo build --release)"; exit 1; }
[ -x "$NETNS_RUN" ] || { echo "fastdds_peer: netns-run not found"; exit 1; }
missing=()
command -v fastddsgen >/dev/null || missing+=(fastddsgen)
command -v g++ >/dev/null || missing+=(g++)
[ -f /usr/include/fastdds/dds/domain/DomainParticipant.hpp ] || missing+=(libfastrtps-dev)
if [ ${#missing[@]} -gt 0 ]; then
  if command -v apt-get >/dev/null; then
    echo "fastdds_peer: FAIL missing ${missing[*]}: run tests/setup.sh (installs libfastrtps-dev fastddsgen g++)"; exit 1
  fi
  echo "fastdds_peer: FAIL: missing ${missing[*]} and no apt-get to install them (Debian: libfastrtps-dev fastddsgen g++)"; exit 1
fi
t0=$(date +%s)
timeout 60 bash tests/fastdds/build.sh "$OUT" || { echo "fastdds_peer: FAIL building the peer"; exit 1; }
t1=$(date +%s)
LOG="$OUT/peer.log"
export BIN PEER="$OUT/fastdds_peer"
echo "== fastdds_peer: sim realtime, controller timer, Fast DDS peer"
timeout 65 "$NETNS_RUN" bash -c '
  cd "'"$ROOT"'"
  export RUST_LOG=warn
  "$BIN" sim --ros-args --params-file config/sim.yaml & sim=$!
  sleep 0.5
  "$BIN" controller --ros-args --params-file config/controller.yaml & ctl=$!
  sleep 1.0   # Fast DDS after RustDDS, never at the same instant (ROS2-NOTES start-up race)
  timeout 55 "$PEER" "$@"; rc=$?
  kill -0 $ctl 2>/dev/null || { echo "controller died"; rc=1; }
  kill -0 $sim 2>/dev/null || { echo "simulator died"; rc=1; }
  kill -INT $ctl $sim 2>/dev/null; wait
  exit $rc' fastdds_peer "$@" 2>&1 | tee "$LOG"
rc=${PIPESTATUS[0]}
t2=$(date +%s)
[ "$rc" -eq 0 ] || { echo "fastdds_peer: FAIL (peer/namespace exit $rc; build $((t1-t0)) s, run $((t2-t1)) s)"; exit 1; }

# The reset's start pose, checked independently of the simulator: forward kinematics of
# the URDF at the joint positions the peer saw right after the reset must put the tool
# at config/sim.yaml's initial_tool on the plane; the converged pose at the target.
q_start=$(sed -n 's/^peer: q_start=\([^ ]*\).*/\1/p' "$LOG")
q_conv=$(sed -n 's/^peer: q_converged=\([^ ]*\).*/\1/p' "$LOG")
[ -n "$q_start" ] && [ -n "$q_conv" ] || { echo "fastdds_peer: FAIL no q_start/q_converged in the peer output"; exit 1; }
init=$(sed -n 's/^ *initial_tool: *\[\([^]]*\)\].*/\1/p' config/sim.yaml | head -1)
offset=$(awk '/^ *plane:/{p=1} p && /offset:/{print $2; exit}' config/sim.yaml)
fk() { "$BIN" model --urdf config/arm4dof.urdf --tool tool0 --q "$1"; }
python3 - "$(fk "$q_start")" "$(fk "$q_conv")" "$init" "$offset" "$@" <<'PY' || { echo "fastdds_peer: FAIL forward-kinematics check"; exit 1; }
import json, math, sys
start, conv = (json.loads(s)["tool"]["position"] for s in sys.argv[1:3])
ix, iy = (float(v) for v in sys.argv[3].split(",")[:2])
d = float(sys.argv[4])
args = sys.argv[5:]
tx = float(args[args.index("--x") + 1]) if "--x" in args else 0.55
ty = float(args[args.index("--y") + 1]) if "--y" in args else -0.02
es = math.dist(start, (ix, iy, d))
ec = math.hypot(conv[0] - tx, conv[1] - ty)
print(f"fk: tool after reset ({start[0]:.4f}, {start[1]:.4f}, {start[2]:.4f}) vs initial_tool ({ix}, {iy}, {d}): {es * 1e3:.2f} mm;"
      f" converged ({conv[0]:.4f}, {conv[1]:.4f}) vs target ({tx}, {ty}): {ec * 1e3:.2f} mm")
sys.exit(0 if es < 0.002 and ec < 0.006 else 1)
PY
echo "fastdds_peer: PASS (build $((t1-t0)) s, run $((t2-t1)) s)"
