//! Configuration of the safety layer (serde, `deny_unknown_fields`), with
//! [`SafetyConfig::validate`] naming the offending key and its allowed range.
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A configuration value outside its allowed range. `key` is the full dotted key
/// (e.g. `safety.watchdog.max_age_periods`).
#[derive(Debug, Clone, PartialEq, Error)]
#[error("parameter '{key}': {value} is not allowed; allowed: {allowed}")]
pub struct ConfigError {
    pub key: String,
    pub value: String,
    pub allowed: String,
}

/// What the torque output does while a fault is latched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reaction {
    /// Gravity-compensated joint position hold on the nominal model:
    /// τ = g(q_hold) + Kp (q_hold − q) − Kd q' (q, q' the newest valid sample).
    Hold,
    /// Keep sending the last torque that was sent before the fault.
    FreezeLastTorque,
    /// Send zero torque (reached at the torque-rate limit).
    ZeroTorque,
}

/// The single command sent on SIGINT/SIGTERM before the node exits (it stays applied
/// by the drive's zero-order hold, so it contains no feedback term).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShutdownCommand {
    /// g(q_last) of the nominal model, clamped to the torque limits.
    Gravity,
    /// Zero torque.
    Zero,
    /// The last torque sent.
    FreezeLastTorque,
}

/// What ends [`crate::State::ContactLost`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactResume {
    /// Back to Running by itself once λ ≥ threshold for `regain_time_s`.
    Auto,
    /// Needs λ ≥ threshold for `regain_time_s` AND a re-arm request.
    Rearm,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WatchdogConfig {
    /// A joint state or wrench older than this many control periods (wall-clock age
    /// since arrival) latches a fault. Allowed [1, 10000].
    pub max_age_periods: f64,
    /// Also watch the wrench stream (off for a pure position task without a sensor).
    pub check_wrench: bool,
    /// Reaction while the stale-data fault is latched.
    pub reaction: Reaction,
}

