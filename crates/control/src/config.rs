//! From resolved parameter values to everything the tick is built of, checked once:
//! every value against its row of the table (type, range: done when resolving; array
//! lengths here, once the arm is known), then the rules between parameters. Errors name
//! the parameter a user writes. The same function validates a run-time change: the
//! candidate values as a whole ([`Config::from_values`] on them).
use nalgebra::Vector3;
use params::{Len, ParamError, Values};

use hybrid::{ControllerConfig, GainBounds, Law, ObserverConfig, SuperTwistingConfig};
use safety::{ContactConfig, HoldConfig, LimitsConfig, SafetyConfig, SetpointLimits, StampLimits, WatchdogConfig};

use crate::params::Params;

/// Everything the tick is built of, from one set of values.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    pub params: Params,
    /// The law's configuration (hybrid).
    pub law: ControllerConfig,
    /// The supervisor's configuration.
    pub safety: SafetyConfig,
    pub plane: arm::Plane,
    pub gravity: Vector3<f64>,
}

fn err(name: &str, reason: impl Into<String>) -> ParamError {
    ParamError::new(name, reason)
}

/// `v` must have one element per q1 joint (n − 1) when `used`.
fn q1_len(name: &str, v: &[f64], n: usize, used: &str) -> Result<(), ParamError> {
    if v.len() + 1 == n {
        Ok(())
    } else {
        Err(err(name, format!("has {} elements; needs {} with {used}", v.len(), Len::Q1.describe(Some(n)).unwrap_or_default())))
    }
}

impl Config {
    /// Checks `values` for the arm `model` (the URDF as loaded: joint names, limits) and
    /// builds the configuration.
    pub fn from_values(values: &Values, model: &arm::Model) -> Result<Config, ParamError> {
        let n = model.nv();
        if !(2..=arm::MAX_DOF).contains(&n) {
            return Err(err("urdf", format!("{n} actuated joints; 2..={} supported", arm::MAX_DOF)));
        }
        values.check_lengths(n)?;
        let p = Params::from_values(values)?;
        let names: Vec<String> = model.joint_names().to_vec();
        let q2 = if p.q2_joint.is_empty() { names.last().cloned().unwrap_or_default() } else { p.q2_joint.clone() };
        if !names.contains(&q2) {
            return Err(err("q2_joint", format!("'{q2}' is not a joint of the URDF {names:?}")));
        }
        let w = &p.workspace;
        if !(w[0] <= w[1] && w[2] <= w[3]) {
            return Err(err("limits.workspace", format!("{w:?}: needs x_min ≤ x_max and y_min ≤ y_max")));
        }
        if p.force_min > p.force_max {
            return Err(err("limits.force_min", format!("{} is above limits.force_max {}", p.force_min, p.force_max)));
        }
        if p.ramp_min > p.ramp_max {
            return Err(err("limits.ramp_time_min", format!("{} is above limits.ramp_time_max {}", p.ramp_min, p.ramp_max)));
        }
        if !(p.sp_ramp >= p.ramp_min && p.sp_ramp <= p.ramp_max) {
            return Err(err("setpoint.ramp_time", format!("{} is outside [limits.ramp_time_min, limits.ramp_time_max] = [{}, {}]", p.sp_ramp, p.ramp_min, p.ramp_max)));
        }
        if p.hold_bw > 0.2 * p.rate_hz {
            return Err(err("hold.bandwidth_rad_s", format!("{} is above 0.2·rate_hz = {} (discrete damping)", p.hold_bw, 0.2 * p.rate_hz)));
        }
        let plane = arm::Plane::new(Vector3::new(p.plane_normal[0], p.plane_normal[1], p.plane_normal[2]), p.plane_offset).map_err(|e| err("plane.normal", e.to_string()))?;
        match p.law {
            Law::SecondOrderObserver => {
                q1_len("gains.observer.p", &p.observer_p, n, "law second_order_observer")?;
                q1_len("gains.observer.gamma", &p.observer_gamma, n, "law second_order_observer")?;
                q1_len("gains.observer.cz", &p.observer_cz, n, "law second_order_observer")?;
            }
            Law::FirstOrder => q1_len("gains.first_order_gain", &p.first_order_gain, n, "law first_order")?,
            Law::SuperTwisting => {
                q1_len("gains.super_twisting.k1", &p.super_twisting_k1, n, "law super_twisting")?;
                q1_len("gains.super_twisting.k2", &p.super_twisting_k2, n, "law super_twisting")?;
            }
            Law::SecondOrder => {}
        }
        let declared = [&p.bounds_h, &p.bounds_d1, &p.bounds_d2].iter().filter(|v| !v.is_empty()).count();
        if declared != 0 && declared != 3 {
            return Err(err("gains.bounds.h", "gains.bounds.h, .d1 and .d2 are declared together or not at all"));
        }
        if let Some(i) = (0..p.bounds_d1.len().min(p.bounds_d2.len())).find(|&i| p.bounds_d2[i] < p.bounds_d1[i]) {
            return Err(err("gains.bounds.d2", format!("element {i} = {} is below gains.bounds.d1 = {}", p.bounds_d2[i], p.bounds_d1[i])));
        }
        let law = law_config(&p, names, q2, n, model);
        // the law's structural check cannot fail after the checks above; if it does, the
        // message names the law's field
        law.validate().map_err(|e| err("gains", format!("the law refuses this configuration: {e}")))?;
        let safety = safety_config(&p, &law);
        safety.validate(n).map_err(|e| err(&e.key, format!("the supervisor refuses: {e}")))?;
        let gravity = Vector3::new(p.gravity[0], p.gravity[1], p.gravity[2]);
        Ok(Config { params: p, law, safety, plane, gravity })
    }

