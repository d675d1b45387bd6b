//! ROS 2 message types as serde structs (plain CDR, field order = `.msg` order).
//!
//! Every struct here mirrors one ROS 2 interface field by field; ros2-client puts a
//! `MessageTypeName::new(pkg, Type)` on the wire as DDS type `pkg::msg::dds_::Type_`.
//! The custom `hybrid_smc_msgs` types are checked against `msg/msg/*.msg` by
//! `tests/msg_files.rs`.
//!
//! Types that the control thread publishes (`Float64MultiArrayOut`) use a fixed-capacity
//! array ([`FixedVec`]) that serialises as a CDR sequence, so building the message
//! allocates nothing.
use serde::{ser::SerializeSeq, Deserialize, Serialize, Serializer};

/// Largest joint count the fixed-size hot-path messages carry (the project's one limit).
pub const MAX_JOINTS: usize = arm::MAX_DOF;

/// `builtin_interfaces/msg/Time`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Time {
    pub sec: i32,
    pub nanosec: u32,
}

impl Time {
    /// From seconds (sim time or Unix time). Negative or non-finite → zero.
    pub fn from_secs(t: f64) -> Time {
        if !t.is_finite() || t <= 0.0 {
            return Time::default();
        }
        let sec = t.floor();
        let mut nanosec = ((t - sec) * 1e9).round() as u32;
        let mut sec = sec.min(i32::MAX as f64) as i32;
        if nanosec >= 1_000_000_000 {
            nanosec -= 1_000_000_000;
            sec = sec.saturating_add(1);
        }
        Time { sec, nanosec }
    }
    pub fn as_secs(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }
    /// Wall clock now (CLOCK_REALTIME).
    pub fn now() -> Time {
        let d = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Time { sec: d.as_secs().min(i32::MAX as u64) as i32, nanosec: d.subsec_nanos() }
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

/// `sensor_msgs/msg/JointState`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    pub header: Header,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/msg/Point`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// `geometry_msgs/msg/Wrench`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Wrench {
    pub force: Vector3,
    pub torque: Vector3,
}

/// `geometry_msgs/msg/WrenchStamped`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct WrenchStamped {
    pub header: Header,
    pub wrench: Wrench,
}

/// `geometry_msgs/msg/PointStamped`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PointStamped {
    pub header: Header,
    pub point: Point,
}

/// `rosgraph_msgs/msg/Clock`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}

/// `std_msgs/msg/Float64`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64 {
    pub data: f64,
}

/// `std_msgs/msg/Empty` (CDR of an empty struct is one padding byte on the wire in
/// ROS 2; rosidl generates `uint8 structure_needs_at_least_one_member`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Empty {
    pub structure_needs_at_least_one_member: u8,
}

/// `std_msgs/msg/MultiArrayDimension`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    pub label: String,
    pub size: u32,
    pub stride: u32,
}

/// `std_msgs/msg/MultiArrayLayout`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    pub dim: Vec<MultiArrayDimension>,
    pub data_offset: u32,
}

/// `std_msgs/msg/Float64MultiArray` (receive side, and for tests).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64MultiArray {
    pub layout: MultiArrayLayout,
    pub data: Vec<f64>,
}

/// A fixed-capacity vector of f64 that serialises as a CDR sequence (u32 length +
/// elements) — the same bytes as `Vec<f64>` — without heap allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedVec<const N: usize> {
    pub len: usize,
    pub data: [f64; N],
}

impl<const N: usize> Default for FixedVec<N> {
    fn default() -> Self {
        FixedVec { len: 0, data: [0.0; N] }
    }
}

impl<const N: usize> FixedVec<N> {
    pub fn from_slice(s: &[f64]) -> Self {
        let mut v = Self::default();
        v.set(s);
        v
    }
    /// Copies up to N elements.
    pub fn set(&mut self, s: &[f64]) {
        let n = s.len().min(N);
        self.data[..n].copy_from_slice(&s[..n]);
        self.len = n;
    }
    pub fn as_slice(&self) -> &[f64] {
        &self.data[..self.len]
    }
}

