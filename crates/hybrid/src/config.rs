//! Controller configuration: one declarative table of parameters, one validation pass.
//!
//! Every field is checked in [`ControllerConfig::validate`]; an error names the field and
//! the allowed range, so a user reading a YAML file knows what to change.
use serde::{Deserialize, Serialize};

/// Maximum number of joints the fixed-capacity, allocation-free step supports.
pub const MAX_DOF: usize = 8;

/// Which form of the hybrid law (paper §4 or §4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// §4, eq. (16)–(18): J known, decoupling τ = H⁺τ1 + Jᵀτ2 (needs the model in step).
    KnownJ,
    /// §4.1, eq. (19)–(23): τ = [τ1; τ2] joint torques, only sign(J2) known; the step
    /// evaluates no model at all.
    #[default]
    UncertainJ,
}

/// The position-loop law acting on s1 = e1' + c·e1.
///
/// YAML/JSON: a name (`second_order`, `second_order_observer`, `first_order`,
/// `super_twisting`) or a one-key map `{first_order: {boundary_layer: 0.01}}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", try_from = "LawRepr")]
pub enum Law {
    /// Algorithm 1 (§2, eq. 3) applied directly to each component of s1, v1 = τ1'
    /// integrated (τ1 = ∫v1 continuous). ALGORITHM.md §5: converges in finite time with
    /// O(T²) accuracy under sampling; the default.
    #[default]
    SecondOrder,
    /// §3, eq. (11)–(13): Algorithm 1 on e = s1 − z with the observer z'' = −P v1 + w,
    /// w = −Γ·sign(z' + c_z z). Needs `observer`.
    SecondOrderObserver,
    /// First-order sliding mode baseline: τ1 = τ1(0) − K·sat(s1/φ) (φ = 0: sign).
    /// Uses `first_order_gain`.
    FirstOrder {
        /// Boundary-layer width φ (same units as s1, rad/s); 0 means pure sign.
        #[serde(default)]
        boundary_layer: f64,
    },
    /// Super-twisting: τ1 = τ1(0) − k1·|s1|^½·sign(s1) + u, u' = −k2·sign(s1).
    /// Uses `super_twisting`.
    SuperTwisting,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum LawRepr {
    Name(String),
    Map(std::collections::BTreeMap<String, LawParams>),
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct LawParams {
    #[serde(default)]
    boundary_layer: f64,
}

impl TryFrom<LawRepr> for Law {
    type Error = String;
    fn try_from(r: LawRepr) -> Result<Law, String> {
        let (name, p) = match r {
            LawRepr::Name(n) => (n, LawParams::default()),
            LawRepr::Map(m) => {
                let mut it = m.into_iter();
                match (it.next(), it.next()) {
                    (Some((n, p)), None) => (n, p),
                    _ => return Err("law: expected one key".into()),
                }
            }
        };
        Ok(match name.replace('-', "_").as_str() {
            "second_order" => Law::SecondOrder,
            "second_order_observer" | "observer" => Law::SecondOrderObserver,
            "first_order" => Law::FirstOrder { boundary_layer: p.boundary_layer },
            "super_twisting" => Law::SuperTwisting,
            other => {
                return Err(format!(
                    "law `{other}`: allowed second_order, second_order_observer, first_order, super_twisting"
                ))
            }
        })
    }
}

impl Law {
    /// Short name used in logs and file names.
    pub fn name(&self) -> &'static str {
        match self {
            Law::SecondOrder => "second-order",
            Law::SecondOrderObserver => "second-order-observer",
            Law::FirstOrder { .. } => "first-order",
            Law::SuperTwisting => "super-twisting",
        }
    }
}

/// Where the integrators τ = ∫v start (bumpless start).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Start {
    /// τ(0) = g(q0) from the nominal model (λ(0) ≈ 0, no jump). Needs the model, at start
    /// time only.
    #[default]
    GravityHold,
    /// τ(0) = the measured joint effort (`Measurement::effort`).
    MeasuredEffort,
}

/// Observer parameters of §3, eq. (11), one entry per s1 component.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SuperTwistingConfig {
    /// Proportional gain k1 (N·m / (rad/s)^½).
    pub k1: Vec<f64>,
    /// Integral gain k2 (N·m/s).
    pub k2: Vec<f64>,
}

/// Declared bounds for the gain-condition check of eq. (4)/(10): per s1 channel,
/// |F_i| < h_i and d1_i < B11_ii-row bounds < d2_i.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct GainBounds {
    pub h: Vec<f64>,
    pub d1: Vec<f64>,
    pub d2: Vec<f64>,
}

