#!/usr/bin/env bash
# Real ROS 2: the interface package msg/ (hybrid_smc_msgs) builds with colcon and works.
# `colcon build --base-paths msg` in a fresh temporary workspace (the build a user runs),
# then `ros2 interface show` / `ros2 interface package`, the generated Python (import, the
# fields force / force_setpoint, a round trip through rclpy's serializer) and C++ (the
# struct members). No DDS participant, so it runs once, not per RMW (the generated code is
# the same for both; the per-RMW type support is exercised by ros2_setpoints.sh and
# ros2_rclpy.sh). ≈ 30 s.
. "$(dirname "$0")/lib/ros2.sh"
ws=$LOGDIR/ws
mkdir -p "$ws"
(cd "$ws" && r2 colcon_build_msg 180 colcon build --base-paths "$ROOT/msg" --event-handlers console_cohesion- status-) \
  || { finish; }
set +u; . "$ws/install/setup.bash"; set -u
r2 interface_package 30 ros2 interface package hybrid_smc_msgs
for t in HybridSetpoint ControllerState; do
  grep -qx "hybrid_smc_msgs/msg/$t" "$RLOG/interface_package.out"
  check "interface_package_lists_$t" $? "$(tr '\n' ' ' <"$RLOG/interface_package.out")"
done
r2 interface_show_ControllerState 30 ros2 interface show hybrid_smc_msgs/msg/ControllerState
out=$RLOG/interface_show_ControllerState.out
grep -Eq '^float64 force$' "$out" && grep -Eq '^float64 force_setpoint$' "$out" && ! grep -Eq '^float64 lambda' "$out"
check interface_show_force_fields $? "float64 force, float64 force_setpoint, no lambda"
# the nested types are expanded by `ros2 interface show` (std_msgs/Header, geometry_msgs/Point)
grep -q 'builtin_interfaces/Time stamp' "$out"
check interface_show_nested $? "std_msgs/Header expanded"
r2 interface_show_HybridSetpoint 30 ros2 interface show hybrid_smc_msgs/msg/HybridSetpoint
grep -Eq '^float64 ramp_time' "$RLOG/interface_show_HybridSetpoint.out"
check interface_show_HybridSetpoint_fields $? ""
r2 python_msgs 30 python3 - <<'PY'
from rclpy.serialization import serialize_message, deserialize_message
from hybrid_smc_msgs.msg import ControllerState, HybridSetpoint
m = ControllerState(force=12.5, force_setpoint=15.0, s1=[0.1, 0.2, 0.3], phase_name="sliding")
m2 = deserialize_message(serialize_message(m), ControllerState)
assert (m2.force, m2.force_setpoint, list(m2.s1), m2.phase_name) == (12.5, 15.0, [0.1, 0.2, 0.3], "sliding"), m2
assert not hasattr(m2, "lambda_"), "lambda_ still generated"
s = HybridSetpoint(force=15.0, ramp_time=0.5)
s.position.x = 0.55
assert deserialize_message(serialize_message(s), HybridSetpoint).position.x == 0.55
print("python ok", sorted(ControllerState.get_fields_and_field_types())[:6])
PY
hpp=$(find "$ws/install" -name 'controller_state__struct.hpp' | head -1)
[ -n "$hpp" ] && grep -q '_force_setpoint_type force_setpoint;' "$hpp" && grep -q '_force_type force;' "$hpp"
check cpp_struct_members $? "${hpp#$ws/}"
# the type hash rosidl computed (REP 2016) is what the nodes must announce (ros2_graph.sh)
json=$(find "$ws/install" -path '*msg/ControllerState.json' | head -1)
[ -n "$json" ] && grep -q '"hash_string": "RIHS01_' "$json"
check type_hash_generated $? "$(grep -o '"hash_string": "RIHS01_[0-9a-f]*"' "$json" 2>/dev/null | head -1)"
finish
