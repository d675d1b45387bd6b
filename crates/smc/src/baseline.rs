//! Baselines: first-order sliding mode (sign, and boundary layer) and super-twisting.
//!
//! Both act on a sliding variable `s` of relative degree one, `s' = h + d·u` with
//! `d > 0`; the stabilising minus sign is inside `u`. These are not in the paper's
//! algorithms; the paper uses first-order sliding mode for the force loop (§3, after
//! eq. 13: "standard multi-input first-order sliding-mode") and ALGORITHM.md §5 uses it as
//! the chattering baseline. Super-twisting (Levant 1993) is the usual continuous
//! second-order alternative:
//!
//! ```text
//!   first order:    u = −K · sign(s)            (φ = 0)
//!                   u = −K · sat(s / φ)          (boundary layer of width φ > 0)
//!   super-twisting: u = −k1·|s|^½·sign(s) + u_I,   u_I' = −k2 · sign(s)
//! ```

use crate::{check_param, sat, sign, SmcError, StepFlags};
use serde::{Deserialize, Serialize};

/// Gains of the first-order law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FirstOrderParams {
    /// K > 0: the amplitude.
    pub k: f64,
    /// φ ≥ 0: boundary-layer half width (0 = pure sign).
    #[serde(default)]
    pub phi: f64,
}

impl FirstOrderParams {
    /// Checks K > 0, φ ≥ 0, finite.
    pub fn validate(&self) -> Result<(), SmcError> {
        check_param("k", self.k, self.k > 0.0, "must be finite and > 0")?;
        check_param("phi", self.phi, self.phi >= 0.0, "must be finite and >= 0")
    }
}

/// First-order sliding mode, one channel. Stateless apart from its flags.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstOrder {
    params: FirstOrderParams,
    flags: StepFlags,
}

impl FirstOrder {
    /// A placeholder channel for unused slots of fixed-capacity arrays.
    pub(crate) const fn filler() -> Self {
        FirstOrder {
            params: FirstOrderParams { k: 1.0, phi: 0.0 },
            flags: StepFlags {
                non_finite_input: false,
                bad_period: false,
                new_extremum: false,
                integrator_held: false,
            },
        }
    }

    /// A validated channel.
    pub fn new(params: FirstOrderParams) -> Result<Self, SmcError> {
        params.validate()?;
        Ok(FirstOrder {
            params,
            flags: StepFlags::default(),
        })
    }

    /// `u = −K·sign(s)` or `−K·sat(s/φ)`. Non-finite `s` → `u = 0` and the flag.
    pub fn step(&mut self, s: f64) -> f64 {
        self.flags = StepFlags::default();
        if !s.is_finite() {
            self.flags.non_finite_input = true;
            return 0.0;
        }
        let p = &self.params;
        if p.phi > 0.0 {
            -p.k * sat(s / p.phi)
        } else {
            -p.k * sign(s)
        }
    }

    /// Flags of the last step.
    pub fn flags(&self) -> StepFlags {
        self.flags
    }

    /// The gains.
    pub fn params(&self) -> &FirstOrderParams {
        &self.params
    }
}

/// Gains of the super-twisting law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuperTwistingParams {
    /// k1 > 0: the gain of the `|s|^½` term.
    pub k1: f64,
    /// k2 > 0: the rate of the integral term.
    pub k2: f64,
    /// Optional bound on |u_I| (anti-windup); `None` = unbounded.
    #[serde(default)]
    pub integral_limit: Option<f64>,
}

impl SuperTwistingParams {
    /// k1, k2 with no integral limit.
    pub fn new(k1: f64, k2: f64) -> Self {
        SuperTwistingParams {
            k1,
            k2,
            integral_limit: None,
        }
    }

    /// Checks k1 > 0, k2 > 0, limit > 0, all finite.
    pub fn validate(&self) -> Result<(), SmcError> {
        check_param("k1", self.k1, self.k1 > 0.0, "must be finite and > 0")?;
        check_param("k2", self.k2, self.k2 > 0.0, "must be finite and > 0")?;
        if let Some(l) = self.integral_limit {
            check_param("integral_limit", l, l > 0.0, "must be finite and > 0")?;
        }
        Ok(())
    }
}

/// Super-twisting, one channel. `Copy`; allocation-free, never panics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuperTwisting {
    params: SuperTwistingParams,
    ui: f64,
    flags: StepFlags,
}

