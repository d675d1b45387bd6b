//! The observer variant of the paper's §3 (eq. 11–13), one channel of a diagonal P.
//!
//! For `x'' = F + B11·v1` with B11 positive definite but not diagonally dominant, the
//! paper introduces the observer (eq. 11)
//!
//! ```text
//!   z'' = −P·v1 + w,        w = −Γ · sign(z' + c_z·z)        (first-order SMC on s_z)
//!   e = x − z:   e'' = [F − w] + [P + B11]·v1                 (eq. 12)
//! ```
//!
//! and applies Algorithm 1 to `e` (its matrix P + B11 is diagonally dominant when P is
//! large enough). P is **diagonal** here (`P = diag(p_i)`, a vector over channels; the paper
//! has `P = p·I`), so the observer decouples into channels and this type is channel i:
//! it owns `z_i, z_i'` and integrates them **exactly** over the period for the
//! piecewise-constant input `(−p_i·v1_i + w_i)` held over [t_k, t_k+1).
//!
//! Sign conventions: `v1` enters the plant with +B11 and the observer with −P, so that
//! the error e sees +(P + B11). The returned `v1 = −W·sign(e − β·eM)` (Algorithm 1 on e).
//! Bounds: the disturbance of eq. (12) is `F − w`, so the F̄ used to certify the gains must
//! include Γ (see [`crate::gains::check_observer`]). ALGORITHM.md §5: the paper's rule
//! `p ≥ max_i Σ_j≠i |B11ij|` failed under sampling; see
//! [`crate::gains::observer_p_dominant`] for the rule that worked.

use crate::suboptimal::{Suboptimal, SuboptimalParams};
use crate::{check_param, sign, SmcError, StepFlags};
use serde::{Deserialize, Serialize};

/// Parameters of one observer channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverParams {
    /// Algorithm 1 gains applied to e = x − z.
    pub alg: SuboptimalParams,
    /// p_i ≥ 0: this channel's diagonal entry of P (0 when B11 is already dominant).
    pub p: f64,
    /// Γ_i > 0: amplitude of the observer's first-order sliding mode.
    pub gamma: f64,
    /// c_z,i > 0: slope of the observer sliding surface `s_z = z' + c_z·z`.
    pub cz: f64,
}

impl ObserverParams {
    /// Checks the Algorithm 1 gains, p ≥ 0, Γ > 0, c_z > 0, all finite.
    pub fn validate(&self) -> Result<(), SmcError> {
        self.alg.validate()?;
        check_param("p", self.p, self.p >= 0.0, "must be finite and >= 0")?;
        check_param("gamma", self.gamma, self.gamma > 0.0, "must be finite and > 0")?;
        check_param("cz", self.cz, self.cz > 0.0, "must be finite and > 0")
    }
}

/// One observer channel: Algorithm 1 on `e = x − z`, with the observer state integrated
/// inside. `Copy`; allocation-free; never panics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observer {
    params: ObserverParams,
    alg: Suboptimal,
    z: f64,
    zd: f64,
    last_w: f64,
    flags: StepFlags,
}

impl Observer {
    /// A validated channel with z = z' = 0.
    pub fn new(params: ObserverParams) -> Result<Self, SmcError> {
        params.validate()?;
        Ok(Observer {
            params,
            alg: Suboptimal::new(params.alg)?,
            z: 0.0,
            zd: 0.0,
            last_w: 0.0,
            flags: StepFlags::default(),
        })
    }

    /// One sample: measured `x` at t_k → `v1` to hold over [t_k, t_k+1).
    ///
    /// Order: `e = x − z(t_k)`; `v1 = Algorithm1(e)`; `w = −Γ·sign(z' + c_z z)`; then z, z'
    /// advance exactly over `dt` with `z'' = −p·v1 + w` held constant.
    /// Non-finite `x` → `v1 = 0`, observer not advanced, flag set. Bad `dt` → `v1` computed
    /// but the observer not advanced, flag set.
    pub fn step(&mut self, x: f64, dt: f64) -> f64 {
        self.flags = StepFlags::default();
        if !x.is_finite() {
            self.flags.non_finite_input = true;
            return 0.0;
        }
        let e = x - self.z;
        let v = self.alg.step(e);
        self.flags.new_extremum = self.alg.flags().new_extremum;
        if !self.alg.flags().ok() {
            // e non-finite although x and z are finite: only if x − z overflowed
            self.flags.non_finite_input = true;
            return 0.0;
        }
        let p = &self.params;
        let w = -p.gamma * sign(self.zd + p.cz * self.z);
        self.last_w = w;
        if dt.is_finite() && dt > 0.0 {
            let a = -p.p * v + w;
            let z = self.z + self.zd * dt + 0.5 * a * dt * dt;
            let zd = self.zd + a * dt;
            if z.is_finite() && zd.is_finite() {
                self.z = z;
                self.zd = zd;
            } else {
                self.flags.integrator_held = true;
            }
        } else {
            self.flags.bad_period = true;
        }
        v
    }

