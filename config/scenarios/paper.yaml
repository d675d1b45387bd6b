# The paper's experiment (Bartolini, Ferrara, Punta 2000, §5): a 4-DOF arm whose tip is
# held on a horizontal plane, uncertain-J mode (only sign(J2) known), second-order
# sliding mode on s1, first-order sliding mode on s2 through v2 = τ2'.
# The paper gives no numbers; the choices are stated with their reasons. The sections
# are the two nodes' own parameters (`hybrid-smc controller --print-params`, `hybrid-smc
# sim --print-params`): what is not set here is the parameter table's default — the
# gains (c, WM, α, β, K2; why those values: the doc of crates/control/src/params.rs).
description: >
  4-DOF arm (config/arm4dof.urdf), tool tip on the table z = 0.05 m. Starts at rest on
  the plane at (0.55, 0, pitch 1.0 rad) pressing 10 N, then moves the tip to
  (0.53, 0.03) at pitch 1.0 while pressing λd = 10 N. The plant is 1.2× heavier than
  the controller's model, has viscous + Coulomb joint friction and noisy sensors.
duration_s: 3.0
controller:
  urdf: ../arm4dof.urdf
  tool_frame: tool0
  plane: {normal: [0.0, 0.0, 1.0], offset: 0.05}   # table top z = 0.05 m, normal toward the arm
  mode: uncertain_j
  law: second_order
  rate_hz: 1000.0
  start: measured_effort          # from the simulator's holding torque (sim.preload)
  limits:
    tau_max: [80.0, 120.0, 60.0, 15.0]   # the URDF effort limits
  setpoint:
    force: 10.0
    ramp_time: 0.3                # quintic ramp of q1d and λd (λd from the measured λ)
    initial_tool: [0.53, 0.03, 1.0]
    keep_pitch: false
    pitch: 1.0
sim:
  urdf: ../arm4dof.urdf
  tool_frame: tool0
  plane: {normal: [0.0, 0.0, 1.0], offset: 0.05}
  # elbow-up posture, tool pitched 1.0 rad into the table; q ≈ [0, -0.53, 1.65, -0.13]
  q0: [0.0, -0.5, 1.6, -0.1]
  initial_tool: [0.55, 0.0, 1.0]
  # Without a preload a plant lighter than the model (0.8×) lifts off at t = 0 under the
  # nominal gravity-holding torque; 10 N keeps contact for plant masses 0.8×..1.3×.
  preload: 10.0
  dt: 0.0001
  integrator: rk4
  contact: unilateral
  landing_tolerance: 1.0e-6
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
  seed: 1