impl SuperTwisting {
    /// A validated channel with `u_I = 0`.
    pub fn new(params: SuperTwistingParams) -> Result<Self, SmcError> {
        params.validate()?;
        Ok(SuperTwisting {
            params,
            ui: 0.0,
            flags: StepFlags::default(),
        })
    }

    /// One sample: `u = −k1·|s|^½·sign(s) + u_I(t_k)`, then `u_I += −k2·sign(s)·dt`
    /// (forward Euler, exact for the held sign). Non-finite `s` → `u = u_I` (the
    /// continuous part held), no integration, flag set. Bad `dt` → no integration, flag.
    pub fn step(&mut self, s: f64, dt: f64) -> f64 {
        self.flags = StepFlags::default();
        if !s.is_finite() {
            self.flags.non_finite_input = true;
            return self.ui;
        }
        let p = &self.params;
        let u = -p.k1 * s.abs().sqrt() * sign(s) + self.ui;
        if dt.is_finite() && dt > 0.0 {
            let mut next = self.ui - p.k2 * sign(s) * dt;
            if let Some(l) = p.integral_limit {
                next = next.clamp(-l, l);
            }
            if next.is_finite() {
                self.ui = next;
            } else {
                self.flags.integrator_held = true;
            }
        } else {
            self.flags.bad_period = true;
        }
        if u.is_finite() {
            u
        } else {
            // |s| finite but k1·sqrt|s| overflowed: cannot happen for finite gains and
            // finite s below 1e300, but keep the promise of a finite output.
            self.flags.integrator_held = true;
            -sign(s) * f64::MAX
        }
    }

    /// The integral term u_I.
    pub fn integral(&self) -> f64 {
        self.ui
    }

    /// Sets the integral term (bumpless start from a known control). Non-finite → 0.
    pub fn set_integral(&mut self, ui: f64) {
        self.ui = if ui.is_finite() { ui } else { 0.0 };
    }

    /// Resets u_I to 0.
    pub fn reset(&mut self) {
        self.ui = 0.0;
        self.flags = StepFlags::default();
    }

    /// Flags of the last step.
    pub fn flags(&self) -> StepFlags {
        self.flags
    }

    /// The gains.
    pub fn params(&self) -> &SuperTwistingParams {
        &self.params
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_by_hand() {
        let mut f = FirstOrder::new(FirstOrderParams { k: 3.0, phi: 0.0 }).unwrap();
        assert_eq!(f.step(0.1), -3.0);
        assert_eq!(f.step(-1e-9), 3.0);
        assert_eq!(f.step(0.0), 0.0);
        let mut b = FirstOrder::new(FirstOrderParams { k: 3.0, phi: 0.5 }).unwrap();
        assert_eq!(b.step(0.25), -1.5);
        assert_eq!(b.step(-2.0), 3.0);
        assert_eq!(b.step(f64::NAN), 0.0);
        assert!(b.flags().non_finite_input);
        assert!(FirstOrder::new(FirstOrderParams { k: -1.0, phi: 0.0 }).is_err());
        assert!(FirstOrder::new(FirstOrderParams { k: 1.0, phi: -0.1 }).is_err());
    }

    #[test]
    fn super_twisting_by_hand() {
        let mut st = SuperTwisting::new(SuperTwistingParams::new(2.0, 10.0)).unwrap();
        // s = 4: u = −2·2 + 0 = −4; u_I = −10·0.01 = −0.1
        assert_eq!(st.step(4.0, 0.01), -4.0);
        assert!((st.integral() + 0.1).abs() < 1e-15);
        // s = −1: u = +2 − 0.1 = 1.9; u_I = −0.1 + 0.1 = 0
        assert!((st.step(-1.0, 0.01) - 1.9).abs() < 1e-15);
        assert!(st.integral().abs() < 1e-15);
        // NaN: u = u_I, no integration
        st.set_integral(0.7);
        assert_eq!(st.step(f64::NAN, 0.01), 0.7);
        assert_eq!(st.integral(), 0.7);
        // bad dt: output computed, no integration
        assert_eq!(st.step(1.0, f64::NAN), -2.0 + 0.7);
        assert!(st.flags().bad_period);
        assert_eq!(st.integral(), 0.7);
        // integral limit
        let mut l = SuperTwisting::new(SuperTwistingParams {
            k1: 1.0,
            k2: 100.0,
            integral_limit: Some(0.5),
        })
        .unwrap();
        for _ in 0..10 {
            l.step(1.0, 0.01);
        }
        assert_eq!(l.integral(), -0.5);
    }
}
