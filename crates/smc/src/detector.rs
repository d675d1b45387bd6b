//! Singular-point (extremum) detection from samples.
//!
//! Algorithm 1 (paper §2, step 1) needs the value `z1M` of z1 at the last instant where
//! z2 = z1' = 0, i.e. at the last extremum of z1. Only samples of z1 are available, so the
//! extremum is detected from the samples (ALGORITHM.md §1 and §5 "Singular points from
//! samples"): when the difference `e[k] − e[k−1]` changes sign, the extremum was sample
//! `k−1`, and `eM = e[k−1]`. The direction is the sign of the last **non-zero**
//! difference, so a flat step (equal samples) does not erase it.
//!
//! Noise makes spurious extrema. The optional guard `min_excursion` (≥ 0) is a hysteresis:
//! while rising, the detector tracks the running maximum and confirms it as an extremum
//! only once the signal has come down from it by **more than** `min_excursion` (and
//! symmetrically while falling). With `min_excursion = 0` (the default) this is exactly the
//! sign-change rule above. Noise whose peak-to-peak amplitude is at most `min_excursion`
//! cannot produce an extremum; the price is a detection delay (the extremum is confirmed
//! later, but its value and position are still those of the extreme sample).

use crate::{check_param, SmcError};
use serde::{Deserialize, Serialize};

/// Configuration of a [`SingularPointDetector`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct DetectorConfig {
    /// Hysteresis: an extremum is confirmed only when the signal has retreated from it by
    /// more than this (same units as the signal). 0 = exact sign-change rule.
    #[serde(default)]
    pub min_excursion: f64,
}

impl DetectorConfig {
    /// The exact rule (no guard).
    pub const EXACT: DetectorConfig = DetectorConfig { min_excursion: 0.0 };

    /// A guard of `min_excursion`.
    pub fn with_guard(min_excursion: f64) -> Self {
        DetectorConfig { min_excursion }
    }

    /// Checks `min_excursion` is finite and ≥ 0.
    pub fn validate(&self) -> Result<(), SmcError> {
        check_param(
            "detector.min_excursion",
            self.min_excursion,
            self.min_excursion >= 0.0,
            "must be finite and >= 0",
        )
    }
}

/// A detected extremum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremum {
    /// The signal value at the extremum (the extreme sample).
    pub value: f64,
    /// How many samples before the current one the extreme sample was: with the exact rule
    /// and no plateau this is 1 (sample k−1); with a guard it is larger by the detection
    /// delay (the samples needed to retreat by more than the guard).
    pub samples_ago: u32,
    /// +1 for a maximum, −1 for a minimum.
    pub kind: i8,
}

/// Extremum detector over a sampled signal. `Copy`, allocation-free, never panics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularPointDetector {
    guard: f64,
    started: bool,
    /// +1 rising, −1 falling, 0 unknown (no non-zero difference beyond the guard yet).
    dir: i8,
    /// Running extreme in the current direction (or the reference sample while dir = 0).
    ext: f64,
    /// Age of `ext` in samples (0 = the current sample).
    ext_age: u32,
    count: u64,
}

impl SingularPointDetector {
    /// A detector with the given configuration.
    pub fn new(cfg: DetectorConfig) -> Result<Self, SmcError> {
        cfg.validate()?;
        Ok(Self::with_guard_unchecked(cfg.min_excursion))
    }

    /// The exact detector (no guard).
    pub fn exact() -> Self {
        Self::with_guard_unchecked(0.0)
    }

    fn with_guard_unchecked(guard: f64) -> Self {
        SingularPointDetector {
            guard,
            started: false,
            dir: 0,
            ext: 0.0,
            ext_age: 0,
            count: 0,
        }
    }

    /// Forgets everything; the next finite sample is the new reference.
    pub fn reset(&mut self) {
        *self = Self::with_guard_unchecked(self.guard);
    }

