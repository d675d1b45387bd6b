#!/usr/bin/env bash
# Real ROS 2, on rmw_cyclonedds_cpp and rmw_fastrtps_cpp: `ros2 param list/get/set/
# describe/dump` against both nodes (values, a live gain change, refusals of a bad value and
# of a start-only parameter, descriptors with ranges), a `ros2 param dump` file of each
# node given back to it with --params-file (the restarted nodes hold the dumped values and
# converge), `ros2 service call` of ~/rearm and ~/reset (std_srvs/srv/Trigger), and the
# nodes' logs on /rosout (`ros2 topic echo /rosout`). ≈ 60 s per RMW.
. "$(dirname "$0")/lib/ros2.sh"
C=/hybrid_smc_controller S=/constrained_arm_sim
has() { grep -Eq -- "$2" "$RLOG/$1.out"; check "${1}_says" $? "want /$2/, got: $(tr '\n' ' ' <"$RLOG/$1.out" | cut -c1-200)"; }
params() {
  start_nodes || return 1
  r2 param_list_controller 30 ros2 param list $C
  for p in gains.k2 gains.wm limits.force_max rate_hz use_sim_time; do
    grep -qx "  $p" "$RLOG/param_list_controller.out"; check "param_list_controller_has_$p" $? ""
  done
  r2 param_list_sim 30 ros2 param list $S
  for p in rate_hz mode plant.mass_scale use_sim_time; do
    grep -qx "  $p" "$RLOG/param_list_sim.out"; check "param_list_sim_has_$p" $? ""
  done
  r2 param_get_k2 30 ros2 param get $C gains.k2 && has param_get_k2 '^Double value is: 30\.0$'
  r2 param_get_wm 30 ros2 param get $C gains.wm && has param_get_wm '^Double values are: \[60\.0, 30\.0, 5\.0\]$'
  r2 param_get_sim_rate 30 ros2 param get $S rate_hz && has param_get_sim_rate '^Double value is: 1000\.0$'
  r2 param_get_sim_mode 30 ros2 param get $S mode && has param_get_sim_mode '^String value is: realtime$'
  r2 param_set_k2 30 ros2 param set $C gains.k2 20.0 && has param_set_k2 '^Set parameter successful$'
  r2 param_get_k2_after 30 ros2 param get $C gains.k2 && has param_get_k2_after '^Double value is: 20\.0$'
  r2 param_set_wm 30 ros2 param set $C gains.wm "[50.0, 30.0, 5.0]" && has param_set_wm '^Set parameter successful$'
  # refusals: `ros2 param set` prints "Setting parameter failed: <reason>" on stderr (exit 0)
  r2q param_set_k2_bad 30 ros2 param set $C gains.k2 -1.0
  grep -q "^Setting parameter failed: parameter 'gains.k2': -1 is outside the allowed range" "$RLOG/param_set_k2_bad.err"
  check param_set_k2_bad_refused $? "$(head -1 "$RLOG/param_set_k2_bad.err")"
  r2q param_set_read_only 30 ros2 param set $C rate_hz 500.0
  grep -q "^Setting parameter failed: parameter 'rate_hz' is applied at start only" "$RLOG/param_set_read_only.err"
  check param_set_read_only_refused $? "$(head -1 "$RLOG/param_set_read_only.err")"
  r2 param_describe_force_max 30 ros2 param describe $C limits.force_max
  has param_describe_force_max 'Type: double'
  grep -q 'Description: .\+' "$RLOG/param_describe_force_max.out" && grep -q 'Min value' "$RLOG/param_describe_force_max.out" \
    && grep -q 'Max value' "$RLOG/param_describe_force_max.out"
  check param_describe_force_max_range $? ""
  r2 param_describe_sim_rate 30 ros2 param describe $S rate_hz && has param_describe_sim_rate 'Read only: true|read.only'
  r2 param_dump_controller 30 ros2 param dump $C
  r2 param_dump_sim 30 ros2 param dump $S
  cp "$RLOG/param_dump_controller.out" "$RLOG/controller-dump.yaml"
  cp "$RLOG/param_dump_sim.out" "$RLOG/sim-dump.yaml"
  why=$(python3 - "$RLOG/controller-dump.yaml" 2>&1 <<'PY'
import sys, yaml
d = yaml.safe_load(open(sys.argv[1]))["/hybrid_smc_controller"]["ros__parameters"]
assert d["gains"]["k2"] == 20.0 and d["gains"]["wm"] == [50.0, 30.0, 5.0], d["gains"]
print("gains.k2 20.0, gains.wm [50, 30, 5]")
PY
)
  check param_dump_has_live_values $? "$(echo "$why" | tail -1)"

  # services; the controller's log of the call must reach /rosout
  timeout -s INT 12 ros2 topic echo /rosout rcl_interfaces/msg/Log >"$RLOG/rosout.out" 2>"$RLOG/rosout.err" &
  local echo_pid=$!
  sleep 4
  r2 service_call_rearm 30 ros2 service call $C/rearm std_srvs/srv/Trigger && has service_call_rearm 'success=True'
  r2 service_call_reset 30 ros2 service call $S/reset std_srvs/srv/Trigger && has service_call_reset 'success=True'
  wait $echo_pid
  grep -q 'name: hybrid_smc_controller' "$RLOG/rosout.out" && grep -q 'name: constrained_arm_sim' "$RLOG/rosout.out"
  check rosout_has_both_nodes $? "$(grep -m2 'msg:' "$RLOG/rosout.out" | tr '\n' ' ' | cut -c1-200)"
  # after the simulator's reset the loop converges again (re-armed if the supervisor faulted)
  sleep 1
  r2q state 10 ros2 topic echo --once /hybrid_smc/state
  if grep -q 'phase_name: faulted' "$RLOG/state.out"; then
    r2 service_call_rearm_after_reset 30 ros2 service call $C/rearm std_srvs/srv/Trigger
  fi
  converge_state 10.0 0.53 0.03 15 converged_after_reset

  # the dump files, given back with --params-file
  stop_nodes
  SIM_PARAMS=$RLOG/sim-dump.yaml CTL_PARAMS=$RLOG/controller-dump.yaml start_nodes \
    || { check restart_with_dumped_params_files 1 "$(tail -n 3 "$RLOG/controller.log" "$RLOG/sim.log" | tr '\n' ' ')"; return 1; }
  check restart_with_dumped_params_files 0 ""
  r2 param_get_k2_from_dump 30 ros2 param get $C gains.k2 && has param_get_k2_from_dump '^Double value is: 20\.0$'
  converge_state 10.0 0.53 0.03 15 converged_with_dumped_params
}
ros2_msgs || finish
for_each_rmw params
finish
