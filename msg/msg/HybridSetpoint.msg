# A combined setpoint of the hybrid force/position controller (topic /hybrid_smc/setpoint).
# Accepted at any time; the controller ramps from its current reference to this one.
std_msgs/Header header
# Tool target on the constraint plane, world frame (m). z is ignored (the plane fixes it).
geometry_msgs/Point position
# Normal contact force setpoint lambda_d (N, > 0 presses onto the surface).
float64 force
# Ramp time to the new values (s); <= 0 uses the node parameter setpoint.ramp_time.
float64 ramp_time