    /// Observer position z.
    pub fn z(&self) -> f64 {
        self.z
    }

    /// Observer velocity z'.
    pub fn zd(&self) -> f64 {
        self.zd
    }

    /// The last observer switching input w.
    pub fn last_w(&self) -> f64 {
        self.last_w
    }

    /// The inner Algorithm 1 channel (its z1M is eM of e).
    pub fn inner(&self) -> &Suboptimal {
        &self.alg
    }

    /// Sets the observer state (e.g. z = x(0) so that e(0) = 0). Non-finite → 0.
    pub fn set_state(&mut self, z: f64, zd: f64) {
        self.z = if z.is_finite() { z } else { 0.0 };
        self.zd = if zd.is_finite() { zd } else { 0.0 };
    }

    /// Resets z = z' = 0 and Algorithm 1.
    pub fn reset(&mut self) {
        self.alg.reset();
        self.z = 0.0;
        self.zd = 0.0;
        self.last_w = 0.0;
        self.flags = StepFlags::default();
    }

    /// Flags of the last step.
    pub fn flags(&self) -> StepFlags {
        self.flags
    }

    /// The parameters.
    pub fn params(&self) -> &ObserverParams {
        &self.params
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> ObserverParams {
        ObserverParams {
            alg: SuboptimalParams::new(2.0, 2.0, 0.5),
            p: 3.0,
            gamma: 1.5,
            cz: 4.0,
        }
    }

    #[test]
    fn first_step_by_hand() {
        // x = 1, z = z' = 0: e = 1 → v1 = −WM = −2; s_z = 0 → w = 0;
        // z'' = −p·v1 + w = 6; over dt = 0.1: z = ½·6·0.01 = 0.03, z' = 0.6.
        let mut o = Observer::new(params()).unwrap();
        assert_eq!(o.step(1.0, 0.1), -2.0);
        assert!((o.z() - 0.03).abs() < 1e-15);
        assert!((o.zd() - 0.6).abs() < 1e-15);
        // next: e = 0.97 > eM/2 → v1 = −2; s_z = 0.6 + 0.12 > 0 → w = −1.5;
        // z'' = 6 − 1.5 = 4.5: z = 0.03 + 0.06 + 0.0225, z' = 0.6 + 0.45
        assert_eq!(o.step(1.0, 0.1), -2.0);
        assert_eq!(o.last_w(), -1.5);
        assert!((o.z() - 0.1125).abs() < 1e-15);
        assert!((o.zd() - 1.05).abs() < 1e-15);
    }

    #[test]
    fn integration_is_exact_for_held_input() {
        // Oracle: with v1 and w held, z(t) is a parabola; stepping with dt or with ten
        // steps of dt/10 under the same held accel gives the same z.
        let mut a = Observer::new(params()).unwrap();
        a.set_state(0.2, -0.1);
        let z0 = a.z();
        let zd0 = a.zd();
        let v = a.step(5.0, 0.01);
        let acc = -3.0 * v + a.last_w();
        let z_exact = z0 + zd0 * 0.01 + 0.5 * acc * 1e-4;
        assert!((a.z() - z_exact).abs() < 1e-15);
    }

    #[test]
    fn non_finite_and_bad_period() {
        let mut o = Observer::new(params()).unwrap();
        assert_eq!(o.step(f64::NAN, 0.01), 0.0);
        assert!(o.flags().non_finite_input);
        assert_eq!((o.z(), o.zd()), (0.0, 0.0));
        let v = o.step(1.0, -1.0);
        assert_eq!(v, -2.0);
        assert!(o.flags().bad_period);
        assert_eq!((o.z(), o.zd()), (0.0, 0.0));
        // huge dt: integrator held, never non-finite
        let _ = o.step(1.0, 1e200);
        assert!(o.z().is_finite() && o.zd().is_finite());
        let mut bad = params();
        bad.p = -1.0;
        assert!(Observer::new(bad).is_err());
    }
}