impl<const N: usize> Serialize for FixedVec<N> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.len))?;
        for x in self.as_slice() {
            seq.serialize_element(x)?;
        }
        seq.end()
    }
}

/// `std_msgs/msg/Float64MultiArray` on the send side of the control loop:
/// same wire bytes as [`Float64MultiArray`] with an empty layout.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Float64MultiArrayOut {
    #[serde(serialize_with = "ser_empty_seq")]
    pub layout_dim: (),
    pub layout_data_offset: u32,
    pub data: FixedVec<MAX_JOINTS>,
}

fn ser_empty_seq<S: Serializer>(_: &(), s: S) -> Result<S::Ok, S::Error> {
    s.serialize_seq(Some(0))?.end()
}

/// `diagnostic_msgs/msg/KeyValue`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct KeyValue {
    pub key: String,
    pub value: String,
}

/// `diagnostic_msgs/msg/DiagnosticStatus`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// OK = 0, WARN = 1, ERROR = 2, STALE = 3 (`byte` = uint8).
    pub level: u8,
    pub name: String,
    pub message: String,
    pub hardware_id: String,
    pub values: Vec<KeyValue>,
}

/// `diagnostic_msgs/msg/DiagnosticArray`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticArray {
    pub header: Header,
    pub status: Vec<DiagnosticStatus>,
}

/// `hybrid_smc_msgs/msg/HybridSetpoint` (see `msg/msg/HybridSetpoint.msg`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct HybridSetpoint {
    pub header: Header,
    /// Tool target on the plane, world frame, m (z is ignored: the plane fixes it).
    pub position: Point,
    /// Normal contact force setpoint λd, N (> 0 presses onto the surface).
    pub force: f64,
    /// Ramp time to the new values, s (≤ 0: the node's `setpoint_ramp_time`).
    pub ramp_time: f64,
}

/// `hybrid_smc_msgs/msg/ControllerState` (see `msg/msg/ControllerState.msg`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ControllerState {
    pub header: Header,
    pub phase: u8,
    pub phase_name: String,
    pub s1: Vec<f64>,
    pub s2: f64,
    /// Measured normal contact force λ, N (> 0 pressing). Named `lambda` before 0.2.0.
    pub force: f64,
    /// Its setpoint λd, N. Named `lambda_d` before 0.2.0.
    pub force_setpoint: f64,
    pub tau: Vec<f64>,
    pub tau_dot: Vec<f64>,
    pub q: Vec<f64>,
    pub q1d: Vec<f64>,
    pub tool_position: Point,
    pub position_setpoint: Point,
    pub gain_condition_names: Vec<String>,
    pub gain_conditions_ok: Vec<bool>,
    pub period_error: f64,
    pub compute_time: f64,
    pub measurement_age: f64,
    pub overruns: u64,
    pub rejected_inputs: u64,
    pub steps: u64,
}

pub mod phase {
    //! `ControllerState.phase` constants (also declared in `ControllerState.msg`).
    pub const WAITING: u8 = 0;
    pub const REACHING: u8 = 1;
    pub const SLIDING: u8 = 2;
    pub const STALE: u8 = 3;
    pub const NAMES: [&str; 4] = ["waiting", "reaching", "sliding", "stale"];
}

/// `std_srvs/srv/Trigger` request.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TriggerRequest {
    pub structure_needs_at_least_one_member: u8,
}
/// `std_srvs/srv/Trigger` response.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TriggerResponse {
    pub success: bool,
    pub message: String,
}
impl ros2_client::Message for TriggerRequest {}
impl ros2_client::Message for TriggerResponse {}

macro_rules! impl_message {
    ($($t:ty),*) => { $(impl ros2_client::Message for $t {})* };
}
impl_message!(
    JointState, WrenchStamped, PointStamped, Clock, Float64, Empty, Float64MultiArray,
    DiagnosticArray, HybridSetpoint, ControllerState
);
