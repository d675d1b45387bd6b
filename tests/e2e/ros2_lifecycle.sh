#!/usr/bin/env bash
# Real ROS 2, on rmw_cyclonedds_cpp and rmw_fastrtps_cpp: the controller's lifecycle with
# the stock `ros2 lifecycle` verbs (issue 12). The controller starts with
# lifecycle.autostart:=false, so it waits in `unconfigured` and commands nothing (the
# simulator's command watchdog holds the arm); then configure → activate (it converges
# on the force setpoint) → deactivate (the commands stop) → activate again (converges
# again) → shutdown (the process exits by itself). `~/transition_event` is recorded by
# `ros2 topic echo` throughout and must hold every transition. ≈ 45 s per RMW.
. "$(dirname "$0")/lib/ros2.sh"
C=/hybrid_smc_controller

# lc_get WANT NAME: `ros2 lifecycle get` prints WANT ("unconfigured [1]", ...)
lc_get() {
  r2 "$2" 20 ros2 lifecycle get $C || return 1
  grep -q "^$1" "$RLOG/$2.out"; check "$2_is_${1%% *}" $? "$(head -1 "$RLOG/$2.out")"
}
lc_set() {
  r2 "set_$1_$2" 20 ros2 lifecycle set $C "$1" || return 1
  grep -q "Transitioning successful" "$RLOG/set_$1_$2.out"; check "set_$1_$2_successful" $? "$(head -1 "$RLOG/set_$1_$2.out")"
}
# commands_flow SECS: a /effort_controller/commands sample within SECS (0 = one came)
commands_flow() { r2q commands "$1" ros2 topic echo --once /effort_controller/commands; }

lifecycle() {
  # the sim holds the arm by itself without commands; the controller waits
  start_sim_only || return 1
  "$BIN" controller --ros-args --params-file "${CTL_PARAMS:-config/controller.yaml}" -p watchdog.max_age:=0.25 \
    -p lifecycle.autostart:=false >"$RLOG/controller.log" 2>&1 &
  CTL_PID=$!
  local t_end=$(( $(date +%s) + 20 ))
  until r2q nodes 10 ros2 lifecycle nodes && grep -qx "$C" "$RLOG/nodes.out"; do
    [ "$(date +%s)" -lt "$t_end" ] || { check lifecycle_nodes 1 "$C not listed by ros2 lifecycle nodes within 20 s"; return 1; }
    sleep 0.5
  done
  check lifecycle_nodes 0 ""
  ros2 topic echo $C/transition_event lifecycle_msgs/msg/TransitionEvent >"$RLOG/events.out" 2>"$RLOG/events.err" &
  local echo_pid=$!
  lc_get "unconfigured \[1\]" get_initial
  r2 list_unconfigured 20 ros2 lifecycle list $C
  grep -q "configure \[1\]" "$RLOG/list_unconfigured.out" && grep -q "shutdown \[5\]" "$RLOG/list_unconfigured.out"
  check list_offers_configure_and_shutdown $? "$(tr '\n' ' ' <"$RLOG/list_unconfigured.out" | cut -c1-200)"
  if commands_flow 3; then check no_commands_while_unconfigured 1 "a command was published"; else check no_commands_while_unconfigured 0 ""; fi
  # a transition not available from here is refused, the state stays
  r2q set_activate_refused 20 ros2 lifecycle set $C activate || true
  cat "$RLOG/set_activate_refused.out" "$RLOG/set_activate_refused.err" | grep -q "Unknown transition requested"
  check activate_from_unconfigured_refused $? "$(cat "$RLOG/set_activate_refused.out" "$RLOG/set_activate_refused.err" | head -1)"
  lc_set configure 1
  lc_get "inactive \[2\]" get_after_configure
  lc_set activate 1
  lc_get "active \[3\]" get_after_activate
  converge_state 10.0 0.53 0.03 20 converged_after_activate
  lc_set deactivate 1
  lc_get "inactive \[2\]" get_after_deactivate
  sleep 0.3   # the shutdown command of the deactivate transition may still be in flight
  if commands_flow 3; then check commands_stop_when_inactive 1 "a command was published while inactive"; else check commands_stop_when_inactive 0 ""; fi
  lc_set activate 2
  converge_state 10.0 0.53 0.03 20 converged_after_reactivate
  if [ "$RMW" = rmw_fastrtps_cpp ]; then
    # known issue (docs/ROS2-COMPAT.md): on rmw_fastrtps_cpp the reply to the shutdown
    # transition does not reach `ros2 lifecycle set` (it waits until killed); the
    # transition itself is carried out, which the next check asserts
    r2q set_shutdown_1 8 ros2 lifecycle set $C shutdown || true
  else
    lc_set shutdown 1
  fi
  local gone=1
  for _ in $(seq 30); do kill -0 "$CTL_PID" 2>/dev/null || { gone=0; break; }; sleep 0.1; done
  check controller_exits_on_shutdown $gone "pid $CTL_PID"
  [ $gone -eq 0 ] && { wait "$CTL_PID" 2>/dev/null; CTL_PID=""; }
  kill -INT $echo_pid 2>/dev/null; wait $echo_pid 2>/dev/null || true
  # rcl's pair per transition: requested (start → intermediate), transition_success
  local n_ok n_act
  n_ok=$(grep -c "label: transition_success" "$RLOG/events.out" || true)
  n_act=$(grep -c "label: activate" "$RLOG/events.out" || true)
  [ "$n_ok" -ge 5 ] && [ "$n_act" -eq 2 ]
  check transition_events $? "$n_ok transition_success, $n_act activate events on $C/transition_event"
}

# start_sim_only: the simulator alone (its command watchdog holds the arm)
start_sim_only() {
  cd "$ROOT"
  "$BIN" sim --ros-args --params-file "${SIM_PARAMS:-config/sim.yaml}" >"$RLOG/sim.log" 2>&1 &
  SIM_PID=$!
}
ros2_msgs || finish
for_each_rmw lifecycle
finish
