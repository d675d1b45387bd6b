//! QoS per topic, chosen so that `ros2 topic pub` / `ros2 topic echo` defaults and
//! ros2_control's forward effort controller match. The table below is the single
//! source; `docs()` prints it.
//!
//! | topic | type | writer | reader | why |
//! |---|---|---|---|---|
//! | `/joint_states` | sensor_msgs/msg/JointState | sim: reliable, volatile, keep-last 10 | controller: best-effort, volatile, keep-last 1 | like joint_state_broadcaster; a best-effort reader matches any writer and the newest sample is all the controller wants |
//! | `/wrench` | geometry_msgs/msg/WrenchStamped | sim: reliable, keep-last 10 | controller: best-effort, keep-last 1 | sensor stream, as above |
//! | `/clock` | rosgraph_msgs/msg/Clock | sim: best-effort, keep-last 1 | both nodes (ros2-client, for `use_sim_time`): best-effort, keep-last 1 | rclcpp's ClockQoS |
//! | `/effort_controller/commands` | std_msgs/msg/Float64MultiArray | controller: reliable, keep-last 10 | sim: reliable, keep-last 10 | ros2_control forward controller and `ros2 topic pub` defaults |
//! | `/hybrid_smc/force_setpoint`, `position_setpoint`, `joint_setpoint`, `setpoint` | Float64 / PointStamped / Float64MultiArray / HybridSetpoint | user: `ros2 topic pub` (reliable, keep-last 10 by default; `--qos-reliability best_effort` works too) | controller: best-effort, volatile, keep-last 10 | a best-effort reader matches reliable and best-effort writers; a reliable one silently matched no best-effort publisher |
//! | `/hybrid_smc/state` | hybrid_smc_msgs/msg/ControllerState | controller: reliable, keep-last 10 | user | `ros2 topic echo` adapts to the writer |
//! | `/diagnostics` | diagnostic_msgs/msg/DiagnosticArray | controller: reliable, keep-last 10 | user | diagnostic_updater default |
//! | `~/reset` (service) | std_srvs/srv/Trigger | sim | user | services: reliable, keep-last 10 |
//! | `~/rearm` (service) | std_srvs/srv/Trigger | controller | user, `hybrid-smc call rearm` | services: reliable, keep-last 10 |
//! | `/hybrid_smc/rearm` | std_msgs/msg/Empty | user | controller: best-effort, keep-last 10 | as the setpoints |
//! | `/rosout` | rcl_interfaces/msg/Log | both nodes: reliable, transient local, keep-last 1000, lifespan 10 s | user (`ros2 topic echo /rosout`, rqt_console) | rcl's rcl_qos_profile_rosout_default |
//! | `/parameter_events` | rcl_interfaces/msg/ParameterEvent | both nodes: reliable, volatile, keep-last 1000 | user | rmw_qos_profile_parameter_events |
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

/// Best-effort, volatile, keep-last 10 — the setpoint inputs: a best-effort reader
/// matches a reliable writer (`ros2 topic pub`'s default) and a best-effort one
/// (`--qos-reliability best_effort`); 10 deep so a burst of setpoints is not cut to one.
pub const SETPOINT_READER: QosProfile = QosProfile::subscription_default()
    .reliability_best_effort()
    .durability(Durability::Volatile)
    .history(History::KeepLast { depth: 10 });

/// Best-effort keep-last 1 (`/clock`).
pub const CLOCK: QosProfile = SENSOR_READER;

/// The table, for `--print-qos`.
pub fn docs() -> &'static str {
    "| topic | type | writer | reader |\n|---|---|---|---|\n\
| /joint_states | sensor_msgs/msg/JointState | sim: reliable, volatile, keep-last 10 | controller: best-effort, volatile, keep-last 1 |\n\
| /wrench | geometry_msgs/msg/WrenchStamped | sim: reliable, volatile, keep-last 10 | controller: best-effort, volatile, keep-last 1 |\n\
| /clock | rosgraph_msgs/msg/Clock | sim: best-effort, keep-last 1 | both nodes (for use_sim_time): best-effort, keep-last 1 |\n\
| /effort_controller/commands | std_msgs/msg/Float64MultiArray | controller: reliable, keep-last 10 | sim: reliable, keep-last 10 |\n\
| /hybrid_smc/{force,position,joint}_setpoint, /hybrid_smc/setpoint | std_msgs/Float64, geometry_msgs/PointStamped, std_msgs/Float64MultiArray, hybrid_smc_msgs/HybridSetpoint | user (ros2 topic pub: reliable or best-effort) | controller: best-effort, volatile, keep-last 10 |\n\
| /hybrid_smc/rearm | std_msgs/msg/Empty | user | controller: best-effort, keep-last 10 |\n\
| /hybrid_smc/state | hybrid_smc_msgs/msg/ControllerState | controller: reliable, keep-last 10 | user |\n\
| /diagnostics | diagnostic_msgs/msg/DiagnosticArray | controller: reliable, keep-last 10 | user |\n\
| /rosout | rcl_interfaces/msg/Log | both nodes: reliable, transient local, keep-last 1000, lifespan 10 s | user |\n\
| /parameter_events | rcl_interfaces/msg/ParameterEvent | both nodes: reliable, volatile, keep-last 1000 | user |\n"
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustdds::QosPolicies;

    fn matches(writer: QosProfile, reader: QosProfile) -> bool {
        QosPolicies::from(writer).compliance_failure_wrt(&QosPolicies::from(reader)).is_none()
    }

    #[test]
    fn setpoint_readers_match_reliable_and_best_effort_writers() {
        // `ros2 topic pub` default (reliable, keep-last 10) and `--qos-reliability best_effort`
        assert!(matches(RELIABLE10, SETPOINT_READER));
        assert!(matches(SENSOR_READER, SETPOINT_READER));
        // the check can fail: the former reliable reader refused a best-effort writer
        assert!(!matches(SENSOR_READER, RELIABLE10));
    }
}
