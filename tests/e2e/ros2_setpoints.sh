#!/usr/bin/env bash
# Real ROS 2, on rmw_cyclonedds_cpp and rmw_fastrtps_cpp: setpoints from `ros2 topic pub
# --once` (the force setpoint, the position setpoint, the combined HybridSetpoint, the
# joint setpoint, a force setpoint from a best-effort publisher), each followed by
# convergence seen by `ros2 topic echo --once /hybrid_smc/state` (fields force,
# force_setpoint, tool_position; the README's band max(5 %, 0.5 N), 5 mm). ≈ 40 s per RMW.
. "$(dirname "$0")/lib/ros2.sh"
pub() { local n=$1; shift; r2 "$n" 30 ros2 topic pub --once "$@"; }
setpoints() {
  start_nodes || return 1
  pub pub_force_setpoint /hybrid_smc/force_setpoint std_msgs/msg/Float64 "{data: 15.0}"
  pub pub_position_setpoint /hybrid_smc/position_setpoint geometry_msgs/msg/PointStamped "{point: {x: 0.55, y: -0.02}}"
  converge_state 15.0 0.55 -0.02 15 converged_force_and_position
  pub pub_hybrid_setpoint /hybrid_smc/setpoint hybrid_smc_msgs/msg/HybridSetpoint \
    "{position: {x: 0.5, y: 0.03}, force: 20.0, ramp_time: 0.5}"
  converge_state 20.0 0.5 0.03 15 converged_hybrid_setpoint
  # a best-effort publisher (the setpoint readers' QoS, crates/node/README.md)
  pub pub_force_best_effort --qos-reliability best_effort /hybrid_smc/force_setpoint std_msgs/msg/Float64 "{data: 12.0}"
  converge_state 12.0 0.5 0.03 15 converged_best_effort_force
  # the joint setpoint (q1d: base_yaw, elbow, wrist_pitch), then back to a position setpoint
  pub pub_joint_setpoint /hybrid_smc/joint_setpoint std_msgs/msg/Float64MultiArray "{data: [0.0, 1.6, -0.1]}"
  r2q state 10 ros2 topic echo --once /hybrid_smc/state
  sleep 1.5
  r2 echo_state_after_joint_setpoint 10 ros2 topic echo --once /hybrid_smc/state
  cp "$RLOG/echo_state_after_joint_setpoint.out" "$RLOG/state.out"
  why=$(state_py "'%s q1d %s force %.2f' % ('ok' if [round(v, 3) for v in s['q1d']] == [0.0, 1.6, -0.1] and abs(s['force'] - 12.0) <= 0.6 else 'no', s['q1d'], s['force'])" 2>&1)
  [ "${why%% *}" = ok ]; check joint_setpoint_taken $? "${why#* }"
  pub pub_position_setpoint_2 /hybrid_smc/position_setpoint geometry_msgs/msg/PointStamped "{point: {x: 0.55, y: 0.0}}"
  converge_state 12.0 0.55 0.0 15 converged_after_joint_setpoint
}
ros2_msgs || finish
for_each_rmw setpoints
finish
