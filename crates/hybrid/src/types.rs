//! What the law reads (a measurement), what it refuses (a step error) and what it
//! reports (a fixed-size diagnostics snapshot).
use arm::MAX_DOF;

use crate::plan::PlanError;

/// One sample of the sensors.
#[derive(Debug, Clone, Copy)]
pub struct Measurement<'a> {
    /// Time (s), monotonic.
    pub t: f64,
    /// Joint positions (rad), controller joint order.
    pub q: &'a [f64],
    /// Joint velocities (rad/s).
    pub v: &'a [f64],
    /// Measured normal force (N, > 0 pressing).
    pub lambda: f64,
    /// Measured joint efforts (N·m), needed for `start: measured_effort`.
    pub effort: Option<&'a [f64]>,
}

/// Why a step (or start) was refused. Nothing is written to `tau_out` then.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error("controller not started (call start first)")]
    NotStarted,
    #[error("{what} has length {got}, expected {expected}")]
    BadLength { what: &'static str, got: usize, expected: usize },
    #[error("{what} is not finite")]
    NonFinite { what: &'static str },
    #[error("time went backwards or did not advance")]
    BadTime,
    #[error("setpoint rejected: {0}")]
    Setpoint(PlanError),
    #[error("start: measured_effort needs Measurement::effort")]
    MissingEffort,
    #[error("this step needs the arm model (known-J mode, start gravity_hold) but none was given")]
    NeedsModel,
}

/// Reaching or sliding (max_i |s1_i| below `sliding_threshold`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Phase {
    #[default]
    Reaching,
    Sliding,
}

/// Snapshot written by every accepted step (fixed capacity, `Copy`).
#[derive(Debug, Clone, Copy, Default)]
pub struct Diagnostics {
    pub t: f64,
    pub n: usize,
    pub n1: usize,
    /// s1 = e1' + c·e1 (rad/s), n − 1 entries.
    pub s1: [f64; MAX_DOF],
    /// Last singular-point value per channel (z1M / eM), NaN for laws without one.
    pub e_m: [f64; MAX_DOF],
    /// s2 = λ − λd (N).
    pub s2: f64,
    pub lambda: f64,
    pub lambda_d: f64,
    pub q1d: [f64; MAX_DOF],
    pub q1d_dot: [f64; MAX_DOF],
    /// Joint torques output (N·m), n entries.
    pub tau: [f64; MAX_DOF],
    /// τ' = (τ_k − τ_{k−1})/T per joint (N·m/s): the switching signal.
    pub tau_dot: [f64; MAX_DOF],
    /// Law outputs: v1 (n − 1) and v2.
    pub v1: [f64; MAX_DOF],
    pub v2: f64,
    /// The integrator states τ1 (n − 1) and τ2.
    pub tau1: [f64; MAX_DOF],
    pub tau2: f64,
    pub phase: Phase,
    /// Joints at a torque or torque-rate limit this step.
    pub saturated: [bool; MAX_DOF],
    /// J2 used (known J: computed; uncertain J: sign_j2).
    pub j2: f64,
    pub contact: bool,
    /// Per s1 channel: the declared-bounds gain condition holds (false if not checked).
    pub gain_condition_holds: [bool; MAX_DOF],
    /// All gain conditions checked and holding.
    pub gains_certified: bool,
    pub steps: u64,
    pub rejected: u64,
}