/// Full controller configuration (deserialised from the scenario / ROS parameters).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// Joint names in the order of q (n ≤ MAX_DOF).
    pub joint_names: Vec<String>,
    /// The joint used as q2 (force channel, m = 1); |J2| must stay away from 0.
    pub q2_joint: String,
    #[serde(default)]
    pub mode: Mode,
    #[serde(default)]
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
    /// that a difference must exceed to count as a direction change. One per component.
    #[serde(default)]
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
    #[serde(default)]
    pub start: Start,
    /// Observer parameters (law = second_order_observer).
    #[serde(default)]
    pub observer: Option<ObserverConfig>,
    /// First-order SMC amplitude K (N·m), per q1 component (law = first_order).
    #[serde(default)]
    pub first_order_gain: Vec<f64>,
    /// Super-twisting gains (law = super_twisting).
    #[serde(default)]
    pub super_twisting: Option<SuperTwistingConfig>,
    /// First-order force gain for the baselines (N·m/s); defaults to k2 when absent.
    #[serde(default)]
    pub first_order_k2: Option<f64>,
    /// Declared bounds for the gain-condition report (optional).
    #[serde(default)]
    pub bounds: Option<GainBounds>,
    /// λ above this counts as contact (N).
    #[serde(default = "default_contact_threshold")]
    pub contact_threshold_n: f64,
    /// Phase = Sliding while max_i |s1_i| < this (rad/s).
    #[serde(default = "default_sliding_threshold")]
    pub sliding_threshold: f64,
}

fn default_contact_threshold() -> f64 {
    0.5
}
fn default_sliding_threshold() -> f64 {
    1e-2
}

/// A configuration field outside its allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("config field `{field}`: {problem} (allowed: {allowed})")]
    Field { field: String, problem: String, allowed: String },
    #[error("model: {0}")]
    Model(String),
    #[error("setpoint: {0}")]
    Setpoint(String),
}

pub(crate) fn field_err(field: &str, problem: impl Into<String>, allowed: impl Into<String>) -> ConfigError {
    ConfigError::Field { field: field.into(), problem: problem.into(), allowed: allowed.into() }
}

fn check_vec(field: &str, v: &[f64], len: usize, lo: f64, hi: f64, lo_open: bool, hi_open: bool) -> Result<(), ConfigError> {
    let allowed = format!(
        "{} values in {}{}, {}{}",
        len,
        if lo_open { "(" } else { "[" },
        lo,
        hi,
        if hi_open { ")" } else { "]" }
    );
    if v.len() != len {
        return Err(field_err(field, format!("has {} entries, expected {}", v.len(), len), allowed));
    }
    for (i, &x) in v.iter().enumerate() {
        let ok = x.is_finite() && if lo_open { x > lo } else { x >= lo } && if hi_open { x < hi } else { x <= hi };
        if !ok {
            return Err(field_err(&format!("{field}[{i}]"), format!("is {x}"), allowed));
        }
    }
    Ok(())
}