    /// Feeds sample `e[k]`. Returns the extremum confirmed by this sample, if any.
    /// A non-finite sample is ignored (no state change, `None`).
    pub fn update(&mut self, e: f64) -> Option<Extremum> {
        if !e.is_finite() {
            return None;
        }
        if !self.started {
            self.started = true;
            self.ext = e;
            self.ext_age = 0;
            self.dir = 0;
            return None;
        }
        self.ext_age = self.ext_age.saturating_add(1);
        let g = self.guard;
        match self.dir {
            0 => {
                if e > self.ext + g {
                    self.dir = 1;
                    self.ext = e;
                    self.ext_age = 0;
                } else if e < self.ext - g {
                    self.dir = -1;
                    self.ext = e;
                    self.ext_age = 0;
                }
                None
            }
            1 => {
                if e >= self.ext {
                    self.ext = e;
                    self.ext_age = 0;
                    None
                } else if e < self.ext - g {
                    let x = Extremum {
                        value: self.ext,
                        samples_ago: self.ext_age,
                        kind: 1,
                    };
                    self.dir = -1;
                    self.ext = e;
                    self.ext_age = 0;
                    self.count += 1;
                    Some(x)
                } else {
                    None
                }
            }
            _ => {
                if e <= self.ext {
                    self.ext = e;
                    self.ext_age = 0;
                    None
                } else if e > self.ext + g {
                    let x = Extremum {
                        value: self.ext,
                        samples_ago: self.ext_age,
                        kind: -1,
                    };
                    self.dir = 1;
                    self.ext = e;
                    self.ext_age = 0;
                    self.count += 1;
                    Some(x)
                } else {
                    None
                }
            }
        }
    }

    /// Current direction: +1 rising, −1 falling, 0 not yet known.
    pub fn direction(&self) -> i8 {
        self.dir
    }

