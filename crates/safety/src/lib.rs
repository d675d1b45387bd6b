//! Safety supervisor for the controller daemon (issue 5). Pure: no I/O, no ROS, no
//! clock of its own; the control tick calls it every period and sends what it returns.
//! See `docs/SAFETY.md` for the reactions, states, counters and parameters.
//!
//! Three parts, each usable alone, and their composition:
//! - [`StateMachine`] (`state.rs`): watchdog (stale joint states / wrench → latched
//!   fault), URDF joint position/velocity limits (safe stop), contact loss (λ below a
//!   threshold → hold without force action, auto-resume), explicit re-arm, law failures.
//! - [`HoldLaw`] (`hold.rs`): τ = g(q_hold) + Kp (q_hold − q) − Kd q' (`arm::hold`, on
//!   the NOMINAL URDF model; ALGORITHM.md §3 eq. 14 convention: the torque that holds
//!   the arm still), q, q' the newest valid joint sample, Kp, Kd diagonal per joint.
//! - [`Limiter`] (`limiter.rs`): per-joint torque and torque-rate clamps.
//! - [`Supervisor`] (`supervisor.rs`): the three composed, the configured [`Reaction`] to
//!   stale data and the final shutdown command. Allocation-free and panic-free per period.
//!
//! Also: [`validate`] — setpoint limits (force range, workspace box, ramp time, ramp
//! rates) and a [`StampGuard`] (non-finite, backwards, far from now, resync after a
//! publisher restart); [`Counter`] / [`Counters`] / [`SharedCounters`]: every event and
//! rejection by name; [`LogLimiter`]: at most N log lines per second per reason;
//! [`SafetyConfig`] (built from the controller's parameter table, crate `control`).
// `!(x <= y)` is deliberate: it is true for NaN, which must fail every check.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

pub mod config;
pub mod counters;
pub mod hold;
pub mod limiter;
pub mod state;
pub mod supervisor;
pub mod types;
pub mod validate;

pub use arm::MAX_DOF;
pub use config::{
    ConfigError, ContactConfig, ContactResume, HoldConfig, LimitsConfig, RampPolicy, Reaction, SafetyConfig, SetpointLimits, ShutdownCommand,
    StampLimits, WatchdogConfig,
};
pub use counters::{Counter, CounterLogLimiter, Counters, LogLimiter, SharedCounters};
pub use hold::HoldLaw;
pub use limiter::Limiter;
pub use state::{Capture, StateMachine};
pub use supervisor::Supervisor;
pub use types::{Command, Decision, Fault, Input, Joints, RearmRefusal, Source, State, Status, Wrench};
pub use validate::{RampCheck, StampGuard, StampOk, QUINTIC_PEAK};