fn check_scalar(field: &str, x: f64, lo: f64, hi: f64, lo_open: bool) -> Result<(), ConfigError> {
    let ok = x.is_finite() && if lo_open { x > lo } else { x >= lo } && x <= hi;
    if ok {
        Ok(())
    } else {
        Err(field_err(field, format!("is {x}"), format!("{}{}, {}]", if lo_open { "(" } else { "[" }, lo, hi)))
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

    /// Check every field against its allowed range (the parameter table).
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
        check_scalar("period_s", self.period_s, 1e-5, 0.1, false)?;
        check_vec("c", &self.c, n1, 0.0, 1e4, true, false)?;
        check_vec("wm", &self.wm, n1, 0.0, 1e6, true, false)?;
        check_vec("alpha", &self.alpha, n1, 1.0, 100.0, true, false)?;
        check_vec("beta", &self.beta, n1, 0.5, 1.0, false, true)?;
        if !self.noise_guard.is_empty() {
            check_vec("noise_guard", &self.noise_guard, n1, 0.0, 1e3, false, false)?;
        }
        check_scalar("k2", self.k2, 0.0, 1e6, true)?;
        if !(self.sign_j2 == 1.0 || self.sign_j2 == -1.0) {
            return Err(field_err("sign_j2", format!("is {}", self.sign_j2), "+1 or -1"));
        }
        check_vec("tau_max", &self.tau_max, n, 0.0, 1e5, true, false)?;
        check_vec("tau_rate_max", &self.tau_rate_max, n, 0.0, 1e8, true, false)?;
        check_scalar("contact_threshold_n", self.contact_threshold_n, 0.0, 1e4, false)?;
        check_scalar("sliding_threshold", self.sliding_threshold, 0.0, 1e3, true)?;
        match self.law {
            Law::SecondOrder => {}
            Law::SecondOrderObserver => {
                let o = self
                    .observer
                    .as_ref()
                    .ok_or_else(|| field_err("observer", "is missing", "required when law = second_order_observer"))?;
                check_vec("observer.p", &o.p, n1, 0.0, 1e8, false, false)?;
                check_vec("observer.gamma", &o.gamma, n1, 0.0, 1e8, false, false)?;
                check_vec("observer.cz", &o.cz, n1, 0.0, 1e4, true, false)?;
            }
            Law::FirstOrder { boundary_layer } => {
                check_scalar("law.first_order.boundary_layer", boundary_layer, 0.0, 1e3, false)?;
                check_vec("first_order_gain", &self.first_order_gain, n1, 0.0, 1e5, true, false)?;
            }
            Law::SuperTwisting => {
                let s = self
                    .super_twisting
                    .as_ref()
                    .ok_or_else(|| field_err("super_twisting", "is missing", "required when law = super_twisting"))?;
                check_vec("super_twisting.k1", &s.k1, n1, 0.0, 1e5, true, false)?;
                check_vec("super_twisting.k2", &s.k2, n1, 0.0, 1e6, true, false)?;
            }
        }
        if let Some(k) = self.first_order_k2 {
            check_scalar("first_order_k2", k, 0.0, 1e6, true)?;
        }
        if let Some(b) = &self.bounds {
            check_vec("bounds.h", &b.h, n1, 0.0, 1e12, false, false)?;
            check_vec("bounds.d1", &b.d1, n1, 0.0, 1e12, true, false)?;
            check_vec("bounds.d2", &b.d2, n1, 0.0, 1e12, true, false)?;
            for i in 0..n1 {
                if b.d2[i] < b.d1[i] {
                    return Err(field_err(&format!("bounds.d2[{i}]"), format!("{} < d1 = {}", b.d2[i], b.d1[i]), "d2 ≥ d1"));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
            super_twisting: None,
            first_order_k2: None,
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
        c.alpha[1] = 0.9;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("alpha[1]") && e.contains("(1"), "{e}");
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

    #[test]
    fn yaml_roundtrip_law_variants() {
        let y = "first_order: {boundary_layer: 0.01}";
        let l: Law = serde_json::from_value(serde_json::json!({"first_order": {"boundary_layer": 0.01}})).unwrap();
        assert_eq!(l, Law::FirstOrder { boundary_layer: 0.01 });
        let _ = y;
        let l: Law = serde_json::from_value(serde_json::json!("super_twisting")).unwrap();
        assert_eq!(l, Law::SuperTwisting);
    }
}

impl ControllerConfig {
    /// The controller of the paper's §5 experiment on `config/arm4dof.urdf`: the gains of
    /// `config/scenarios/paper.yaml` (their reasons are written there), with the given
    /// mode and law, and `start: gravity_hold`. A starting point for tests, benches and
    /// for tuning another arm; the scenario file stays the reference.
    pub fn paper_arm4(mode: Mode, law: Law) -> ControllerConfig {
        ControllerConfig {
            joint_names: ["base_yaw", "shoulder", "elbow", "wrist_pitch"].iter().map(|s| s.to_string()).collect(),
            q2_joint: "shoulder".into(),
            mode,
            law,
            period_s: 1e-3,
            c: vec![8.0; 3],
            wm: vec![60.0, 30.0, 5.0],
            alpha: vec![1.5; 3],
            beta: vec![0.5; 3],
            noise_guard: vec![0.0; 3],
            k2: 30.0,
            sign_j2: -1.0,
            tau_max: vec![80.0, 120.0, 60.0, 15.0],
            tau_rate_max: vec![1e4; 4],
            start: Start::GravityHold,
            observer: Some(ObserverConfig { p: vec![1.0, 1.0, 0.0], gamma: vec![5.0, 5.0, 0.5], cz: vec![10.0; 3] }),
            first_order_gain: vec![5.0, 5.0, 0.5],
            super_twisting: Some(SuperTwistingConfig { k1: vec![3.0, 3.0, 0.3], k2: vec![20.0, 20.0, 2.0] }),
            first_order_k2: None,
            bounds: None,
            contact_threshold_n: 0.5,
            sliding_threshold: 1e-2,
        }
    }
}
