//! Per-joint torque and torque-rate limits, usable alone: |τ_i| ≤ τmax_i and
//! |τ_i(k) − τ_i(k−1)| ≤ rate_i·T, non-finite components replaced by the previous value
//! (or 0). Allocation-free, never panics.
use arm::MAX_DOF;

use crate::counters::{Counter, Counters};

/// The limiter: the limits and the previous command it rate-limits against.
#[derive(Debug, Clone)]
pub struct Limiter {
    n: usize,
    tau_max: [f64; MAX_DOF],
    rate_step: [f64; MAX_DOF],
    prev: [f64; MAX_DOF],
    have_prev: bool,
}

impl Limiter {
    /// `tau_max` and `rate_step` (= rate limit × T) per joint, n ≤ MAX_DOF entries each.
    pub fn new(tau_max: &[f64], rate_step: &[f64]) -> Limiter {
        let n = tau_max.len().min(rate_step.len()).min(MAX_DOF);
        let mut l = Limiter { n, tau_max: [0.0; MAX_DOF], rate_step: [0.0; MAX_DOF], prev: [0.0; MAX_DOF], have_prev: false };
        l.tau_max[..n].copy_from_slice(&tau_max[..n]);
        l.rate_step[..n].copy_from_slice(&rate_step[..n]);
        l
    }
    pub fn tau_max(&self) -> &[f64] {
        &self.tau_max[..self.n]
    }
    pub fn rate_step(&self) -> &[f64] {
        &self.rate_step[..self.n]
    }
    /// The last limited command (zeros before the first).
    pub fn previous(&self) -> Option<&[f64; MAX_DOF]> {
        self.have_prev.then_some(&self.prev)
    }

    /// Seeds the rate limiter with the torque applied now (e.g. the measured effort).
    /// Ignored unless `tau` has n finite values.
    pub fn set_previous(&mut self, tau: &[f64]) {
        if tau.len() == self.n && tau.iter().all(|x| x.is_finite()) {
            self.prev[..self.n].copy_from_slice(tau);
            self.have_prev = true;
        }
    }

    /// Limits `cand` in place, remembers it as the previous command, and counts what it
    /// did (`non_finite_candidate`, `torque_clamped`, `torque_rate_clamped`).
    pub fn limit(&mut self, cand: &mut [f64; MAX_DOF], counters: &mut Counters) {
        let (mut nf, mut clamped, mut rated) = (false, false, false);
        for i in 0..self.n {
            let tm = self.tau_max[i];
            let mut x = cand[i];
            if !x.is_finite() {
                nf = true;
                x = if self.have_prev { self.prev[i] } else { 0.0 };
            }
            if x > tm {
                x = tm;
                clamped = true;
            } else if x < -tm {
                x = -tm;
                clamped = true;
            }
            if self.have_prev {
                let (lo, hi) = (self.prev[i] - self.rate_step[i], self.prev[i] + self.rate_step[i]);
                if x > hi {
                    x = hi;
                    rated = true;
                } else if x < lo {
                    x = lo;
                    rated = true;
                }
                // prev is within ±tm, so lo/hi stay finite; re-apply the box for safety
                x = x.max(-tm).min(tm);
            }
            cand[i] = if x.is_finite() { x } else { 0.0 };
        }
        for c in cand.iter_mut().skip(self.n) {
            *c = 0.0;
        }
        if nf {
            counters.bump(Counter::NonFiniteCandidate);
        }
        if clamped {
            counters.bump(Counter::TorqueClamped);
        }
        if rated {
            counters.bump(Counter::TorqueRateClamped);
        }
        self.prev = *cand;
        self.have_prev = true;
    }

    /// The box alone (no rate limit: a final command that stays applied), non-finite → 0.
    pub fn clamp_only(&self, cand: &mut [f64; MAX_DOF]) {
        for i in 0..self.n {
            let tm = self.tau_max[i];
            cand[i] = if cand[i].is_finite() { cand[i].max(-tm).min(tm) } else { 0.0 };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_then_rate_then_memory() {
        let mut l = Limiter::new(&[10.0, 5.0], &[1.0, 1.0]);
        let mut c = Counters::default();
        let mut t = [20.0, f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        l.limit(&mut t, &mut c);
        assert_eq!(&t[..2], &[10.0, 0.0], "box; NaN → 0 without a previous command");
        assert_eq!(c.get(Counter::TorqueClamped), 1);
        assert_eq!(c.get(Counter::NonFiniteCandidate), 1);
        let mut t = [0.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        l.limit(&mut t, &mut c);
        assert_eq!(&t[..2], &[9.0, 1.0], "rate: one step per period from the previous");
        assert_eq!(c.get(Counter::TorqueRateClamped), 1);
        let mut t = [f64::INFINITY, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        l.limit(&mut t, &mut c);
        assert_eq!(t[0], 9.0, "non-finite → the previous value");
        let mut s = [100.0, f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        l.clamp_only(&mut s);
        assert_eq!(&s[..2], &[10.0, 0.0]);
    }
}