    /// The setpoint limits (checked by the setpoint receiver, and by the tick's ramp
    /// backstop).
    pub fn setpoint_limits(&self) -> SetpointLimits {
        setpoint_limits(&self.params)
    }
}

fn opt(v: &[f64]) -> Option<Vec<f64>> {
    (!v.is_empty()).then(|| v.to_vec())
}

fn law_config(p: &Params, joint_names: Vec<String>, q2_joint: String, n: usize, model: &arm::Model) -> ControllerConfig {
    ControllerConfig {
        joint_names,
        q2_joint,
        mode: p.mode,
        law: p.law,
        period_s: 1.0 / p.rate_hz,
        c: p.c.clone(),
        wm: p.wm.clone(),
        alpha: p.alpha.clone(),
        beta: p.beta.clone(),
        noise_guard: p.noise_guard.clone(),
        k2: p.k2,
        sign_j2: p.sign_j2,
        tau_max: opt(&p.tau_max).unwrap_or_else(|| (0..n).map(|i| arm::hold::effort_limit(model, i)).collect()),
        tau_rate_max: opt(&p.tau_rate_max).unwrap_or_else(|| vec![1e4; n]),
        start: p.start,
        observer: (p.law == Law::SecondOrderObserver).then(|| ObserverConfig { p: p.observer_p.clone(), gamma: p.observer_gamma.clone(), cz: p.observer_cz.clone() }),
        first_order_gain: p.first_order_gain.clone(),
        first_order_boundary_layer: p.first_order_boundary_layer,
        super_twisting: (p.law == Law::SuperTwisting).then(|| SuperTwistingConfig { k1: p.super_twisting_k1.clone(), k2: p.super_twisting_k2.clone() }),
        bounds: opt(&p.bounds_h).map(|h| GainBounds { h, d1: p.bounds_d1.clone(), d2: p.bounds_d2.clone() }),
        contact_threshold_n: p.contact_threshold,
        sliding_threshold: p.sliding_threshold,
    }
}

fn setpoint_limits(p: &Params) -> SetpointLimits {
    SetpointLimits {
        force_min: p.force_min,
        force_max: p.force_max,
        workspace: [p.workspace[0], p.workspace[1], p.workspace[2], p.workspace[3]],
        ramp_time_min: p.ramp_min,
        ramp_time_max: p.ramp_max,
        max_force_rate: p.force_rate_max,
        max_speed: p.speed_max,
        ramp_policy: p.ramp_policy,
    }
}

/// The supervisor's configuration (docs/SAFETY.md, Wiring). The torque limits are the
/// law's (URDF efforts where not given), so the two clamp alike.
fn safety_config(p: &Params, law: &ControllerConfig) -> SafetyConfig {
    SafetyConfig {
        period_s: 1.0 / p.rate_hz,
        auto_arm: p.auto_arm,
        watchdog: WatchdogConfig { max_age_periods: (p.max_age * p.rate_hz).max(1.0), check_wrench: p.check_wrench, reaction: p.reaction, publish_fail_time_s: p.publish_fail_time },
        hold: HoldConfig { kp: p.hold_kp.clone(), kd: p.hold_kd.clone(), bandwidth_rad_s: p.hold_bw },
        limits: LimitsConfig {
            tau_max: law.tau_max.clone(),
            tau_rate_max: law.tau_rate_max.clone(),
            check_joint_limits: p.check_joint_limits,
            position_margin: p.position_margin,
            velocity_factor: p.velocity_factor,
            law_failures_to_fault: p.law_failures.clamp(1, u32::MAX as i64) as u32,
        },
        contact: ContactConfig {
            enabled: p.contact_enabled,
            threshold_n: p.contact_threshold,
            loss_time_s: p.contact_loss_time,
            regain_time_s: p.contact_regain_time,
            resume: p.contact_resume,
        },
        setpoints: setpoint_limits(p),
        stamps: StampLimits { max_future_s: p.stamp_future, max_past_s: p.stamp_past, resync_after: p.stamp_resync.clamp(0, u32::MAX as i64) as u32 },
        shutdown: p.shutdown,
    }
}
