//! Input checks that `crates/node/src/validate.rs` does not do: setpoint ramp rates and
//! ramp-time range on top of force range / workspace box, and time stamps that are far
//! from a reference clock (with a resync for a restarted publisher). Each returns the
//! [`Counter`] to bump on rejection; logging is left to the caller
//! ([`crate::LogLimiter`]). Allocation-free, never panics, NaN-proof (every comparison
//! is written so that NaN fails it).
use crate::config::{SetpointLimits, StampLimits};
use crate::counters::Counter;

impl SetpointLimits {
    /// Checks a ramp time (s): finite and in [ramp_time_min, ramp_time_max].
    pub fn check_ramp_time(&self, ramp_time: f64) -> Result<(), Counter> {
        if !ramp_time.is_finite() {
            return Err(Counter::SetpointNonFinite);
        }
        if !(ramp_time >= self.ramp_time_min && ramp_time <= self.ramp_time_max) {
            return Err(Counter::SetpointRampTime);
        }
        Ok(())
    }

    /// A new force setpoint `new` (N) replacing `current`, reached in `ramp_time` (s):
    /// finite, in [force_min, force_max], ramp time in range, and
    /// |new − current| / ramp_time ≤ max_force_rate (a step, ramp 0, only if no change).
    /// A non-finite `current` (no setpoint yet) skips the rate check.
    pub fn check_force(&self, current: f64, new: f64, ramp_time: f64) -> Result<(), Counter> {
        if !new.is_finite() {
            return Err(Counter::SetpointNonFinite);
        }
        if !(new >= self.force_min && new <= self.force_max) {
            return Err(Counter::SetpointForceRange);
        }
        self.check_ramp_time(ramp_time)?;
        if current.is_finite() && !rate_ok((new - current).abs(), ramp_time, self.max_force_rate) {
            return Err(Counter::SetpointForceRate);
        }
        Ok(())
    }

    /// A new tool target (x, y) on the plane (m) replacing `current`: finite, inside the
    /// workspace box, ramp time in range, and |Δp| / ramp_time ≤ max_speed. A
    /// non-finite `current` skips the speed check.
    pub fn check_position(&self, current: [f64; 2], new: [f64; 2], ramp_time: f64) -> Result<(), Counter> {
        let [x, y] = new;
        if !(x.is_finite() && y.is_finite()) {
            return Err(Counter::SetpointNonFinite);
        }
        let w = &self.workspace;
        if !(x >= w[0] && x <= w[1] && y >= w[2] && y <= w[3]) {
            return Err(Counter::SetpointWorkspace);
        }
        self.check_ramp_time(ramp_time)?;
        if current[0].is_finite() && current[1].is_finite() {
            let d = ((x - current[0]).powi(2) + (y - current[1]).powi(2)).sqrt();
            if !rate_ok(d, ramp_time, self.max_speed) {
                return Err(Counter::SetpointSpeed);
            }
        }
        Ok(())
    }
}

/// `change / time ≤ max_rate` without dividing (time 0 allows only no change).
fn rate_ok(change: f64, time: f64, max_rate: f64) -> bool {
    change <= max_rate * time || change == 0.0
}

/// What [`StampGuard::check`] accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StampOk {
    /// In order (≥ the previous accepted stamp).
    InOrder,
    /// A new time base (the publisher restarted; counted as `stamp_resync`). The
    /// caller should treat the stream as restarted (the supervisor's watchdog will
    /// already have latched a fault while the backwards stamps were refused).
    Resync,
}

/// Per-stream stamp checks: non-finite, backwards, too far from a reference clock.
///
/// A run of `resync_after` consecutive backwards stamps that are themselves
/// non-decreasing is taken as a restarted publisher (e.g. sim time reset to 0) and the
/// new time base is accepted; an isolated out-of-order sample is always refused.
#[derive(Debug, Clone)]
pub struct StampGuard {
    limits: StampLimits,
    last: f64,
    run: u32,
    run_last: f64,
}

impl StampGuard {
    pub fn new(limits: StampLimits) -> Self {
        StampGuard { limits, last: f64::NEG_INFINITY, run: 0, run_last: f64::NEG_INFINITY }
    }

    /// The last accepted stamp (−∞ before the first).
    pub fn last(&self) -> f64 {
        self.last
    }

    /// Forget the history (e.g. on re-arm): the next finite stamp is accepted.
    pub fn reset(&mut self) {
        self.last = f64::NEG_INFINITY;
        self.run = 0;
        self.run_last = f64::NEG_INFINITY;
    }

