//! The law's configuration: which form (mode), which position law, the gains, limits.
//!
//! This struct is what [`crate::Controller`] is built from; the deployed values, their
//! defaults, ranges and units are declared once, in the controller's parameter table
//! (crate `control`, `control::params`), which validates them (with the parameter
//! names a user writes) before building this. [`ControllerConfig::validate`] checks only
//! what the law needs to be well-formed — counts, names, finiteness, the presence of
//! the selected law's gains — so that a library user cannot build a broken controller;
//! it does not repeat the table's ranges.
use arm::MAX_DOF;

params::named_enum! {
    /// Which form of the hybrid law (paper §4 or §4.1).
    pub enum Mode {
        /// §4, eq. (16)–(18): J known, decoupling τ = H⁺τ1 + Jᵀτ2 (needs the model in step).
        KnownJ = "known_j",
        /// §4.1, eq. (19)–(23): τ = [τ1; τ2] joint torques, only sign(J2) known; the step
        /// evaluates no model at all.
        #[default]
        UncertainJ = "uncertain_j",
    }
}

params::named_enum! {
    /// The position-loop law acting on s1 = e1' + c·e1.
    pub enum Law {
        /// Algorithm 1 (§2, eq. 3) applied directly to each component of s1, v1 = τ1'
        /// integrated (τ1 = ∫v1 continuous). ALGORITHM.md §5: converges in finite time with
        /// O(T²) accuracy under sampling; the default.
        #[default]
        SecondOrder = "second_order",
        /// §3, eq. (11)–(13): Algorithm 1 on e = s1 − z with the observer z'' = −P v1 + w,
        /// w = −Γ·sign(z' + c_z z). Needs `observer`.
        SecondOrderObserver = "second_order_observer",
        /// First-order sliding mode baseline: τ1 = τ1(0) − K·sat(s1/φ) (φ = 0: sign).
        /// Uses `first_order_gain` and `first_order_boundary_layer`.
        FirstOrder = "first_order",
        /// Super-twisting: τ1 = τ1(0) − k1·|s1|^½·sign(s1) + u, u' = −k2·sign(s1).
        /// Uses `super_twisting`.
        SuperTwisting = "super_twisting",
    }
}

impl Law {
    /// Algorithm 1 laws (WM, α, β are theirs); the baselines output the torque offset.
    pub fn is_algorithm1(self) -> bool {
        matches!(self, Law::SecondOrder | Law::SecondOrderObserver)
    }
}

params::named_enum! {
    /// Where the integrators τ = ∫v start (bumpless start).
    pub enum Start {
        /// τ(0) = g(q0) from the nominal model (λ(0) ≈ 0, no jump). Needs the model, at start
        /// time only.
        #[default]
        GravityHold = "gravity_hold",
        /// τ(0) = the measured joint effort (`Measurement::effort`).
        MeasuredEffort = "measured_effort",
    }
}

/// Observer parameters of §3, eq. (11), one entry per s1 component.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ObserverConfig {
    /// Diagonal of P (eq. 11), P = diag(p) (ALGORITHM.md §5: the smallest diagonal P that
    /// makes (P + B11)·diag(WM) diagonally dominant works better than p·I).
    pub p: Vec<f64>,
    /// Γ of the observer's first-order loop w = −Γ·sign(s_z).
    pub gamma: Vec<f64>,
    /// c_z of s_z = z' + c_z·z (1/s).
    pub cz: Vec<f64>,
}

/// Super-twisting gains, one entry per s1 component.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SuperTwistingConfig {
    /// Proportional gain k1 (N·m / (rad/s)^½).
    pub k1: Vec<f64>,
    /// Integral gain k2 (N·m/s).
    pub k2: Vec<f64>,
}

/// Declared bounds for the gain-condition check of eq. (4)/(10): per s1 channel,
/// |F_i| < h_i and d1_i < B11ii < d2_i.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GainBounds {
    pub h: Vec<f64>,
    pub d1: Vec<f64>,
    pub d2: Vec<f64>,
}