impl Default for WatchdogConfig {
    fn default() -> Self {
        WatchdogConfig { max_age_periods: 5.0, check_wrench: true, reaction: Reaction::Hold }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HoldConfig {
    /// Position gain per joint (N·m/rad); empty = min(ω²·M_ii, 2·effort_i), with
    /// M_ii the diagonal of the nominal mass matrix at the middle of the joint ranges
    /// and ω = `bandwidth_rad_s`.
    pub kp: Vec<f64>,
    /// Damping gain per joint (N·m·s/rad); empty = 2·sqrt(kp_i·M_ii) (critical damping
    /// of the decoupled joint).
    pub kd: Vec<f64>,
    /// ω of the derived gains (rad/s). Keep ω·T ≪ 1 (discrete stability of the damping).
    pub bandwidth_rad_s: f64,
}

impl Default for HoldConfig {
    fn default() -> Self {
        HoldConfig { kp: Vec::new(), kd: Vec::new(), bandwidth_rad_s: 30.0 }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LimitsConfig {
    /// |τ_i| ≤ tau_max_i (N·m); empty = URDF effort limits (1000 where absent).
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

impl Default for LimitsConfig {
    fn default() -> Self {
        LimitsConfig {
            tau_max: Vec::new(),
            tau_rate_max: Vec::new(),
            check_joint_limits: true,
            position_margin: 0.05,
            velocity_factor: 1.0,
            law_failures_to_fault: 3,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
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

impl Default for ContactConfig {
    fn default() -> Self {
        ContactConfig { enabled: true, threshold_n: 0.5, loss_time_s: 0.05, regain_time_s: 0.05, resume: ContactResume::Auto }
    }
}

/// What a setpoint whose ramp would be faster than `max_force_rate` / `max_speed` gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RampPolicy {
    /// Accepted with its ramp time stretched to the shortest one that keeps both rates
    /// (refused only if that exceeds `ramp_time_max`). The default: a reasonable target
    /// is reached, just not faster than allowed.
    Stretch,
    /// Refused; the previous setpoint stays.
    Refuse,
}

/// Limits on accepted setpoints (see [`crate::validate`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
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

impl Default for SetpointLimits {
    fn default() -> Self {
        SetpointLimits {
            force_min: 0.0,
            force_max: 60.0,
            workspace: [-1.0, 1.0, -1.0, 1.0],
            ramp_time_min: 0.0,
            ramp_time_max: 100.0,
            max_force_rate: 500.0,
            max_speed: 1.0,
            ramp_policy: RampPolicy::Stretch,
        }
    }
}

/// Limits on message time stamps (see [`crate::StampGuard`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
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

impl Default for StampLimits {
    fn default() -> Self {
        StampLimits { max_future_s: 0.5, max_past_s: 1.0, resync_after: 20 }
    }
}

/// The whole safety configuration (`safety:` section of the controller parameters).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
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
    /// Rate limiter for log lines: at most this many per second per reason.
    pub log_max_per_second: u32,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        SafetyConfig {
            period_s: 0.001,
            auto_arm: true,
            watchdog: WatchdogConfig::default(),
            hold: HoldConfig::default(),
            limits: LimitsConfig::default(),
            contact: ContactConfig::default(),
            setpoints: SetpointLimits::default(),
            stamps: StampLimits::default(),
            shutdown: ShutdownCommand::Gravity,
            log_max_per_second: 5,
        }
    }
}

fn range(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(ConfigError { key: format!("safety.{key}"), value: format!("{v}"), allowed: format!("[{lo}, {hi}]") })
    }
}

fn per_joint(key: &str, v: &[f64], n: Option<usize>, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if let Some(n) = n {
        if !v.is_empty() && v.len() != n {
            return Err(ConfigError {
                key: format!("safety.{key}"),
                value: format!("{} values", v.len()),
                allowed: format!("empty (default) or exactly {n} values, one per joint"),
            });
        }
    }
    for (i, x) in v.iter().enumerate() {
        range(&format!("{key}[{i}]"), *x, lo, hi)?;
    }
    Ok(())
}

impl SafetyConfig {
    /// Checks every key; `n_joints` (when known) checks the per-joint list lengths.
    pub fn validate(&self, n_joints: Option<usize>) -> Result<(), ConfigError> {
        range("period_s", self.period_s, 1e-5, 1.0)?;
        range("watchdog.max_age_periods", self.watchdog.max_age_periods, 1.0, 10000.0)?;
        per_joint("hold.kp", &self.hold.kp, n_joints, 0.0, 1e6)?;
        per_joint("hold.kd", &self.hold.kd, n_joints, 0.0, 1e5)?;
        range("hold.bandwidth_rad_s", self.hold.bandwidth_rad_s, 0.1, 0.2 / self.period_s)?;
        per_joint("limits.tau_max", &self.limits.tau_max, n_joints, 1e-6, 1e5)?;
        per_joint("limits.tau_rate_max", &self.limits.tau_rate_max, n_joints, 1e-6, 1e9)?;
        range("limits.position_margin", self.limits.position_margin, 0.0, 1.0)?;
        range("limits.velocity_factor", self.limits.velocity_factor, 0.01, 10.0)?;
        range("limits.law_failures_to_fault", self.limits.law_failures_to_fault as f64, 1.0, 1e6)?;
        range("contact.threshold_n", self.contact.threshold_n, 0.0, 1e4)?;
        range("contact.loss_time_s", self.contact.loss_time_s, 0.0, 10.0)?;
        range("contact.regain_time_s", self.contact.regain_time_s, 0.0, 10.0)?;
        let s = &self.setpoints;
        range("setpoints.force_min", s.force_min, -1e4, 1e4)?;
        range("setpoints.force_max", s.force_max, s.force_min, 1e4)?;
        for (i, w) in s.workspace.iter().enumerate() {
            range(&format!("setpoints.workspace[{i}]"), *w, -100.0, 100.0)?;
        }
        range("setpoints.workspace[1]", s.workspace[1], s.workspace[0], 100.0)?;
        range("setpoints.workspace[3]", s.workspace[3], s.workspace[2], 100.0)?;
        range("setpoints.ramp_time_min", s.ramp_time_min, 0.0, 1000.0)?;
        range("setpoints.ramp_time_max", s.ramp_time_max, s.ramp_time_min, 1000.0)?;
        range("setpoints.max_force_rate", s.max_force_rate, 1e-6, 1e9)?;
        range("setpoints.max_speed", s.max_speed, 1e-6, 1e3)?;
        range("stamps.max_future_s", self.stamps.max_future_s, 0.0, 1e6)?;
        range("stamps.max_past_s", self.stamps.max_past_s, 0.0, 1e6)?;
        range("log_max_per_second", self.log_max_per_second as f64, 0.0, 1e6)?;
        Ok(())
    }

    /// Watchdog age in nanoseconds.
    pub fn max_age_ns(&self) -> i64 {
        (self.watchdog.max_age_periods * self.period_s * 1e9).round() as i64
    }
}
