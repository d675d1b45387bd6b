//! QoS per topic, chosen so that `ros2 topic pub` / `ros2 topic echo` defaults and
//! ros2_control's forward effort controller match. The table below is the single
//! source; `docs()` prints it.
//!
//! | topic | type | writer | reader | why |
//! |---|---|---|---|---|
//! | `/joint_states` | sensor_msgs/msg/JointState | sim: reliable, volatile, keep-last 10 | controller: best-effort, volatile, keep-last 1 | like joint_state_broadcaster; a best-effort reader matches any writer and the newest sample is all the controller wants |
//! | `/wrench` | geometry_msgs/msg/WrenchStamped | sim: reliable, keep-last 10 | controller: best-effort, keep-last 1 | sensor stream, as above |
//! | `/clock` | rosgraph_msgs/msg/Clock | sim: best-effort, keep-last 1 | — | rclcpp's ClockQoS |
//! | `/effort_controller/commands` | std_msgs/msg/Float64MultiArray | controller: reliable, keep-last 10 | sim: reliable, keep-last 10 | ros2_control forward controller and `ros2 topic pub` defaults |
//! | `/hybrid_smc/force_setpoint`, `position_setpoint`, `joint_setpoint`, `setpoint` | Float64 / PointStamped / Float64MultiArray / HybridSetpoint | user: `ros2 topic pub` (reliable, keep-last 10) | controller: reliable, keep-last 10 | `ros2 topic pub` default; a reliable reader does not match a best-effort writer, so publish reliable (the default) |
//! | `/hybrid_smc/state` | hybrid_smc_msgs/msg/ControllerState | controller: reliable, keep-last 10 | user | `ros2 topic echo` adapts to the writer |
//! | `/diagnostics` | diagnostic_msgs/msg/DiagnosticArray | controller: reliable, keep-last 10 | user | diagnostic_updater default |
//! | `~/reset` (service) | std_srvs/srv/Trigger | sim | user | services: reliable, keep-last 10 |
//! | `~/rearm` (service) | std_srvs/srv/Trigger | controller | user, `hybrid-smc call rearm` | services: reliable, keep-last 10 |
//! | `/hybrid_smc/rearm` | std_msgs/msg/Empty | user | controller: reliable, keep-last 10 | `ros2 topic pub` default |
use ros2_client::qos::{Durability, History, QosProfile, WhenFull};

/// Reliable, volatile, keep-last 10 — the ROS 2 default (`rmw_qos_profile_default`).
pub const RELIABLE10: QosProfile = QosProfile::subscription_default()
    .reliability_reliable(WhenFull::Wait(std::time::Duration::from_millis(1)))
    .durability(Durability::Volatile)
    .history(History::KeepLast { depth: 10 });

/// Best-effort, volatile, keep-last 1 — a sensor-data reader that wants the newest sample.
pub const SENSOR_READER: QosProfile = QosProfile::subscription_default()
    .reliability_best_effort()
    .durability(Durability::Volatile)
    .history(History::KeepLast { depth: 1 });

/// Best-effort keep-last 1 (`/clock`).
pub const CLOCK: QosProfile = SENSOR_READER;

/// The table, for `--print-qos`.
pub fn docs() -> &'static str {
    "| topic | type | writer | reader |\n|---|---|---|---|\n\
| /joint_states | sensor_msgs/msg/JointState | sim: reliable, volatile, keep-last 10 | controller: best-effort, volatile, keep-last 1 |\n\
| /wrench | geometry_msgs/msg/WrenchStamped | sim: reliable, volatile, keep-last 10 | controller: best-effort, volatile, keep-last 1 |\n\
| /clock | rosgraph_msgs/msg/Clock | sim: best-effort, keep-last 1 | - |\n\
| /effort_controller/commands | std_msgs/msg/Float64MultiArray | controller: reliable, keep-last 10 | sim: reliable, keep-last 10 |\n\
| /hybrid_smc/{force,position,joint}_setpoint, /hybrid_smc/setpoint | std_msgs/Float64, geometry_msgs/PointStamped, std_msgs/Float64MultiArray, hybrid_smc_msgs/HybridSetpoint | user (ros2 topic pub: reliable, keep-last 10) | controller: reliable, keep-last 10 |\n\
| /hybrid_smc/state | hybrid_smc_msgs/msg/ControllerState | controller: reliable, keep-last 10 | user |\n\
| /diagnostics | diagnostic_msgs/msg/DiagnosticArray | controller: reliable, keep-last 10 | user |\n"
}
