#!/usr/bin/env bash
# Real ROS 2, on rmw_cyclonedds_cpp and rmw_fastrtps_cpp: `ros2 launch
# launch-scripts/hybrid_smc.launch.py` starts both nodes (ros2 node list shows them), they
# converge (tests/rclpy/check_convergence.py), and Ctrl-C (SIGINT to ros2 launch) stops
# both cleanly: launch exits 0, no "process has died". ≈ 25 s per RMW.
. "$(dirname "$0")/lib/ros2.sh"
export PYTHONPATH=$ROOT/tests/rclpy${PYTHONPATH:+:$PYTHONPATH}
launch() {
  cd "$ROOT"
  local t0; t0=$(now)
  ros2 launch launch-scripts/hybrid_smc.launch.py >"$RLOG/launch.log" 2>&1 &
  local lp=$!
  if wait_state 30; then CHECK_SECS=$(since "$t0"); check launch_state_flows 0 ""
  else check launch_state_flows 1 "no /hybrid_smc/state within 30 s: $(tail -n 5 "$RLOG/launch.log" | tr '\n' ' ')"; fi
  r2 launch_node_list 30 ros2 node list
  grep -qx /constrained_arm_sim "$RLOG/launch_node_list.out" && grep -qx /hybrid_smc_controller "$RLOG/launch_node_list.out"
  check launch_node_list_both $? "$(tr '\n' ' ' <"$RLOG/launch_node_list.out")"
  r2 launch_rclpy_check_convergence 60 python3 "$ROOT/tests/rclpy/check_convergence.py" --force 14 --x 0.54 --y 0.01
  t0=$(now)
  kill -INT $lp
  local rc=0 i
  for i in $(seq 150); do kill -0 $lp 2>/dev/null || break; sleep 0.1; done
  if kill -0 $lp 2>/dev/null; then kill -KILL $lp; rc=137; fi
  wait $lp || rc=$?
  CHECK_SECS=$(since "$t0")
  [ $rc -eq 0 ] && ! grep -q 'process has died' "$RLOG/launch.log"
  check launch_sigint_clean_exit $? "exit $rc; $(grep -E 'process has died|exited|ERROR' "$RLOG/launch.log" | head -3 | tr '\n' ' ')"
}
ros2_msgs || finish
for_each_rmw launch
finish
