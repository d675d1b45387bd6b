//! Algorithm 1 of the paper: the suboptimal second-order sliding mode (§2, eq. 3–4).
//!
//! Plant (paper §2): `z1' = z2`, `z2' = h(z) + d(z)·w`, `|h| < H`, `0 < d1 < d < d2`; only
//! z1 is measured. With `z1M` the value of z1 at the last singular point (z2 = 0; at t = 0,
//! `z1M = z1(0)`), and the anticipation β (variant (c) of the paper's Figure 2; β = 1/2 is
//! eq. 3–4 as printed):
//!
//! ```text
//!   if z1M · (z1 − β·z1M) > 0 then W = WM else W = α·WM
//!   w = −W · sign(z1 − β·z1M)
//! ```
//!
//! Sign convention: `w` enters the plant with a **positive** gain d; the minus sign that
//! makes the loop stabilising is inside `w`. Sufficient conditions (eq. 4, β = 1/2):
//! α > 1, 3αd1 − d2 > 0, WM > max(H/d1, 4H/(3αd1 − d2)); see [`crate::gains`].
//!
//! Under sampling the singular points are detected from samples by a
//! [`SingularPointDetector`] (ALGORITHM.md §5): when the difference of z1 changes sign,
//! `z1M = z1[k−1]`.

use crate::detector::{DetectorConfig, SingularPointDetector};
use crate::{check_param, sign, SmcError, StepFlags};
use serde::{Deserialize, Serialize};

/// Gains of Algorithm 1 for one channel (paper eq. 4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuboptimalParams {
    /// WM > 0: the control amplitude while moving toward `β·z1M`.
    pub wm: f64,
    /// α ≥ 1 (eq. 4 asks α > 1): the amplitude factor after the commutation, `W = α·WM`.
    pub alpha: f64,
    /// β ∈ [1/2, 1): commutation at `β·z1M` (β = 1/2 is the original eq. 3).
    #[serde(default = "default_beta")]
    pub beta: f64,
    /// Singular-point detector (guard against noise-made extrema; default exact).
    #[serde(default)]
    pub detector: DetectorConfig,
}

fn default_beta() -> f64 {
    0.5
}

impl SuboptimalParams {
    /// WM, α, β with the exact detector.
    pub fn new(wm: f64, alpha: f64, beta: f64) -> Self {
        SuboptimalParams {
            wm,
            alpha,
            beta,
            detector: DetectorConfig::EXACT,
        }
    }

    /// The same gains with a detector guard (hysteresis) of `min_excursion`.
    pub fn with_guard(mut self, min_excursion: f64) -> Self {
        self.detector = DetectorConfig::with_guard(min_excursion);
        self
    }

    /// Admissible ranges: WM > 0, α ≥ 1, β ∈ [1/2, 1), guard ≥ 0, all finite. (Whether the
    /// gains are *sufficient* for given bounds is [`crate::gains::check_algorithm1`].)
    pub fn validate(&self) -> Result<(), SmcError> {
        check_param("wm", self.wm, self.wm > 0.0, "must be finite and > 0")?;
        check_param("alpha", self.alpha, self.alpha >= 1.0, "must be finite and >= 1")?;
        check_param(
            "beta",
            self.beta,
            self.beta >= 0.5 && self.beta < 1.0,
            "must be in [1/2, 1)",
        )?;
        self.detector.validate()
    }

    /// The largest |w| this law can output: α·WM.
    pub fn max_output(&self) -> f64 {
        self.alpha * self.wm
    }
}

/// Algorithm 1, one channel. `Copy`; `step` allocates nothing and never panics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Suboptimal {
    params: SuboptimalParams,
    det: SingularPointDetector,
    z1m: f64,
    started: bool,
    last_w: f64,
    flags: StepFlags,
}

impl Suboptimal {
    /// A channel with validated gains.
    pub fn new(params: SuboptimalParams) -> Result<Self, SmcError> {
        params.validate()?;
        Ok(Suboptimal {
            params,
            det: SingularPointDetector::new(params.detector)?,
            z1m: 0.0,
            started: false,
            last_w: 0.0,
            flags: StepFlags::default(),
        })
    }

    /// One sample: measured `z1` at t_k → `w` to hold over [t_k, t_k+1).
    ///
    /// The first finite sample sets `z1M = z1(0)` (paper: "when t = 0, set z1M = z1(0)").
    /// Then each sample first updates the singular point (`z1M = z1[k−1]` when the
    /// difference changes sign), then applies eq. (4) with β.
    /// A non-finite `z1` returns `w = 0` (hold the integrated control), sets
    /// [`StepFlags::non_finite_input`], and leaves the state unchanged.
    pub fn step(&mut self, z1: f64) -> f64 {
        self.flags = StepFlags::default();
        if !z1.is_finite() {
            self.flags.non_finite_input = true;
            self.last_w = 0.0;
            return 0.0;
        }
        if !self.started {
            self.started = true;
            self.z1m = z1;
            self.det.reset();
            self.det.update(z1);
        } else if let Some(m) = self.det.update(z1) {
            self.z1m = m.value;
            self.flags.new_extremum = true;
        }
        let p = &self.params;
        let sw = z1 - p.beta * self.z1m;
        let amp = if self.z1m * sw > 0.0 { p.wm } else { p.alpha * p.wm };
        let w = -amp * sign(sw);
        self.last_w = w;
        w
    }

    /// Forgets the singular point and the detector; the next sample is a new t = 0.
    pub fn reset(&mut self) {
        self.det.reset();
        self.started = false;
        self.z1m = 0.0;
        self.last_w = 0.0;
        self.flags = StepFlags::default();
    }

