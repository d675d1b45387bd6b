//! Configuration of the safety layer. The deployed values, their defaults, ranges and
//! units are declared once, in the controller's parameter table (crate `control`),
//! which builds this struct; [`SafetyConfig::validate`] checks only what the supervisor
//! needs to be well-formed (counts per joint, finite numbers, a positive period), not
//! the table's ranges.
use thiserror::Error;

/// A configuration the supervisor cannot run with. `key` is the field
/// (e.g. `limits.tau_max`).
#[derive(Debug, Clone, PartialEq, Error)]
#[error("safety configuration '{key}': {value} is not allowed; needs {allowed}")]
pub struct ConfigError {
    pub key: String,
    pub value: String,
    pub allowed: String,
}

params::named_enum! {
    /// What the torque output does while a stale-data fault is latched.
    pub enum Reaction {
        /// Gravity-compensated joint position hold on the nominal model:
        /// τ = g(q_hold) + Kp (q_hold − q) − Kd q' (q, q' the newest valid sample).
        #[default]
        Hold = "hold",
        /// Keep sending the last torque that was sent before the fault.
        FreezeLastTorque = "freeze_last_torque",
        /// Send zero torque (reached at the torque-rate limit).
        ZeroTorque = "zero_torque",
    }
}

params::named_enum! {
    /// The single command sent on SIGINT/SIGTERM before the node exits (it stays applied
    /// by the drive's zero-order hold, so it contains no feedback term).
    pub enum ShutdownCommand {
        /// g(q_last) of the nominal model, clamped to the torque limits.
        #[default]
        Gravity = "gravity",
        /// Zero torque.
        Zero = "zero",
        /// The last torque sent.
        FreezeLastTorque = "freeze_last_torque",
    }
}

params::named_enum! {
    /// What ends [`crate::State::ContactLost`].
    pub enum ContactResume {
        /// Back to Running by itself once λ ≥ threshold for `regain_time_s`.
        #[default]
        Auto = "auto",
        /// Needs λ ≥ threshold for `regain_time_s` AND a re-arm request.
        Rearm = "rearm",
    }
}

