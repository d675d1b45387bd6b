#!/usr/bin/env bash
# Real ROS 2, on rmw_cyclonedds_cpp and rmw_fastrtps_cpp: the rclpy scripts of tests/rclpy/
# against both nodes (config/*.yaml): check_convergence.py (force + position setpoints),
# force_steps.py (a force step sequence), slide.py (slide along the surface at constant
# force, HybridSetpoint), live_gains.py (rclpy's parameter client: list, describe, get,
# set, a refusal, /parameter_events, convergence with the new gain), sim_time.py (a
# use_sim_time:=true node follows /clock). ≈ 60 s per RMW.
. "$(dirname "$0")/lib/ros2.sh"
export PYTHONPATH=$ROOT/tests/rclpy${PYTHONPATH:+:$PYTHONPATH}
rclpy_scripts() {
  start_nodes || return 1
  local s
  for s in check_convergence force_steps slide live_gains; do
    r2 "rclpy_$s" 60 python3 "$ROOT/tests/rclpy/$s.py" && CHECK_SECS="" check "rclpy_${s}_result" 0 "$(tail -1 "$RLOG/rclpy_$s.out")"
  done
  r2 rclpy_sim_time 60 python3 "$ROOT/tests/rclpy/sim_time.py" --ros-args -p use_sim_time:=true \
    && check rclpy_sim_time_result 0 "$(head -1 "$RLOG/rclpy_sim_time.out")"
}
ros2_msgs || finish
for_each_rmw rclpy_scripts
finish
