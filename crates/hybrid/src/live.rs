//! Gains that may change while the controller runs (`ros2 param set` in the node):
//! [`LiveGains`] (`Copy`, fixed size: it crosses a single-slot mailbox) and
//! [`Controller::set_gains`], applied between two steps without allocating.
//!
//! What changes and what is kept: c (s1 = e1' + c·e1), WM, α, β (Algorithm 1, law
//! `second_order` / `second_order_observer`) and K2 (force loop). The torque integrators
//! x1, x2, the reference (setpoint ramp) and the last torque are kept, so the torque
//! stays continuous: the second-order laws output the torque *derivative*, which stays
//! bounded by α·WM. A channel whose WM/α/β changed restarts its sliding-mode memory
//! (Algorithm 1's singular point z1M is set from the next sample, as at t = 0 — the
//! convergence argument of the paper starts from any state); the other channels keep
//! theirs. The gain-condition report of construction is not recomputed (it allocates);
//! a caller that declared bounds should check the new gains with
//! [`crate::gains::report`] on a candidate configuration before handing them over.
use smc::{Channel, LawConfig, ObserverParams, SuboptimalParams};

use crate::config::{ControllerConfig, Law, MAX_DOF};
use crate::controller::Controller;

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
#[error("gain {field}[{index}] is outside its range (see ControllerConfig::validate) or the count is wrong")]
pub struct GainError {
    pub field: &'static str,
    pub index: usize,
}

impl LiveGains {
    /// From (validated) configuration vectors; missing entries are 0.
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

    /// The same ranges as [`ControllerConfig::validate`]: c ∈ (0, 1e4], WM ∈ (0, 1e6],
    /// α ∈ (1, 100], β ∈ [0.5, 1), K2 ∈ (0, 1e6]; NaN fails.
    pub fn check(&self, n1: usize) -> Result<(), GainError> {
        if self.n1 != n1 || n1 > MAX_DOF {
            return Err(GainError { field: "n1", index: self.n1 });
        }
        let inr = |x: f64, lo: f64, hi: f64, lo_open: bool, hi_open: bool| {
            x.is_finite() && (if lo_open { x > lo } else { x >= lo }) && (if hi_open { x < hi } else { x <= hi })
        };
        for i in 0..n1 {
            if !inr(self.c[i], 0.0, 1e4, true, false) {
                return Err(GainError { field: "c", index: i });
            }
            if !inr(self.wm[i], 0.0, 1e6, true, false) {
                return Err(GainError { field: "wm", index: i });
            }
            if !inr(self.alpha[i], 1.0, 100.0, true, false) {
                return Err(GainError { field: "alpha", index: i });
            }
            if !inr(self.beta[i], 0.5, 1.0, false, true) {
                return Err(GainError { field: "beta", index: i });
            }
        }
        if !inr(self.k2, 0.0, 1e6, true, false) {
            return Err(GainError { field: "k2", index: 0 });
        }
        Ok(())
    }
}

impl Controller {
    /// The gains in use.
    pub fn live_gains(&self) -> LiveGains {
        LiveGains::from_config(self.config())
    }

    /// Applies new gains between two steps (see the module docs). `Ok(true)` when
    /// something changed, `Ok(false)` for the same gains, `Err` (nothing changed) for a
    /// value out of range. Allocation-free and panic-free.
    pub fn set_gains(&mut self, g: &LiveGains) -> Result<bool, GainError> {
        let n1 = self.n1_live();
        g.check(n1)?;
        let cur = self.live_gains();
        if cur == *g {
            return Ok(false);
        }
        let law = self.config().law;
        let second_order = matches!(law, Law::SecondOrder | Law::SecondOrderObserver);
        // build every changed channel first, so that a refusal changes nothing
        let mut new_ch: [Option<Channel>; MAX_DOF] = [None; MAX_DOF];
        if second_order {
            let cfg = self.config();
            for (i, slot) in new_ch.iter_mut().enumerate().take(n1) {
                if g.wm[i] == cur.wm[i] && g.alpha[i] == cur.alpha[i] && g.beta[i] == cur.beta[i] {
                    continue;
                }
                let guard = cfg.noise_guard.get(i).copied().unwrap_or(0.0);
                let alg = SuboptimalParams::new(g.wm[i], g.alpha[i], g.beta[i]).with_guard(guard);
                let lc = match (&cfg.observer, law) {
                    (Some(o), Law::SecondOrderObserver) => LawConfig::Observer(ObserverParams { alg, p: o.p[i], gamma: o.gamma[i], cz: o.cz[i] }),
                    _ => LawConfig::SecondOrder(alg),
                };
                *slot = Some(Channel::new(&lc).map_err(|_| GainError { field: "wm", index: i })?);
            }
        }
        self.apply_live_gains(g, &new_ch[..n1]);
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Controller, Law, Measurement, Mode, Setpoint};

