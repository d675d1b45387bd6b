//! Gains that may change while the controller runs (`ros2 param set` in the node):
//! [`LiveGains`] (`Copy`, fixed size: it crosses a single-slot handoff to the control
//! thread) is applied by [`crate::Controller::set_gains`] between two steps without
//! allocating.
//!
//! What changes and what is kept: c (s1 = e1' + c·e1), WM, α, β (Algorithm 1, law
//! `second_order` / `second_order_observer`) and K2 (force loop). The torque integrators
//! x1, x2, the reference (setpoint ramp) and the last torque are kept, so the torque
//! stays continuous: the second-order laws output the torque *derivative*, which stays
//! bounded by α·WM. A channel whose WM/α/β changed restarts its sliding-mode memory
//! (Algorithm 1's singular point z1M is set from the next sample, as at t = 0 — the
//! convergence argument of the paper starts from any state); the other channels keep
//! theirs. The allowed ranges are the parameter table's (crate `control`), checked by
//! the caller before handing the gains over; `set_gains` refuses only what would break
//! the law (non-finite or non-positive values, an Algorithm 1 channel smc refuses).
use arm::MAX_DOF;

use crate::config::ControllerConfig;

/// The live-settable gains (first `n1` entries used).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveGains {
    pub n1: usize,
    pub c: [f64; MAX_DOF],
    pub wm: [f64; MAX_DOF],
    pub alpha: [f64; MAX_DOF],
    pub beta: [f64; MAX_DOF],
    pub k2: f64,
}

/// A refused gain (allocation-free): which field, which component.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("gain {field}[{index}] would break the law (non-finite, not positive, outside Algorithm 1's domain) or the count is wrong")]
pub struct GainError {
    pub field: &'static str,
    pub index: usize,
}

impl LiveGains {
    /// From configuration vectors; missing entries are 0.
    pub fn from_config(cfg: &ControllerConfig) -> LiveGains {
        let n1 = cfg.n().saturating_sub(1).min(MAX_DOF);
        let mut g = LiveGains { n1, c: [0.0; MAX_DOF], wm: [0.0; MAX_DOF], alpha: [0.0; MAX_DOF], beta: [0.0; MAX_DOF], k2: cfg.k2 };
        for i in 0..n1 {
            g.c[i] = cfg.c.get(i).copied().unwrap_or(0.0);
            g.wm[i] = cfg.wm.get(i).copied().unwrap_or(0.0);
            g.alpha[i] = cfg.alpha.get(i).copied().unwrap_or(0.0);
            g.beta[i] = cfg.beta.get(i).copied().unwrap_or(0.0);
        }
        g
    }
}
