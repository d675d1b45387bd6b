//! The Hold reaction, usable alone: where to hold (captured from a joint sample,
//! optionally pulled a margin inside the joint limits) and the torque
//! τ = g(q_hold) + Kp (q_hold − q) − Kd q' of `arm::hold` on the nominal model.
use arm::{Data, HoldGains, Model, MAX_DOF};

use crate::config::HoldConfig;

/// Hold target and gains.
#[derive(Debug, Clone)]
pub struct HoldLaw {
    n: usize,
    gains: HoldGains,
    lo: [f64; MAX_DOF],
    hi: [f64; MAX_DOF],
    q_hold: [f64; MAX_DOF],
}

impl HoldLaw {
    /// Gains from `cfg` (derived from the nominal model where not given); a captured
    /// target clamped into `[lower + 2·margin, upper − 2·margin]` of each URDF limit
    /// (the middle if the range is narrower), a margin further in than the position
    /// trip point. Allocates (once).
    pub fn new(model: &Model, cfg: &HoldConfig, position_margin: f64) -> HoldLaw {
        let n = model.nv().min(MAX_DOF);
        let mut h = HoldLaw {
            n,
            gains: HoldGains::derive(model, cfg.bandwidth_rad_s, &cfg.kp, &cfg.kd),
            lo: [f64::NEG_INFINITY; MAX_DOF],
            hi: [f64::INFINITY; MAX_DOF],
            q_hold: [0.0; MAX_DOF],
        };
        let m = position_margin;
        for (i, l) in model.joint_limits().iter().enumerate().take(n) {
            if l.lower.is_finite() && l.upper.is_finite() && l.upper > l.lower {
                let mid = 0.5 * (l.lower + l.upper);
                h.lo[i] = (l.lower + 2.0 * m).min(mid);
                h.hi[i] = (l.upper - 2.0 * m).max(mid);
            }
        }
        h
    }

    pub fn gains(&self) -> &HoldGains {
        &self.gains
    }

    /// The joint position held.
    pub fn q_hold(&self) -> &[f64] {
        &self.q_hold[..self.n]
    }
    pub(crate) fn q_hold_array(&self) -> [f64; MAX_DOF] {
        self.q_hold
    }

    /// Hold at `q` (clamped inside the limits when `inside_limits`).
    pub fn capture(&mut self, q: &[f64], inside_limits: bool) {
        for i in 0..self.n.min(q.len()) {
            self.q_hold[i] = if inside_limits { q[i].max(self.lo[i]).min(self.hi[i]) } else { q[i] };
        }
    }

    /// The hold torque at the newest sample (q, v); `fresh`: that sample is fresh (else
    /// gravity only). Allocation-free.
    pub fn torque(&self, model: &Model, data: &mut Data, q: &[f64], v: &[f64], fresh: bool, out: &mut [f64; MAX_DOF]) {
        arm::hold_torque(model, data, &self.gains, &self.q_hold[..self.n], q, v, fresh, &mut out[..self.n]);
    }
}
