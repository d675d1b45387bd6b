# ROS 2 parameter file of the controller node (hybrid-smc controller --ros-args --params-file config/controller.yaml).
# Values: the paper scenario (config/scenarios/paper.yaml). Every parameter, its type,
# range and meaning: `hybrid-smc controller --print-params`. `/**:` applies to any node name.
hybrid_smc_controller:
  ros__parameters:
    rate_hz: 1000.0                 # T = 1 ms
    trigger: timer                  # timer | measurement (lock-step with the simulator)
    urdf: config/arm4dof.urdf
    tool_frame: tool0
    gravity: [0.0, 0.0, -9.81]
    plane:
      normal: [0.0, 0.0, 1.0]       # from the table toward the arm
      offset: 0.05                  # table top z = 0.05 m
    mode: uncertain_j               # paper §4.1: only sign(J2) known
    law: second_order               # Algorithm 1 on s1
    start: measured_effort         # from the simulator's holding torque (sim preload)
    q2_joint: shoulder              # J2 ≈ -0.5 m over the task
    # gains: the parameter table's defaults (the paper arm's; --print-params lists them
    # with their ranges; c, wm, alpha, beta, k2 are also settable at run time)
    limits:                         # force_*, workspace, ramp_*, force_rate_max, speed_max, ramp_policy: run-time settable
      tau_max: [80.0, 120.0, 60.0, 15.0]            # URDF effort limits, N·m
      tau_rate_max: [10000.0, 10000.0, 10000.0, 10000.0]  # N·m/s
      force_min: 0.0                # accepted force setpoints, N
      force_max: 60.0
      workspace: [0.2, 0.8, -0.4, 0.4]  # accepted tool targets [x_min, x_max, y_min, y_max], m
      ramp_time_min: 0.0            # s; a setpoint's ramp time must lie in [min, max]
      ramp_time_max: 100.0
      force_rate_max: 500.0         # peak dλd/dt along a ramp, N/s (quintic: 1.875·|Δλd|/ramp_time)
      speed_max: 1.0                # peak target speed along a ramp, m/s (1.875·|Δp|/ramp_time)
      ramp_policy: stretch          # too fast: stretch the ramp (refused only beyond ramp_time_max) | refuse
      check_joint_limits: true      # URDF position/velocity limits → hold
      position_margin: 0.05         # rad inside each URDF limit
      velocity_factor: 1.0          # × URDF velocity
      law_failures_to_fault: 3
    setpoint:
      force: 10.0                   # λd at start, N
      ramp_time: 0.3                # s, for setpoints that give none
      initial_tool: [0.53, 0.03, 1.0]   # x, y (m), pitch (rad); [] = hold the start posture
      keep_pitch: false
      pitch: 1.0                    # pitch of position setpoints (rad)
    wrench:
      frame: sensor                 # rotate with FK(q) · tool_R_sensor
      frame_id: ""                  # accept any header.frame_id
      sensor_rpy: [0.0, 0.0, 0.0]
    watchdog:
      max_age: 0.05                 # s: older joint states / wrench → fault (safe reaction)
      reaction: hold                # hold | freeze_last_torque | zero_torque
      check_wrench: true
      publish_fail_time: 0.05       # s: every torque publish failing this long → fault command_publish_failed (hold)
    safety:
      auto_arm: true                # start controlling on the first fresh data (else hold until re-arm)
      shutdown: gravity             # SIGINT/SIGTERM final command: gravity | zero | freeze_last_torque
    hold:
      kp: []                        # [] = derived from bandwidth_rad_s (docs/SAFETY.md)
      kd: []
      bandwidth_rad_s: 30.0
    contact:
      enabled: true                 # λ < contact_threshold for loss_time_s → hold, no force action
      loss_time_s: 0.05
      regain_time_s: 0.05
      resume: auto                  # auto | rearm
    stamps:
      max_future_s: 0.5
      max_past_s: 1.0
      resync_after: 20              # backwards stamps of a stale stream before a new time base is accepted
    phase_lock:
      enabled: true                 # timer mode: tick phase follows the /joint_states arrivals
      lead: 0.0001                  # tick 100 us after the expected arrival (s)
    state_rate_hz: 100.0
    diagnostics_rate_hz: 1.0
    rt:
      priority: -1                  # SCHED_FIFO priority, tried at start; -1 = auto (50 with trigger timer, 0 with measurement); 0 = off; refused: warning + normal scheduling
      priority_required: false      # true: exit 1 if SCHED_FIFO is refused
      lock_memory: false
      cpu: -1
