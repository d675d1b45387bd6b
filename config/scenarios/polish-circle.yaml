# Polishing along a circle at constant force (beyond the paper, which regulates a
# point): the paper scenario's arm, plant and gains; the tool is led in from its start
# (0.55, 0) to (0.53, 0) in 0.5 s, then runs a circle of radius 3 cm around (0.50, 0)
# once every 2 s (accelerating over 0.5 s) while pressing 10 N. q1d(t) and q1d'(t) come
# from an IK table built when the setpoint is set; the uncertain-J step stays model-free.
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
  # Without a preload a plant lighter than the model (0.8×) lifts off at t = 0 under the
  # nominal gravity-holding torque; 10 N keeps contact for plant masses 0.8×..1.3×.
  preload_n: 10.0
duration_s: 4.0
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
  # Per-component amplitudes (N·m/s): the light distal joint needs a much smaller WM
  # (its M*⁻¹ entry is ~2 orders larger). Base yaw needs WM·d above the reference jerk
  # plus c·(reference acceleration) during the 0.3 s ramp; WM = 20 there limit-cycled.
  # Sum α·WM + K2 bounds the steady-state total variation of τ (≈150 N·m/s per s).
  wm: [60.0, 30.0, 5.0]
  alpha: [1.5, 1.5, 1.5]
  beta: [0.5, 0.5, 0.5]
  noise_guard: [0.0, 0.0, 0.0]
  k2: 30.0                  # N·m/s on the shoulder: |λ'| ≈ K2/|J2| ≈ 57 N/s
  tau_max: [80.0, 120.0, 60.0, 15.0]          # URDF effort limits
  # actuator slew limits; the 2-SMC law never approaches them (|τ'| ≤ α·WM ≤ 90 N·m/s);
  # they are high so that the first-order baseline is not silently smoothed by them
  tau_rate_max: [10000.0, 10000.0, 10000.0, 10000.0]
  start: measured_effort    # from the holding torque (see initial.preload_n)
  first_order_gain: [5.0, 5.0, 0.5]
  super_twisting: {k1: [3.0, 3.0, 0.3], k2: [20.0, 20.0, 2.0]}
  # observer variant (law: second_order_observer): P = diag(1, 1, 0) makes the heavy
  # channels' (P + B11)·diag(WM) dominant; measured slower and ~10x less accurate than
  # the direct law at T = 1 ms (ALGORITHM.md §5), hence not the default.
  observer: {p: [1.0, 1.0, 0.0], gamma: [5.0, 5.0, 0.5], cz: [10.0, 10.0, 10.0]}
setpoint:
  lambda_d: 10.0
  ramp_time: 0.5
  target:
    circle: {cx: 0.50, cy: 0.0, radius: 0.03, period_s: 2.0, start_angle: 0.0, pitch: 1.0}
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