    /// Number of extrema detected since the last reset.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The guard (hysteresis) in use.
    pub fn guard(&self) -> f64 {
        self.guard
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Indices (k−samples_ago) and values of all extrema of a sequence.
    fn extrema(det: &mut SingularPointDetector, xs: &[f64]) -> Vec<(usize, f64, i8)> {
        let mut out = Vec::new();
        for (k, &x) in xs.iter().enumerate() {
            if let Some(m) = det.update(x) {
                out.push((k - m.samples_ago as usize, m.value, m.kind));
            }
        }
        out
    }

    /// Oracle: brute-force strict local extrema of a sequence without plateaus.
    fn brute_extrema(xs: &[f64]) -> Vec<(usize, f64, i8)> {
        let mut out = Vec::new();
        for k in 1..xs.len() - 1 {
            if xs[k] > xs[k - 1] && xs[k] > xs[k + 1] {
                out.push((k, xs[k], 1));
            } else if xs[k] < xs[k - 1] && xs[k] < xs[k + 1] {
                out.push((k, xs[k], -1));
            }
        }
        out
    }

    #[test]
    fn sampled_sinusoid_extrema_at_the_right_sample() {
        // x[k] = sin(2π f kT + φ): the maxima are at the sample nearest to
        // t = (1/4 + n)/f − φ/(2πf); check against the brute-force oracle and the
        // analytic location (within half a sample).
        let (f, t, phi) = (3.0_f64, 1e-3_f64, 0.3_f64);
        let xs: Vec<f64> = (0..2000)
            .map(|k| (2.0 * std::f64::consts::PI * f * k as f64 * t + phi).sin())
            .collect();
        let mut det = SingularPointDetector::exact();
        let got = extrema(&mut det, &xs);
        assert_eq!(got, brute_extrema(&xs));
        assert_eq!(got.len(), 12); // 2 s at 3 Hz: 6 maxima, 6 minima
        for &(k, v, kind) in &got {
            // analytic extremum time: 2πf t + φ = π/2 + nπ
            let tk = k as f64 * t;
            let phase = 2.0 * std::f64::consts::PI * f * tk + phi - std::f64::consts::FRAC_PI_2;
            let n = (phase / std::f64::consts::PI).round();
            let t_true = (std::f64::consts::FRAC_PI_2 + n * std::f64::consts::PI - phi)
                / (2.0 * std::f64::consts::PI * f);
            assert!((tk - t_true).abs() <= 0.5 * t + 1e-12, "k={k}");
            assert_eq!(kind as f64, v.signum());
            assert!(v.abs() > 0.9999);
        }
    }

    #[test]
    fn exact_rule_reports_sample_k_minus_1() {
        let mut det = SingularPointDetector::exact();
        assert_eq!(det.update(0.0), None);
        assert_eq!(det.update(1.0), None);
        assert_eq!(det.update(2.0), None);
        let m = det.update(1.5).unwrap();
        assert_eq!(m, Extremum { value: 2.0, samples_ago: 1, kind: 1 });
        let m = det.update(1.7).unwrap();
        assert_eq!(m, Extremum { value: 1.5, samples_ago: 1, kind: -1 });
    }

    #[test]
    fn flat_steps_keep_the_direction() {
        let mut det = SingularPointDetector::exact();
        // rising, flat, rising again: no extremum on the plateau
        let xs = [0.0, 1.0, 1.0, 1.0, 2.0, 2.0, 1.0, 1.0, 0.5, 0.5, 0.7];
        let got = extrema(&mut det, &xs);
        // maximum 2.0 (last sample of its plateau, k = 5), minimum 0.5 (k = 9)
        assert_eq!(got, vec![(5, 2.0, 1), (9, 0.5, -1)]);
        // a constant signal has no direction and no extremum
        let mut det = SingularPointDetector::exact();
        assert!(extrema(&mut det, &[3.0; 50]).is_empty());
        assert_eq!(det.direction(), 0);
    }

    /// Deterministic uniform noise in [−a, a] (LCG) — no dependency.
    fn noise(seed: &mut u64, a: f64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let u = ((*seed >> 11) as f64) / ((1u64 << 53) as f64);
        a * (2.0 * u - 1.0)
    }

    #[test]
    fn noisy_signal_guard_removes_spurious_extrema() {
        let (f, t, a) = (2.0_f64, 1e-3_f64, 1e-3_f64);
        let mut seed = 7;
        let n = 3000; // 3 s: 6 maxima, 6 minima
        let clean: Vec<f64> = (0..n)
            .map(|k| (2.0 * std::f64::consts::PI * f * k as f64 * t).cos())
            .collect();
        let noisy: Vec<f64> = clean.iter().map(|x| x + noise(&mut seed, a)).collect();

        // Without the guard: noise fakes many extrema.
        let mut exact = SingularPointDetector::exact();
        let spurious = extrema(&mut exact, &noisy);
        assert!(spurious.len() > 50, "only {} extrema", spurious.len());

        // With a guard above the peak-to-peak noise (2a): exactly the true extrema.
        let mut guarded = SingularPointDetector::new(DetectorConfig::with_guard(4.0 * a)).unwrap();
        let got = extrema(&mut guarded, &noisy);
        // cos starts at its maximum: the detector starts with no direction, so the first
        // reported extremum is the minimum at t = 0.25 s.
        let expected_times: Vec<f64> = (1..12).map(|i| i as f64 * 0.25).collect();
        assert_eq!(got.len(), expected_times.len(), "{got:?}");
        for ((k, v, kind), te) in got.iter().zip(expected_times) {
            let tk = *k as f64 * t;
            // noise moves the extreme sample within the flat top: |cos| > 1 − 2a there
            assert!(v.abs() > 1.0 - 3.0 * a, "value {v}");
            assert!((tk - te).abs() < 0.03, "t={tk} expected {te}");
            assert_eq!(*kind as f64, v.signum());
        }
    }

    #[test]
    fn pure_noise_below_guard_never_makes_an_extremum() {
        let mut seed = 11;
        let a = 0.01;
        let mut det = SingularPointDetector::new(DetectorConfig::with_guard(2.0 * a)).unwrap();
        for _ in 0..100_000 {
            assert!(det.update(5.0 + noise(&mut seed, a)).is_none());
        }
        // and without the guard it would have made plenty
        let mut det = SingularPointDetector::exact();
        let mut c = 0;
        for _ in 0..1000 {
            c += det.update(5.0 + noise(&mut seed, a)).is_some() as usize;
        }
        assert!(c > 300);
    }

    #[test]
    fn non_finite_samples_are_ignored() {
        let mut det = SingularPointDetector::exact();
        for x in [f64::NAN, 0.0, 1.0, f64::INFINITY, f64::NAN, 2.0, f64::NEG_INFINITY] {
            assert!(det.update(x).is_none());
        }
        let m = det.update(1.0).unwrap();
        assert_eq!(m.value, 2.0);
        assert!(SingularPointDetector::new(DetectorConfig::with_guard(-1.0)).is_err());
        assert!(SingularPointDetector::new(DetectorConfig::with_guard(f64::NAN)).is_err());
    }
}
