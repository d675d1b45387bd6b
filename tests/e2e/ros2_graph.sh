#!/usr/bin/env bash
# Real ROS 2, on rmw_cyclonedds_cpp and rmw_fastrtps_cpp: the graph as the stock tools see
# it, with both nodes running (config/*.yaml). `ros2 node list` (each node once),
# `ros2 node info` of both nodes (their topics, services and types), `ros2 topic list -t`
# (every topic one type; /clock rosgraph_msgs/msg/Clock), `ros2 topic info -v` (QoS as the
# table in crates/node/README.md says, type hashes equal to rosidl's, REP 2016),
# `ros2 topic hz /joint_states` (≈ the simulator's rate_hz, 1000), `ros2 topic echo --once`
# of /diagnostics and /clock. Every command's stderr must be free of warnings
# (lib/ros2-warnings.allow lists the documented ones). ≈ 40 s per RMW.
. "$(dirname "$0")/lib/ros2.sh"
P="python3 $ROOT/tests/e2e/lib/ros2_parse.py"
cat >"$LOGDIR/controller.spec" <<'S'
Subscribers /joint_states sensor_msgs/msg/JointState
Subscribers /wrench geometry_msgs/msg/WrenchStamped
Subscribers /hybrid_smc/force_setpoint std_msgs/msg/Float64
Subscribers /hybrid_smc/position_setpoint geometry_msgs/msg/PointStamped
Subscribers /hybrid_smc/joint_setpoint std_msgs/msg/Float64MultiArray
Subscribers /hybrid_smc/setpoint hybrid_smc_msgs/msg/HybridSetpoint
Subscribers /hybrid_smc/rearm std_msgs/msg/Empty
Publishers /effort_controller/commands std_msgs/msg/Float64MultiArray
Publishers /hybrid_smc/state hybrid_smc_msgs/msg/ControllerState
Publishers /diagnostics diagnostic_msgs/msg/DiagnosticArray
Publishers /rosout rcl_interfaces/msg/Log
Publishers /parameter_events rcl_interfaces/msg/ParameterEvent
Service Servers /hybrid_smc_controller/rearm std_srvs/srv/Trigger
Service Servers /hybrid_smc_controller/describe_parameters rcl_interfaces/srv/DescribeParameters
Service Servers /hybrid_smc_controller/get_parameter_types rcl_interfaces/srv/GetParameterTypes
Service Servers /hybrid_smc_controller/get_parameters rcl_interfaces/srv/GetParameters
Service Servers /hybrid_smc_controller/list_parameters rcl_interfaces/srv/ListParameters
Service Servers /hybrid_smc_controller/set_parameters rcl_interfaces/srv/SetParameters
Service Servers /hybrid_smc_controller/set_parameters_atomically rcl_interfaces/srv/SetParametersAtomically
S
cat >"$LOGDIR/sim.spec" <<'S'
Subscribers /effort_controller/commands std_msgs/msg/Float64MultiArray
Publishers /joint_states sensor_msgs/msg/JointState
Publishers /wrench geometry_msgs/msg/WrenchStamped
Publishers /clock rosgraph_msgs/msg/Clock
Publishers /rosout rcl_interfaces/msg/Log
Publishers /parameter_events rcl_interfaces/msg/ParameterEvent
Service Servers /constrained_arm_sim/reset std_srvs/srv/Trigger
Service Servers /constrained_arm_sim/describe_parameters rcl_interfaces/srv/DescribeParameters
Service Servers /constrained_arm_sim/get_parameter_types rcl_interfaces/srv/GetParameterTypes
Service Servers /constrained_arm_sim/get_parameters rcl_interfaces/srv/GetParameters
Service Servers /constrained_arm_sim/list_parameters rcl_interfaces/srv/ListParameters
Service Servers /constrained_arm_sim/set_parameters rcl_interfaces/srv/SetParameters
Service Servers /constrained_arm_sim/set_parameters_atomically rcl_interfaces/srv/SetParametersAtomically
S
cat >"$LOGDIR/topics.spec" <<'S'
/clock rosgraph_msgs/msg/Clock
/diagnostics diagnostic_msgs/msg/DiagnosticArray
/effort_controller/commands std_msgs/msg/Float64MultiArray
/hybrid_smc/force_setpoint std_msgs/msg/Float64
/hybrid_smc/position_setpoint geometry_msgs/msg/PointStamped
/hybrid_smc/joint_setpoint std_msgs/msg/Float64MultiArray
/hybrid_smc/setpoint hybrid_smc_msgs/msg/HybridSetpoint
/hybrid_smc/state hybrid_smc_msgs/msg/ControllerState
/hybrid_smc/rearm std_msgs/msg/Empty
/joint_states sensor_msgs/msg/JointState
/wrench geometry_msgs/msg/WrenchStamped
/parameter_events rcl_interfaces/msg/ParameterEvent
/rosout rcl_interfaces/msg/Log
S

graph() {
  start_nodes || return 1
  r2 node_list 30 ros2 node list
  for n in /constrained_arm_sim /hybrid_smc_controller; do
    [ "$(grep -cx "$n" "$RLOG/node_list.out")" = 1 ]
    check "node_list_has_$n" $? "$(tr '\n' ' ' <"$RLOG/node_list.out")"
  done
  r2 node_info_controller 30 ros2 node info /hybrid_smc_controller
  why=$($P node-info "$RLOG/node_info_controller.out" "$LOGDIR/controller.spec"); check node_info_controller_content $? "$why"
  r2 node_info_sim 30 ros2 node info /constrained_arm_sim
  why=$($P node-info "$RLOG/node_info_sim.out" "$LOGDIR/sim.spec"); check node_info_sim_content $? "$why"
  r2 topic_list_t 30 ros2 topic list -t
  why=$($P topic-list "$RLOG/topic_list_t.out" "$LOGDIR/topics.spec"); check topic_list_t_types $? "$why"
  for t in /joint_states /wrench /clock /effort_controller/commands /hybrid_smc/force_setpoint /hybrid_smc/setpoint \
           /hybrid_smc/state /diagnostics; do
    n=topic_info_${t//\//_}
    r2 "$n" 30 ros2 topic info -v "$t"
    why=$($P topic-info "$RLOG/$n.out" "$t" "$ROOT/crates/node/README.md" "$AMENT_PREFIX_PATH")
    check "${n}_qos_hash" $? "$why"
  done
  # rate_hz 1000 (config/sim.yaml); the window is ~5 s of samples
  r2 topic_hz_joint_states 20 --sigint 10 ros2 topic hz --window 5000 /joint_states
  why=$($P hz "$RLOG/topic_hz_joint_states.out" 900 1100); check topic_hz_joint_states_rate $? "$why"
  r2 topic_echo_diagnostics 30 ros2 topic echo --once /diagnostics
  grep -q 'hybrid_smc' "$RLOG/topic_echo_diagnostics.out" && grep -q 'level:' "$RLOG/topic_echo_diagnostics.out"
  check topic_echo_diagnostics_content $? "$(grep -m1 'name:' "$RLOG/topic_echo_diagnostics.out")"
  r2 topic_echo_clock 30 ros2 topic echo --once /clock
  grep -q 'sec:' "$RLOG/topic_echo_clock.out"
  check topic_echo_clock_content $? "$(tr '\n' ' ' <"$RLOG/topic_echo_clock.out" | cut -c1-80)"
}
ros2_msgs || finish
for_each_rmw graph
finish