    fn ctl() -> (Controller, arm::Model) {
        let urdf = format!("{}/../../config/arm4dof.urdf", env!("CARGO_MANIFEST_DIR"));
        let model = arm::Model::from_urdf_file(std::path::Path::new(&urdf), "tool0").unwrap();
        let cfg = ControllerConfig::paper_arm4(Mode::UncertainJ, Law::SecondOrder);
        let plane = arm::Plane::new(nalgebra::Vector3::new(0.0, 0.0, 1.0), 0.05).unwrap();
        (Controller::new(cfg, Some(model.clone()), plane).unwrap(), model)
    }

    #[test]
    fn set_gains_changes_the_law_not_the_torque_state() {
        let (mut c, _) = ctl();
        let q = [0.0, -0.5, 1.6, -0.1];
        let v = [0.0; 4];
        let mut m = Measurement { t: 0.0, q: &q, v: &v, lambda: 10.0, effort: None };
        c.start(&m).unwrap();
        let sp = Setpoint::joint(10.0, &[0.0, 1.6, -0.1], 0.3);
        let mut tau = [0.0; 4];
        for k in 1..50 {
            m.t = k as f64 * 1e-3;
            c.step(&m, &sp, &mut tau).unwrap();
        }
        let tau_before = tau;
        let mut g = c.live_gains();
        assert_eq!(c.set_gains(&g), Ok(false), "same gains: nothing to do");
        g.k2 = 12.0;
        g.wm[1] = 20.0;
        g.c[0] = 4.0;
        assert_eq!(c.set_gains(&g), Ok(true));
        assert_eq!(c.live_gains(), g);
        assert_eq!(c.config().k2, 12.0);
        assert_eq!(c.config().wm[1], 20.0);
        // the next torque moves by at most T·max(α·WM, K2) (the integrators are kept; a
        // restart would jump to g(q), tens of N·m away)
        m.t = 0.050;
        c.step(&m, &sp, &mut tau).unwrap();
        let rate = (0..3).map(|i| g.alpha[i] * g.wm[i].max(60.0)).fold(g.k2.max(30.0), f64::max);
        for i in 0..4 {
            assert!((tau[i] - tau_before[i]).abs() <= rate * 1e-3 + 1e-9, "joint {i}: {} → {}", tau_before[i], tau[i]);
        }
        // out of range: refused, nothing changed
        let mut bad = g;
        bad.beta[2] = 1.0;
        assert_eq!(c.set_gains(&bad), Err(GainError { field: "beta", index: 2 }));
        bad = g;
        bad.alpha[0] = f64::NAN;
        assert_eq!(c.set_gains(&bad), Err(GainError { field: "alpha", index: 0 }));
        bad = g;
        bad.n1 = 2;
        assert!(c.set_gains(&bad).is_err());
        assert_eq!(c.live_gains(), g);
    }

    #[test]
    fn live_gains_match_a_controller_built_with_them() {
        // a controller that switched gains live behaves like one built with them, once
        // both restarted (same law state from the start)
        let (mut a, model) = ctl();
        let mut cfg = ControllerConfig::paper_arm4(Mode::UncertainJ, Law::SecondOrder);
        cfg.k2 = 17.0;
        cfg.wm = vec![40.0, 25.0, 4.0];
        cfg.c = vec![6.0, 7.0, 9.0];
        let plane = arm::Plane::new(nalgebra::Vector3::new(0.0, 0.0, 1.0), 0.05).unwrap();
        let mut b = Controller::new(cfg.clone(), Some(model), plane).unwrap();
        a.set_gains(&LiveGains::from_config(&cfg)).unwrap();
        let q = [0.0, -0.5, 1.6, -0.1];
        let v = [0.01, 0.0, -0.02, 0.0];
        let mut m = Measurement { t: 0.0, q: &q, v: &v, lambda: 8.0, effort: None };
        a.start(&m).unwrap();
        b.start(&m).unwrap();
        let sp = Setpoint::joint(10.0, &[0.1, 1.5, -0.1], 0.3);
        let (mut ta, mut tb) = ([0.0; 4], [0.0; 4]);
        for k in 1..100 {
            m.t = k as f64 * 1e-3;
            a.step(&m, &sp, &mut ta).unwrap();
            b.step(&m, &sp, &mut tb).unwrap();
            assert_eq!(ta, tb, "step {k}");
        }
    }
}
