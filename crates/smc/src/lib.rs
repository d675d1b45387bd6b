//! Sliding-mode control laws, per sample, with no knowledge of robots, ROS or clocks.
//!
//! Reference: G. Bartolini, A. Ferrara, E. Punta, "Multi-Input Second-Order Sliding-Mode
//! Hybrid Control of Constrained Manipulators", Dynamics and Control 10, 277–296, 2000
//! (cited below as "the paper"; equation numbers as restated in `shared/ALGORITHM.md`).
//!
//! What is here:
//!
//! * [`SingularPointDetector`] — extrema of a sampled signal (the "singular points" z2 = 0
//!   of Algorithm 1, paper §2), with an optional hysteresis guard against noise.
//! * [`Suboptimal`] — Algorithm 1 of the paper (§2, eq. 3–4), one channel, with the
//!   asymmetric amplitude α and the anticipation β.
//! * [`Observer`] — the observer variant of §3 (eq. 11–13) with a diagonal P, one channel.
//! * [`FirstOrder`] (sign / boundary layer) and [`SuperTwisting`] — baselines.
//! * [`Channel`] / [`MultiLaw`] — enum dispatch over those laws, up to [`MAX_CHANNELS`]
//!   channels, selected at configuration time from a serialisable [`LawConfig`]
//!   (Proposition 1, eq. 5–10, is `MultiLaw` of `SecondOrder` channels with per-component
//!   gains).
//! * [`gains`] — configuration-time checks of the sufficient conditions eq. (4) and
//!   eq. (10), with structured, printable reports, and the observer's P helpers.
//!
//! # Conventions
//!
//! * Every law takes the sliding variable `s` (for Algorithm 1 the measured output
//!   `z1`, i.e. the quantity to be steered to zero) and returns the control to apply,
//!   with the **stabilising sign already included**: the plant is assumed to be
//!   `z1'' = h + d·w` (Algorithm 1) or `s' = h + d·u` (first-order, super-twisting) with
//!   `d > 0`; a plant with negative gain needs its sign flipped by the caller.
//! * [`sign`]`(0) = 0`, `sign(NaN) = 0`.
//! * Steps are allocation-free and never panic. A non-finite input produces a defined,
//!   finite output (documented per law) and sets [`StepFlags::non_finite_input`]; the
//!   internal integrators never become non-finite.
//! * `dt` is the sampling period T in seconds, given at every step (the laws hold no clock).
//!   A non-finite or non-positive `dt` skips integration and sets [`StepFlags::bad_period`].

//!
//! # Example
//!
//! ```
//! use smc::gains::{check_algorithm1, Alg1Bounds};
//! use smc::{LawConfig, MultiLaw, SuboptimalParams};
//!
//! // Algorithm 1 with WM = 5, α = 2, β = 1/2, checked against |h| < 1, 0.5 < d < 2:
//! // 3αd1 − d2 = 1, so WM must exceed max(H/d1, 4H/1) = 4.
//! let p = SuboptimalParams::new(5.0, 2.0, 0.5);
//! let report = check_algorithm1(&p, &Alg1Bounds { h: 1.0, d1: 0.5, d2: 2.0 });
//! assert!(report.certified());
//! println!("{report}");
//!
//! // three channels, selected at configuration time, stepped per sample
//! let mut law = MultiLaw::new(&[LawConfig::SecondOrder(p); 3]).unwrap();
//! let mut v = [0.0; 3];
//! let flags = law.step(&[0.1, -0.2, f64::NAN], 1e-3, &mut v);
//! assert_eq!(v, [-5.0, 5.0, 0.0]);
//! assert_eq!(flags.non_finite_mask, 0b100);
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod baseline;
pub mod detector;
pub mod gains;
pub mod law;
pub mod observer;
pub mod suboptimal;

pub use baseline::{FirstOrder, FirstOrderParams, SuperTwisting, SuperTwistingParams};
pub use detector::{DetectorConfig, Extremum, SingularPointDetector};
pub use law::{Channel, LawConfig, LawKind, MultiLaw, MultiStepReport, SlidingLaw};
pub use observer::{Observer, ObserverParams};
pub use suboptimal::{Suboptimal, SuboptimalParams};

/// Largest number of channels of a [`MultiLaw`] (fixed capacity, no allocation).
pub const MAX_CHANNELS: usize = 8;

/// `sign(x)`: +1 for x > 0, −1 for x < 0, 0 for x = 0 **and for NaN**.
#[inline]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Saturation `sat(x) = clamp(x, −1, 1)`; `sat(NaN) = 0`.
#[inline]
pub fn sat(x: f64) -> f64 {
    if x > 1.0 {
        1.0
    } else if x < -1.0 {
        -1.0
    } else if x.is_nan() {
        0.0
    } else {
        x
    }
}

/// Per-step flags of one channel.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepFlags {
    /// The input sample was NaN or ±∞; the output is the law's documented fallback and the
    /// state was left unchanged.
    pub non_finite_input: bool,
    /// `dt` was non-finite or ≤ 0: no integration was done this step.
    pub bad_period: bool,
    /// A new singular point (extremum) was detected this step (Algorithm 1, observer).
    pub new_extremum: bool,
    /// An internal integrator would have overflowed and was held at its previous value.
    pub integrator_held: bool,
}

impl StepFlags {
    /// True when nothing abnormal happened (a new extremum is normal).
    pub fn ok(&self) -> bool {
        !(self.non_finite_input || self.bad_period || self.integrator_held)
    }
}

/// Configuration errors (constructors validate; steps never fail).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SmcError {
    /// A parameter is out of its admissible range.
    #[error("invalid parameter {name} = {value}: {why}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// What is required.
        why: &'static str,
    },
    /// More channels than [`MAX_CHANNELS`], or zero.
    #[error("channel count {0} not in 1..={MAX_CHANNELS}")]
    ChannelCount(usize),
    /// Slices given for the channels have different lengths.
    #[error("length mismatch: {what} has {got} entries, expected {expected}")]
    LengthMismatch {
        /// Which argument.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
    },
}

pub(crate) fn check_param(
    name: &'static str,
    value: f64,
    ok: bool,
    why: &'static str,
) -> Result<(), SmcError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(SmcError::InvalidParameter { name, value, why })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sign_and_sat() {
        assert_eq!(sign(2.0), 1.0);
        assert_eq!(sign(-1e-300), -1.0);
        assert_eq!(sign(0.0), 0.0);
        assert_eq!(sign(-0.0), 0.0);
        assert_eq!(sign(f64::NAN), 0.0);
        assert_eq!(sign(f64::INFINITY), 1.0);
        assert_eq!(sat(0.5), 0.5);
        assert_eq!(sat(-7.0), -1.0);
        assert_eq!(sat(f64::NAN), 0.0);
        assert_eq!(sat(f64::NEG_INFINITY), -1.0);
    }
}
