# ROS 2 parameter file of the simulator node (hybrid-smc sim --ros-args --params-file config/sim.yaml).
# Values: the paper scenario (config/scenarios/paper.yaml): unilateral contact, a plant
# 1.2x heavier than the URDF, joint friction, noisy sensors. `hybrid-smc sim --print-params`.
constrained_arm_sim:
  ros__parameters:
    mode: realtime                  # realtime | lockstep | fast
    rate_hz: 1000.0                 # samples per second (realtime/fast)
    control_period: 0.001           # sim time per command (lockstep)
    lockstep_timeout: 0.05
    wait_for_command: true
    command_timeout: 0.1            # drive-side watchdog: no command for 0.1 s → hold (0 = keep the last torque, docs/SAFETY.md)
    urdf: config/arm4dof.urdf
    tool_frame: tool0
    gravity: [0.0, 0.0, -9.81]
    plane:
      normal: [0.0, 0.0, 1.0]
      offset: 0.05
    q0: [0.0, -0.5, 1.6, -0.1]      # IK seed for initial_tool
    initial_tool: [0.55, 0.0, 1.0]  # x, y (m), pitch (rad) on the plane
    preload: 10.0                   # held pressing 10 N for one period before the controller starts
    dt: 0.0001
    integrator: rk4
    contact: unilateral
    landing_tolerance: 1.0e-6
    seed: 1
    plant:
      mass_scale: 1.2
      inertia_scale: 1.2
      viscous: [0.5, 0.5, 0.3, 0.05]
      coulomb: [0.3, 0.4, 0.2, 0.05]
      coulomb_smoothing: 0.05
    sensors:
      q_noise_std: 1.0e-5
      v_noise_std: 1.0e-4
      force_noise_std: 0.05
      delay_s: 0.0
      sensor_rpy: [0.0, 0.0, 0.0]
    sensor_frame_id: ft_sensor
    publish_clock: true
