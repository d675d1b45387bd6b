# The paper's experiment (Bartolini, Ferrara, Punta 2000, §5): a 4-DOF arm whose tip is
# held on a horizontal plane, uncertain-J mode (only sign(J2) known), second-order
# sliding mode on s1, first-order sliding mode on s2 through v2 = τ2'.
# The paper gives no numbers; the choices below are stated with their reasons.
description: >
  4-DOF arm (config/arm4dof.urdf), tool tip on the table z = 0.05 m. Starts at rest on
  the plane at (0.55, 0, pitch 1.0 rad) holding gravity (λ(0) = 0), then moves the tip
  to (0.50, 0.10) at pitch 1.0 while pressing λd = 10 N. The plant is 1.2× heavier than
  the controller's model, has viscous + Coulomb joint friction and noisy sensors.
urdf: ../arm4dof.urdf
tool_frame: tool0
gravity: [0.0, 0.0, -9.81]
plane:
  normal: [0.0, 0.0, 1.0]   # from the table toward the arm
  offset: 0.05              # table top at z = 0.05 m (as in the MuJoCo reference runs)
initial:
  # elbow-up posture, tool pitched 1.0 rad into the table; q ≈ [0, -0.53, 1.65, -0.13]
  tool: {x: 0.55, y: 0.0, pitch: 1.0}
  seed: [0.0, -0.5, 1.6, -0.1]
duration_s: 3.0
controller:
  joint_names: [base_yaw, shoulder, elbow, wrist_pitch]
  # q2 = shoulder: J2 = ∂z_tool/∂q_shoulder = -(horizontal shoulder→tool distance)
  # ≈ -0.5 m over the whole task, far from 0 and of constant sign (sign_j2 = -1).
  q2_joint: shoulder
  sign_j2: -1.0
  mode: uncertain_j
  law: second_order
  period_s: 0.001
  # s1 = e1' + c e1 for q1 = [base_yaw, elbow, wrist_pitch]
  c: [8.0, 8.0, 8.0]
  # per-component amplitudes: the light distal joint needs a much smaller WM
  wm: [20.0, 20.0, 2.0]
  alpha: [1.5, 1.5, 1.5]
  beta: [0.5, 0.5, 0.5]
  noise_guard: [0.0, 0.0, 0.0]
  k2: 40.0                  # N·m/s on the shoulder: |λ'| ≈ K2/|J2| ≈ 80 N/s
  tau_max: [80.0, 120.0, 60.0, 15.0]          # URDF effort limits
  tau_rate_max: [2000.0, 2000.0, 2000.0, 500.0]
  start: gravity_hold
  first_order_gain: [5.0, 5.0, 0.5]
  super_twisting: {k1: [3.0, 3.0, 0.3], k2: [20.0, 20.0, 2.0]}
  observer: {p: [0.0, 0.0, 0.0], gamma: [1.0, 1.0, 1.0], cz: [10.0, 10.0, 10.0]}
setpoint:
  lambda_d: 10.0
  ramp_time: 0.2
  target:
    tool: {x: 0.50, y: 0.10, pitch: 1.0}
sim:
  dt: 0.0001
  integrator: {type: rk4}
  contact: {type: unilateral, landing_tolerance_m: 1.0e-6}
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