/// Full law configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// Joint names in the order of q (n ≤ MAX_DOF).
    pub joint_names: Vec<String>,
    /// The joint used as q2 (force channel, m = 1); |J2| must stay away from 0.
    pub q2_joint: String,
    pub mode: Mode,
    pub law: Law,
    /// Control period T (s).
    pub period_s: f64,
    /// c of s1 = e1' + c·e1 (1/s), one per q1 component (n − 1).
    pub c: Vec<f64>,
    /// Algorithm 1 amplitude WM (N·m/s), per q1 component.
    pub wm: Vec<f64>,
    /// Algorithm 1 asymmetry α > 1, per q1 component.
    pub alpha: Vec<f64>,
    /// Anticipation β ∈ [0.5, 1) (switch at β·s1M; 0.5 is the original rule), per component.
    pub beta: Vec<f64>,
    /// Noise guard of the singular-point detector: minimum excursion (units of s1, rad/s)
    /// that a difference must exceed to count as a direction change. One per component, or empty.
    pub noise_guard: Vec<f64>,
    /// Force-loop gain K2: v2 = +K2·sign(λ − λd) (known J, N/s) or
    /// v2 = +K2·sign(J2)·sign(λ − λd) (uncertain J, N·m/s). ALGORITHM.md §5.
    pub k2: f64,
    /// sign(J2) = sign(∂Φ/∂q2) at the working configurations (uncertain-J mode).
    pub sign_j2: f64,
    /// Joint torque limits |τ_i| ≤ tau_max_i (N·m), per joint (n).
    pub tau_max: Vec<f64>,
    /// Joint torque-rate limits |τ_i'| ≤ tau_rate_max_i (N·m/s), per joint (n).
    pub tau_rate_max: Vec<f64>,
    pub start: Start,
    /// Observer parameters (law = second_order_observer).
    pub observer: Option<ObserverConfig>,
    /// First-order SMC amplitude K (N·m), per q1 component (law = first_order).
    pub first_order_gain: Vec<f64>,
    /// Boundary-layer width φ of the first-order law (rad/s); 0 = pure sign.
    pub first_order_boundary_layer: f64,
    /// Super-twisting gains (law = super_twisting).
    pub super_twisting: Option<SuperTwistingConfig>,
    /// Declared bounds for the gain-condition report (optional).
    pub bounds: Option<GainBounds>,
    /// λ above this counts as contact (N), for [`crate::Diagnostics::contact`].
    pub contact_threshold_n: f64,
    /// Phase = Sliding while max_i |s1_i| < this (rad/s).
    pub sliding_threshold: f64,
}

/// A configuration the law cannot be built from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("config field `{field}`: {problem} (needs: {allowed})")]
    Field { field: String, problem: String, allowed: String },
    #[error("model: {0}")]
    Model(String),
}

pub(crate) fn field_err(field: &str, problem: impl Into<String>, allowed: impl Into<String>) -> ConfigError {
    ConfigError::Field { field: field.into(), problem: problem.into(), allowed: allowed.into() }
}

/// `v` has `len` finite entries (`positive`: each > 0).
fn check_vec(field: &str, v: &[f64], len: usize, positive: bool) -> Result<(), ConfigError> {
    let want = || format!("{len} finite values{}", if positive { " > 0" } else { "" });
    if v.len() != len {
        return Err(field_err(field, format!("has {} entries", v.len()), want()));
    }
    match v.iter().position(|x| !x.is_finite() || (positive && !(*x > 0.0))) {
        Some(i) => Err(field_err(&format!("{field}[{i}]"), format!("is {}", v[i]), want())),
        None => Ok(()),
    }
}

impl ControllerConfig {
    /// Number of joints n.
    pub fn n(&self) -> usize {
        self.joint_names.len()
    }

    /// Index of q2 in q.
    pub fn q2_index(&self) -> Option<usize> {
        self.joint_names.iter().position(|j| j == &self.q2_joint)
    }