    /// `stamp` (s) of a new message; `now` (s) the reference clock of the same time
    /// base (wall clock, or the newest `/clock` with sim time), `None` to skip the
    /// distance check.
    pub fn check(&mut self, stamp: f64, now: Option<f64>) -> Result<StampOk, Counter> {
        if !stamp.is_finite() {
            return Err(Counter::StampNonFinite);
        }
        if let Some(now) = now {
            if now.is_finite() {
                if !(stamp <= now + self.limits.max_future_s) {
                    return Err(Counter::StampFuture);
                }
                if !(stamp >= now - self.limits.max_past_s) {
                    return Err(Counter::StampPast);
                }
            }
        }
        if stamp >= self.last {
            self.last = stamp;
            self.run = 0;
            return Ok(StampOk::InOrder);
        }
        // backwards: part of a consistent new time base?
        if self.run > 0 && stamp >= self.run_last {
            self.run = self.run.saturating_add(1);
        } else {
            self.run = 1;
        }
        self.run_last = stamp;
        if self.limits.resync_after > 0 && self.run >= self.limits.resync_after {
            self.last = stamp;
            self.run = 0;
            return Ok(StampOk::Resync);
        }
        Err(Counter::StampBackwards)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_checks_each_reason() {
        let l = SetpointLimits { force_min: 0.0, force_max: 50.0, max_force_rate: 10.0, ramp_time_max: 5.0, ..Default::default() };
        assert_eq!(l.check_force(0.0, f64::NAN, 1.0), Err(Counter::SetpointNonFinite));
        assert_eq!(l.check_force(0.0, f64::INFINITY, 1.0), Err(Counter::SetpointNonFinite));
        assert_eq!(l.check_force(0.0, 51.0, 10.0), Err(Counter::SetpointForceRange));
        assert_eq!(l.check_force(0.0, -0.1, 1.0), Err(Counter::SetpointForceRange));
        assert_eq!(l.check_force(0.0, 10.0, 6.0), Err(Counter::SetpointRampTime));
        assert_eq!(l.check_force(0.0, 10.0, f64::NAN), Err(Counter::SetpointNonFinite));
        assert_eq!(l.check_force(0.0, 10.0, -1.0), Err(Counter::SetpointRampTime));
        // 20 N in 1 s = 20 N/s > 10
        assert_eq!(l.check_force(0.0, 20.0, 1.0), Err(Counter::SetpointForceRate));
        assert_eq!(l.check_force(0.0, 20.0, 2.0), Ok(()));
        assert_eq!(l.check_force(5.0, 5.0, 0.0), Ok(()));
        assert_eq!(l.check_force(5.0, 6.0, 0.0), Err(Counter::SetpointForceRate));
        // no current setpoint: no rate check
        assert_eq!(l.check_force(f64::NAN, 50.0, 0.0), Ok(()));
    }

    #[test]
    fn position_checks_each_reason() {
        let l = SetpointLimits { workspace: [0.0, 1.0, -0.5, 0.5], max_speed: 0.1, ..Default::default() };
        assert_eq!(l.check_position([0.5, 0.0], [f64::NAN, 0.0], 1.0), Err(Counter::SetpointNonFinite));
        assert_eq!(l.check_position([0.5, 0.0], [1.1, 0.0], 100.0), Err(Counter::SetpointWorkspace));
        assert_eq!(l.check_position([0.5, 0.0], [0.5, -0.6], 100.0), Err(Counter::SetpointWorkspace));
        // 0.3 m in 1 s > 0.1 m/s, fine in 3 s (3-4-5 triangle: 0.5 m)
        assert_eq!(l.check_position([0.5, 0.0], [0.8, 0.0], 1.0), Err(Counter::SetpointSpeed));
        assert_eq!(l.check_position([0.5, 0.0], [0.8, 0.4], 4.9), Err(Counter::SetpointSpeed));
        assert_eq!(l.check_position([0.5, 0.0], [0.8, 0.4], 5.0), Ok(()));
        assert_eq!(l.check_position([f64::NAN, 0.0], [0.8, 0.4], 0.0), Ok(()));
    }

    #[test]
    fn stamps_backwards_future_past_and_resync() {
        let mut g = StampGuard::new(StampLimits { max_future_s: 0.5, max_past_s: 1.0, resync_after: 3 });
        assert_eq!(g.check(f64::NAN, None), Err(Counter::StampNonFinite));
        assert_eq!(g.check(10.0, Some(10.0)), Ok(StampOk::InOrder));
        assert_eq!(g.check(10.6, Some(10.0)), Err(Counter::StampFuture));
        assert_eq!(g.check(8.9, Some(10.0)), Err(Counter::StampPast));
        assert_eq!(g.check(10.0, Some(f64::NAN)), Ok(StampOk::InOrder)); // equal: accepted
        // isolated out-of-order samples are refused and do not resync
        assert_eq!(g.check(9.5, None), Err(Counter::StampBackwards));
        assert_eq!(g.check(9.4, None), Err(Counter::StampBackwards));
        assert_eq!(g.check(9.3, None), Err(Counter::StampBackwards));
        assert_eq!(g.check(11.0, None), Ok(StampOk::InOrder));
        // a restarted publisher: 0.0, 0.001, 0.002 → the third is accepted as new base
        assert_eq!(g.check(0.0, None), Err(Counter::StampBackwards));
        assert_eq!(g.check(0.001, None), Err(Counter::StampBackwards));
        assert_eq!(g.check(0.002, None), Ok(StampOk::Resync));
        assert_eq!(g.check(0.003, None), Ok(StampOk::InOrder));
        assert_eq!(g.last(), 0.003);
        g.reset();
        assert_eq!(g.check(-5.0, None), Ok(StampOk::InOrder));
    }

    #[test]
    fn resync_zero_never_resyncs() {
        let mut g = StampGuard::new(StampLimits { resync_after: 0, ..Default::default() });
        assert_eq!(g.check(5.0, None), Ok(StampOk::InOrder));
        for k in 0..100 {
            assert_eq!(g.check(k as f64 * 0.01, None), Err(Counter::StampBackwards));
        }
    }
}