    /// `z1M`, the value at the last singular point (0 before the first sample).
    pub fn z1m(&self) -> f64 {
        self.z1m
    }

    /// Number of singular points detected since the last reset (t = 0 not counted).
    pub fn extrema_count(&self) -> u64 {
        self.det.count()
    }

    /// The last output.
    pub fn last_output(&self) -> f64 {
        self.last_w
    }

    /// Flags of the last step.
    pub fn flags(&self) -> StepFlags {
        self.flags
    }

    /// The gains.
    pub fn params(&self) -> &SuboptimalParams {
        &self.params
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switching_logic_by_hand() {
        // WM = 2, α = 3, β = 1/2. First sample z1 = 1: z1M = 1, z1 − z1M/2 = 0.5 > 0,
        // z1M·0.5 > 0 → W = WM, w = −2.
        let mut a = Suboptimal::new(SuboptimalParams::new(2.0, 3.0, 0.5)).unwrap();
        assert_eq!(a.step(1.0), -2.0);
        assert_eq!(a.z1m(), 1.0);
        // z1 = 0.6: still above 0.5 → −2
        assert_eq!(a.step(0.6), -2.0);
        // z1 = 0.4: below z1M/2 → z1M·(−0.1) < 0 → W = αWM = 6, w = +6
        assert_eq!(a.step(0.4), 6.0);
        // z1 = −0.2 (overshoot), still decreasing → +6
        assert_eq!(a.step(-0.2), 6.0);
        // z1 = −0.1: difference changed sign → z1M = −0.2 (sample k−1);
        // z1 − z1M/2 = −0.1 + 0.1 = 0 → sign 0 → w = 0
        assert_eq!(a.step(-0.1), 0.0);
        assert_eq!(a.z1m(), -0.2);
        assert!(a.flags().new_extremum);
        // z1 = 0.05: z1 − (−0.1) = 0.15 > 0, z1M·0.15 < 0 → αWM, w = −6
        assert_eq!(a.step(0.05), -6.0);
        // β = 0.8 anticipates: z1M = 1, switch below 0.8
        let mut b = Suboptimal::new(SuboptimalParams::new(2.0, 3.0, 0.8)).unwrap();
        assert_eq!(b.step(1.0), -2.0);
        assert_eq!(b.step(0.79), 6.0);
    }

    #[test]
    fn negative_side_is_symmetric() {
        let mut a = Suboptimal::new(SuboptimalParams::new(2.0, 3.0, 0.5)).unwrap();
        let mut b = Suboptimal::new(SuboptimalParams::new(2.0, 3.0, 0.5)).unwrap();
        for z in [1.0, 0.7, 0.45, 0.1, -0.05, -0.02, 0.3, 0.2] {
            assert_eq!(a.step(z), -b.step(-z));
        }
    }

    #[test]
    fn nan_input_gives_zero_and_keeps_state() {
        let mut a = Suboptimal::new(SuboptimalParams::new(1.0, 2.0, 0.5)).unwrap();
        a.step(1.0);
        a.step(0.9);
        let before = a;
        assert_eq!(a.step(f64::NAN), 0.0);
        assert!(a.flags().non_finite_input);
        assert_eq!(a.z1m(), before.z1m());
        assert_eq!(a.step(0.8), before.clone().step(0.8));
        // starting from NaN: no t = 0 yet
        let mut c = Suboptimal::new(SuboptimalParams::new(1.0, 2.0, 0.5)).unwrap();
        assert_eq!(c.step(f64::INFINITY), 0.0);
        assert_eq!(c.step(-1.0), 1.0);
        assert_eq!(c.z1m(), -1.0);
    }

    #[test]
    fn invalid_gains_are_rejected() {
        for p in [
            SuboptimalParams::new(0.0, 2.0, 0.5),
            SuboptimalParams::new(1.0, 0.5, 0.5),
            SuboptimalParams::new(1.0, 2.0, 0.4),
            SuboptimalParams::new(1.0, 2.0, 1.0),
            SuboptimalParams::new(f64::NAN, 2.0, 0.5),
            SuboptimalParams::new(1.0, f64::INFINITY, 0.5),
            SuboptimalParams::new(1.0, 2.0, 0.5).with_guard(-1.0),
        ] {
            assert!(Suboptimal::new(p).is_err(), "{p:?}");
        }
    }

    /// Continuous-time-like check with a very fine sample (10 µs): on the unperturbed double
    /// integrator z1'' = w (h = 0, d = 1) from rest at z1 = 1, phase 1 accelerates at WM = 1
    /// over 1/2, reaching speed v = 1 at the commutation z1 = 1/2; phase 2 decelerates at
    /// αWM = 2, stopping v²/(2αWM) = 1/4 further: z1M' = 1/2 − 1/4 = 1/4 (same side).
    #[test]
    fn first_contraction_matches_hand_computation() {
        let (wm, alpha) = (1.0, 2.0);
        let mut a = Suboptimal::new(SuboptimalParams::new(wm, alpha, 0.5)).unwrap();
        let dt = 1e-5;
        let (mut z1, mut z2) = (1.0_f64, 0.0_f64);
        let mut first = None;
        for _ in 0..400_000 {
            let w = a.step(z1);
            z1 += z2 * dt + 0.5 * w * dt * dt;
            z2 += w * dt;
            if a.flags().new_extremum {
                first = Some(a.z1m());
                break;
            }
        }
        let m = first.expect("no extremum");
        assert!((m - 0.25).abs() < 1e-3, "z1M' = {m}");
    }
}
