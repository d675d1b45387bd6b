//! Safety supervisor for the controller daemon (issue 5). Pure: no I/O, no ROS, no
//! clock of its own; the node calls it every control period and publishes what it
//! returns. See `docs/SAFETY.md` for the reactions, states, counters and parameters.
//!
//! - [`Supervisor`]: watchdog (stale joint states / wrench → latched fault with a
//!   configured [`Reaction`]), URDF joint position/velocity limits (safe stop = Hold),
//!   contact loss (λ below a threshold → hold without force action, auto-resume),
//!   explicit re-arm, per-joint torque and torque-rate clamps, the final shutdown
//!   command. Allocation-free and panic-free per period.
//! - [`validate`]: setpoint limits (force range, workspace box, ramp time, ramp rates)
//!   and a [`StampGuard`] (non-finite, backwards, far from now, resync after a
//!   publisher restart).
//! - [`Counter`] / [`Counters`] / [`SharedCounters`]: every event and rejection by
//!   name; [`LogLimiter`]: at most N log lines per second per reason.
//! - [`SafetyConfig`]: serde config with [`SafetyConfig::validate`].
//!
//! # Hold law
//! τ = g(q_hold) + Kp (q_hold − q) − Kd q', with g the gravity torque of the NOMINAL
//! URDF model (ALGORITHM.md §3 eq. 14 convention: the torque that holds the arm still),
//! q, q' the newest valid joint sample, Kp, Kd diagonal per joint.
// `!(x <= y)` is deliberate: it is true for NaN, which must fail every check.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

pub mod config;
pub mod counters;
pub mod supervisor;
pub mod validate;

pub use config::{
    ConfigError, ContactConfig, ContactResume, HoldConfig, LimitsConfig, RampPolicy, Reaction, SafetyConfig,
    SetpointLimits, ShutdownCommand, StampLimits, WatchdogConfig,
};
pub use counters::{Counter, CounterLogLimiter, Counters, LogLimiter, SharedCounters};
pub use supervisor::{
    Command, Decision, Fault, Input, Joints, RearmRefusal, Source, State, Status, Supervisor, Wrench, MAX_JOINTS,
};
pub use validate::{RampCheck, StampGuard, StampOk, QUINTIC_PEAK};
