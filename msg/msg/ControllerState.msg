# State of the hybrid sliding-mode controller (topic /hybrid_smc/state).
uint8 PHASE_WAITING=0
uint8 PHASE_REACHING=1
uint8 PHASE_SLIDING=2
uint8 PHASE_STALE=3

std_msgs/Header header
uint8 phase
string phase_name
# s1 = e1' + c e1 (rad/s), one per q1 joint (all joints but q2)
float64[] s1
# s2 = force - force_setpoint (N), the force error (lambda - lambda_d in the paper)
float64 s2
# measured normal contact force lambda (N, > 0 pressing) and its setpoint lambda_d (N)
# (named force / force_setpoint: `lambda` is a Python keyword, which rosidl refuses)
float64 force
float64 force_setpoint
# joint torques (N m) and their derivatives (N m/s), URDF joint order
float64[] tau
float64[] tau_dot
# measured joint positions (rad), URDF joint order
float64[] q
# position reference of q1 (rad)
float64[] q1d
# tool position (world, m) and the position setpoint on the plane (NaN if joint-space)
geometry_msgs/Point tool_position
geometry_msgs/Point position_setpoint
# gain conditions of eq. (4)/(10), one per s1 channel
string[] gain_condition_names
bool[] gain_conditions_ok
# loop timing of the step that produced this sample (s)
float64 period_error
float64 compute_time
float64 measurement_age
uint64 overruns
uint64 rejected_inputs
uint64 steps
