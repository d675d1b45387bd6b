# Polishing along a circle at constant force: the paper scenario's arm and plant, the
# tool tracing a circle of 3 cm radius around (0.50, 0) once every 2 s while pressing
# λd = 10 N. The circle is a `target:` only a simulation can send (the setpoint topics
# carry points); the rest are the two nodes' parameters, as in paper.yaml.
description: >
  4-DOF arm (config/arm4dof.urdf), tool tip on the table z = 0.05 m, starting at rest at
  (0.55, 0, pitch 1.0) pressing 10 N, then a circle r = 3 cm around (0.50, 0), period
  2 s, at λd = 10 N. Plant 1.2× heavier than the model, friction and sensor noise.
duration_s: 4.0
controller:
  urdf: ../arm4dof.urdf
  plane: {normal: [0.0, 0.0, 1.0], offset: 0.05}
  start: measured_effort
  limits:
    tau_max: [80.0, 120.0, 60.0, 15.0]
  setpoint:
    force: 10.0
    ramp_time: 0.5                # the lead-in ramp onto the circle and its acceleration
    keep_pitch: false
    pitch: 1.0
sim:
  urdf: ../arm4dof.urdf
  plane: {normal: [0.0, 0.0, 1.0], offset: 0.05}
  q0: [0.0, -0.5, 1.6, -0.1]
  initial_tool: [0.55, 0.0, 1.0]
  preload: 10.0
  dt: 0.0001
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
target:
  circle: {cx: 0.50, cy: 0.0, radius: 0.03, period_s: 2.0, start_angle: 0.0, pitch: 1.0}