    /// Is the law well-formed: 2..=MAX_DOF unique joints, q2 among them, one gain per
    /// q1 joint (finite, and > 0 where the law divides or integrates by it), one limit
    /// per joint, the selected law's own gains present, sign_j2 = ±1, the period > 0.
    /// The parameters' ranges are the table's (module docs), not checked here.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let n = self.n();
        if !(2..=MAX_DOF).contains(&n) {
            return Err(field_err("joint_names", format!("has {n} joints"), format!("2..={MAX_DOF} joints")));
        }
        for (i, a) in self.joint_names.iter().enumerate() {
            if self.joint_names[..i].contains(a) {
                return Err(field_err("joint_names", format!("`{a}` appears twice"), "unique names"));
            }
        }
        if self.q2_index().is_none() {
            return Err(field_err("q2_joint", format!("`{}` is not in joint_names", self.q2_joint), "one of joint_names"));
        }
        let n1 = n - 1;
        if !(self.period_s.is_finite() && self.period_s > 0.0) {
            return Err(field_err("period_s", format!("is {}", self.period_s), "a finite period > 0"));
        }
        check_vec("c", &self.c, n1, true)?;
        check_vec("wm", &self.wm, n1, true)?;
        check_vec("alpha", &self.alpha, n1, true)?;
        check_vec("beta", &self.beta, n1, true)?;
        if !self.noise_guard.is_empty() {
            check_vec("noise_guard", &self.noise_guard, n1, false)?;
        }
        if !(self.k2.is_finite() && self.k2 > 0.0) {
            return Err(field_err("k2", format!("is {}", self.k2), "a finite gain > 0"));
        }
        if !(self.sign_j2 == 1.0 || self.sign_j2 == -1.0) {
            return Err(field_err("sign_j2", format!("is {}", self.sign_j2), "+1 or -1"));
        }
        check_vec("tau_max", &self.tau_max, n, true)?;
        check_vec("tau_rate_max", &self.tau_rate_max, n, true)?;
        for (f, x) in [("contact_threshold_n", self.contact_threshold_n), ("sliding_threshold", self.sliding_threshold), ("first_order_boundary_layer", self.first_order_boundary_layer)] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(field_err(f, format!("is {x}"), "finite and ≥ 0"));
            }
        }
        match self.law {
            Law::SecondOrder => {}
            Law::SecondOrderObserver => {
                let o = self.observer.as_ref().ok_or_else(|| field_err("observer", "is missing", "required when law = second_order_observer"))?;
                check_vec("observer.p", &o.p, n1, false)?;
                check_vec("observer.gamma", &o.gamma, n1, false)?;
                check_vec("observer.cz", &o.cz, n1, true)?;
            }
            Law::FirstOrder => check_vec("first_order_gain", &self.first_order_gain, n1, true)?,
            Law::SuperTwisting => {
                let s = self.super_twisting.as_ref().ok_or_else(|| field_err("super_twisting", "is missing", "required when law = super_twisting"))?;
                check_vec("super_twisting.k1", &s.k1, n1, true)?;
                check_vec("super_twisting.k2", &s.k2, n1, true)?;
            }
        }
        if let Some(b) = &self.bounds {
            check_vec("bounds.h", &b.h, n1, false)?;
            check_vec("bounds.d1", &b.d1, n1, true)?;
            check_vec("bounds.d2", &b.d2, n1, true)?;
            if let Some(i) = (0..n1).find(|&i| b.d2[i] < b.d1[i]) {
                return Err(field_err(&format!("bounds.d2[{i}]"), format!("{} < d1 = {}", b.d2[i], b.d1[i]), "d2 ≥ d1"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use params::Named;

    pub(crate) fn sample() -> ControllerConfig {
        ControllerConfig {
            joint_names: vec!["a".into(), "b".into(), "c".into(), "d".into()],
            q2_joint: "b".into(),
            mode: Mode::UncertainJ,
            law: Law::SecondOrder,
            period_s: 1e-3,
            c: vec![10.0; 3],
            wm: vec![10.0; 3],
            alpha: vec![1.5; 3],
            beta: vec![0.5; 3],
            noise_guard: vec![],
            k2: 20.0,
            sign_j2: -1.0,
            tau_max: vec![50.0; 4],
            tau_rate_max: vec![1000.0; 4],
            start: Start::GravityHold,
            observer: None,
            first_order_gain: vec![],
            first_order_boundary_layer: 0.0,
            super_twisting: None,
            bounds: None,
            contact_threshold_n: 0.5,
            sliding_threshold: 1e-2,
        }
    }

    #[test]
    fn valid_sample_passes() {
        sample().validate().unwrap();
    }

    #[test]
    fn errors_name_the_field() {
        let mut c = sample();
        c.alpha[1] = f64::NAN;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("alpha[1]"), "{e}");
        let mut c = sample();
        c.wm.pop();
        assert!(c.validate().unwrap_err().to_string().contains("`wm`"));
        let mut c = sample();
        c.q2_joint = "zz".into();
        assert!(c.validate().unwrap_err().to_string().contains("q2_joint"));
        let mut c = sample();
        c.sign_j2 = 0.3;
        assert!(c.validate().unwrap_err().to_string().contains("sign_j2"));
        let mut c = sample();
        c.law = Law::SecondOrderObserver;
        assert!(c.validate().unwrap_err().to_string().contains("observer"));
        let mut c = sample();
        c.period_s = f64::NAN;
        assert!(c.validate().unwrap_err().to_string().contains("period_s"));
    }

    /// One parser per enum: every name parses back to its variant (also with `-` for
    /// `_`, the command-line spelling), unknown names are refused with the list.
    #[test]
    fn enum_names_round_trip() {
        for &l in Law::ALL {
            assert_eq!(l.name().parse::<Law>(), Ok(l));
            assert_eq!(l.name().replace('_', "-").parse::<Law>(), Ok(l));
        }
        for &m in Mode::ALL {
            assert_eq!(m.name().parse::<Mode>(), Ok(m));
        }
        for &s in Start::ALL {
            assert_eq!(s.to_string().parse::<Start>(), Ok(s));
        }
        let e = "third_order".parse::<Law>().unwrap_err();
        assert!(e.contains("second_order | second_order_observer | first_order | super_twisting"), "{e}");
        assert_eq!(Law::default(), Law::SecondOrder);
        assert_eq!(Mode::default(), Mode::UncertainJ);
    }
}
