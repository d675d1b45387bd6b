//! Hybrid force/position second-order sliding-mode controller of Bartolini, Ferrara,
//! Punta (2000), §4 (known J: decoupling τ = H⁺τ1 + Jᵀτ2, eq. 16–18) and §4.1 (uncertain
//! J: joint torques directly, only sign(J2) known, eq. 19–23). See `ALGORITHM.md` §3–§5.
//!
//! ```text
//! s1 = e1' + c·e1,  e1 = q1 − q1d(t)          (position, n − 1 components)
//! s2 = λ − λd                                  (normal force, N, > 0 pressing)
//! v1 = Algorithm 1 per component on s1          (τ1 = ∫v1, continuous)
//! v2 = +K2·sign(s2)  (known J)   |   +K2·sign(J2)·sign(s2)  (uncertain J)
//! ```
//!
//! [`Controller::step`] is allocation-free and panic-free; in the uncertain-J mode it
//! evaluates no model at all (IK for setpoints on the plane runs only when the setpoint
//! changes, `arm::ik`). The controller holds no model: the caller passes its one
//! `arm::Model` / `arm::Data` (see [`controller`]).
//!
//! Modules, lower first: [`setpoint`] (targets, ramps) → [`plan`] (reference q1d(t),
//! λd(t)) ; [`config`] (the law's configuration), [`gains`] (gain-condition report),
//! [`live`] (gains that change at run time), [`types`], [`decoupling`] (known J) →
//! [`controller`].
pub mod config;
pub mod controller;
pub mod decoupling;
pub mod gains;
pub mod live;
pub mod plan;
pub mod setpoint;
pub mod types;

pub use arm::MAX_DOF;
pub use config::{ConfigError, ControllerConfig, GainBounds, Law, Mode, ObserverConfig, Start, SuperTwistingConfig};
pub use controller::Controller;
pub use live::{GainError, LiveGains};
pub use plan::{PlanError, Reference};
pub use setpoint::{Setpoint, Target, MAX_POLY};
pub use types::{Diagnostics, Measurement, Phase, StepError};