params::named_enum! {
    /// What a setpoint whose ramp would be faster than `max_force_rate` / `max_speed` gets.
    pub enum RampPolicy {
        /// Accepted with its ramp time stretched to the shortest one that keeps both rates
        /// (refused only if that exceeds `ramp_time_max`). The default: a reasonable target
        /// is reached, just not faster than allowed.
        #[default]
        Stretch = "stretch",
        /// Refused; the previous setpoint stays.
        Refuse = "refuse",
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct WatchdogConfig {
    /// A joint state or wrench older than this many control periods (wall-clock age
    /// since arrival) latches a fault (≥ 1).
    pub max_age_periods: f64,
    /// Also watch the wrench stream (off for a pure position task without a sensor).
    pub check_wrench: bool,
    /// Reaction while the stale-data fault is latched.
    pub reaction: Reaction,
    /// Every publish of the torque failing for this long (s; and in at least two
    /// periods) latches [`crate::Fault::CommandPublishFailed`] (reaction: hold).
    pub publish_fail_time_s: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct HoldConfig {
    /// Position gain per joint (N·m/rad); empty = derived (`arm::hold`).
    pub kp: Vec<f64>,
    /// Damping gain per joint (N·m·s/rad); empty = derived (critical damping).
    pub kd: Vec<f64>,
    /// ω of the derived gains (rad/s).
    pub bandwidth_rad_s: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LimitsConfig {
    /// |τ_i| ≤ tau_max_i (N·m); empty = URDF effort limits (`arm::hold::effort_limit`).
    pub tau_max: Vec<f64>,
    /// |τ_i(k) − τ_i(k−1)| ≤ tau_rate_max_i · T (N·m/s); empty = 1e4 each.
    pub tau_rate_max: Vec<f64>,
    /// Check joint position/velocity limits of the URDF (safe stop = Hold).
    pub check_joint_limits: bool,
    /// The position trip point is `margin` inside each URDF limit (rad or m).
    pub position_margin: f64,
    /// Trip when |q'_i| > velocity_factor · (URDF velocity limit).
    pub velocity_factor: f64,
    /// Consecutive refused/non-finite law outputs before a LawFailure fault (Hold);
    /// below it the last torque is repeated.
    pub law_failures_to_fault: u32,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ContactConfig {
    /// Detect contact loss at all.
    pub enabled: bool,
    /// λ ≥ threshold counts as contact (N).
    pub threshold_n: f64,
    /// λ < threshold continuously for this long (after contact was once established
    /// for `regain_time_s`) → ContactLost (s).
    pub loss_time_s: f64,
    /// λ ≥ threshold continuously for this long → contact (re-)established (s).
    pub regain_time_s: f64,
    pub resume: ContactResume,
}

/// Limits on accepted setpoints (see [`crate::validate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetpointLimits {
    /// Accepted force setpoints λd ∈ [force_min, force_max] (N).
    pub force_min: f64,
    pub force_max: f64,
    /// Accepted tool targets on the plane: [x_min, x_max, y_min, y_max] (m).
    pub workspace: [f64; 4],
    /// Accepted ramp times (s); 0 = a step (allowed only if the rate limits allow it).
    pub ramp_time_min: f64,
    pub ramp_time_max: f64,
    /// Peak rate of λd along the ramp ≤ this (N/s): the quintic ramp's peak is
    /// [`crate::validate::QUINTIC_PEAK`] · |Δλd| / ramp_time.
    pub max_force_rate: f64,
    /// Peak speed of the position target along the ramp ≤ this (m/s, straight-line
    /// distance on the plane): [`crate::validate::QUINTIC_PEAK`] · |Δp| / ramp_time.
    pub max_speed: f64,
    /// Too fast: stretch the ramp (default) or refuse the setpoint.
    pub ramp_policy: RampPolicy,
}

/// Limits on message time stamps (see [`crate::StampGuard`]).
#[derive(Debug, Clone, PartialEq)]
pub struct StampLimits {
    /// A stamp more than this ahead of the reference clock is rejected (s).
    pub max_future_s: f64,
    /// A stamp more than this behind the reference clock is rejected (s).
    pub max_past_s: f64,
    /// After this many consecutive backwards-but-self-consistent stamps the guard
    /// accepts the new time base (a restarted publisher, e.g. sim time back to 0);
    /// 0 = never.
    pub resync_after: u32,
}

/// The whole safety configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyConfig {
    /// Control period T (s).
    pub period_s: f64,
    /// Inactive → Running by itself when data first become fresh (else → Armed, which
    /// holds and waits for an arm request).
    pub auto_arm: bool,
    pub watchdog: WatchdogConfig,
    pub hold: HoldConfig,
    pub limits: LimitsConfig,
    pub contact: ContactConfig,
    pub setpoints: SetpointLimits,
    pub stamps: StampLimits,
    pub shutdown: ShutdownCommand,
}

fn finite(key: &str, v: f64, positive: bool) -> Result<(), ConfigError> {
    if v.is_finite() && (!positive || v > 0.0) && v >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError { key: key.into(), value: format!("{v}"), allowed: format!("a finite value{}", if positive { " > 0" } else { " ≥ 0" }) })
    }
}

fn per_joint(key: &str, v: &[f64], n: usize, positive: bool) -> Result<(), ConfigError> {
    if !v.is_empty() && v.len() != n {
        return Err(ConfigError { key: key.into(), value: format!("{} values", v.len()), allowed: format!("empty (derived) or exactly {n} values, one per joint") });
    }
    for (i, x) in v.iter().enumerate() {
        finite(&format!("{key}[{i}]"), *x, positive)?;
    }
    Ok(())
}

impl SafetyConfig {
    /// Is the configuration usable for `n_joints` joints (lengths, finite values,
    /// positive period and limits)? The ranges are the parameter table's (module docs).
    pub fn validate(&self, n_joints: usize) -> Result<(), ConfigError> {
        finite("period_s", self.period_s, true)?;
        finite("watchdog.max_age_periods", self.watchdog.max_age_periods, true)?;
        finite("watchdog.publish_fail_time_s", self.watchdog.publish_fail_time_s, false)?;
        per_joint("hold.kp", &self.hold.kp, n_joints, false)?;
        per_joint("hold.kd", &self.hold.kd, n_joints, false)?;
        finite("hold.bandwidth_rad_s", self.hold.bandwidth_rad_s, true)?;
        per_joint("limits.tau_max", &self.limits.tau_max, n_joints, true)?;
        per_joint("limits.tau_rate_max", &self.limits.tau_rate_max, n_joints, true)?;
        finite("limits.position_margin", self.limits.position_margin, false)?;
        finite("limits.velocity_factor", self.limits.velocity_factor, true)?;
        for (k, x) in [("contact.threshold_n", self.contact.threshold_n), ("contact.loss_time_s", self.contact.loss_time_s), ("contact.regain_time_s", self.contact.regain_time_s)] {
            finite(k, x, false)?;
        }
        Ok(())
    }

    /// Watchdog age in nanoseconds.
    pub fn max_age_ns(&self) -> i64 {
        (self.watchdog.max_age_periods * self.period_s * 1e9).round() as i64
    }
}
