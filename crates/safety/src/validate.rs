//! Input checks that `crates/node/src/validate.rs` does not do: setpoint ramp rates
//! (stretch or refuse, [`crate::RampPolicy`]) and ramp-time range on top of force range /
//! workspace box, and time stamps that are far
//! from a reference clock (with a resync for a restarted publisher). Each returns the
//! [`Counter`] to bump on rejection; logging is left to the caller
//! ([`crate::LogLimiter`]). Allocation-free, never panics, NaN-proof (every comparison
//! is written so that NaN fails it).
use crate::config::{SetpointLimits, StampLimits};
use crate::counters::Counter;

/// Peak of σ'(u) of the quintic rest-to-rest blend σ = 10u³ − 15u⁴ + 6u⁵ the controller
/// ramps setpoints with (`hybrid::setpoint::quintic`), at u = ½: a change Δ over a ramp
/// time T has peak rate 15/8 · Δ / T (its mean rate is Δ / T).
pub const QUINTIC_PEAK: f64 = 1.875;

/// An accepted setpoint's ramp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RampCheck {
    /// The ramp time to use (s): the requested one, or the stretched one.
    pub ramp_time: f64,
    /// `Some(limit)` when the ramp was stretched: [`Counter::SetpointForceRate`] or
    /// [`Counter::SetpointSpeed`], whichever set the ramp time.
    pub stretched_by: Option<Counter>,
}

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

    /// The shortest ramp time (s) whose quintic keeps the peak force rate ≤
    /// max_force_rate for a change of `d_force` (N) and the peak target speed ≤ max_speed
    /// for a move of `d_pos` (m), and the limit that sets it. NaN changes count as
    /// unbounded (the ramp time is then +∞).
    pub fn min_ramp_time(&self, d_force: f64, d_pos: f64) -> (f64, Counter) {
        let need = |d: f64, rate: f64| if d.abs() > 0.0 { QUINTIC_PEAK * d.abs() / rate } else if d == 0.0 { 0.0 } else { f64::INFINITY };
        let tf = need(d_force, self.max_force_rate);
        let tp = need(d_pos, self.max_speed);
        // NaN-proof: a NaN limit (never after validate) gives +∞ as well
        let tf = if tf.is_nan() { f64::INFINITY } else { tf };
        let tp = if tp.is_nan() { f64::INFINITY } else { tp };
        if tp > tf {
            (tp, Counter::SetpointSpeed)
        } else {
            (tf, Counter::SetpointForceRate)
        }
    }

    /// The ramp-rate rule for a change of `d_force` (N) and `d_pos` (m) requested over
    /// `ramp_time` (s): fast enough → as requested; too fast → stretched to
    /// [`Self::min_ramp_time`] (policy `stretch`, refused if that exceeds ramp_time_max)
    /// or refused (policy `refuse`) with the binding limit's counter.
    pub fn check_ramp_rates(&self, d_force: f64, d_pos: f64, ramp_time: f64) -> Result<RampCheck, Counter> {
        if !ramp_time.is_finite() {
            return Err(Counter::SetpointNonFinite);
        }
        let (need, by) = self.min_ramp_time(d_force, d_pos);
        if ramp_time >= need {
            return Ok(RampCheck { ramp_time, stretched_by: None });
        }
        match self.ramp_policy {
            crate::config::RampPolicy::Refuse => Err(by),
            crate::config::RampPolicy::Stretch if need <= self.ramp_time_max => Ok(RampCheck { ramp_time: need, stretched_by: Some(by) }),
            crate::config::RampPolicy::Stretch => Err(by),
        }
    }

    /// A new setpoint: force `new_force` (N) replacing `current_force`, and optionally a
    /// tool target `new_pos` (x, y on the plane, m) replacing `current_pos`, both reached
    /// over `ramp_time` (s). Checks: finite; force in [force_min, force_max]; target in
    /// the workspace box; ramp time in [ramp_time_min, ramp_time_max]; then the ramp
    /// rates ([`Self::check_ramp_rates`]). A non-finite current value (not known) skips
    /// that rate.
    pub fn check_setpoint(&self, current_force: f64, new_force: f64, current_pos: [f64; 2], new_pos: Option<[f64; 2]>, ramp_time: f64) -> Result<RampCheck, Counter> {
        if !new_force.is_finite() {
            return Err(Counter::SetpointNonFinite);
        }
        if !(new_force >= self.force_min && new_force <= self.force_max) {
            return Err(Counter::SetpointForceRange);
        }
        let d_pos = match new_pos {
            Some(p) => self.check_target(current_pos, p)?,
            None => 0.0,
        };
        self.check_ramp_time(ramp_time)?;
        let d_force = if current_force.is_finite() { new_force - current_force } else { 0.0 };
        self.check_ramp_rates(d_force, d_pos, ramp_time)
    }

    /// A tool target: finite and inside the workspace box; returns its distance from
    /// `current` (0 when the current position is not known).
    fn check_target(&self, current: [f64; 2], [x, y]: [f64; 2]) -> Result<f64, Counter> {
        if !(x.is_finite() && y.is_finite()) {
            return Err(Counter::SetpointNonFinite);
        }
        let w = &self.workspace;
        if !(x >= w[0] && x <= w[1] && y >= w[2] && y <= w[3]) {
            return Err(Counter::SetpointWorkspace);
        }
        Ok(if current[0].is_finite() && current[1].is_finite() { ((x - current[0]).powi(2) + (y - current[1]).powi(2)).sqrt() } else { 0.0 })
    }

    /// A new force setpoint (see [`Self::check_setpoint`]).
    pub fn check_force(&self, current: f64, new: f64, ramp_time: f64) -> Result<RampCheck, Counter> {
        self.check_setpoint(current, new, [f64::NAN; 2], None, ramp_time)
    }

    /// A new tool target on the plane (see [`Self::check_setpoint`]); the force is not
    /// checked.
    pub fn check_position(&self, current: [f64; 2], new: [f64; 2], ramp_time: f64) -> Result<RampCheck, Counter> {
        let d = self.check_target(current, new)?;
        self.check_ramp_time(ramp_time)?;
        self.check_ramp_rates(0.0, d, ramp_time)
    }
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

    /// Test limits (the deployed defaults are the parameter table's, crate `control`).
    fn lim() -> SetpointLimits {
        SetpointLimits {
            force_min: 0.0,
            force_max: 60.0,
            workspace: [-1.0, 1.0, -1.0, 1.0],
            ramp_time_min: 0.0,
            ramp_time_max: 100.0,
            max_force_rate: 500.0,
            max_speed: 1.0,
            ramp_policy: crate::RampPolicy::Stretch,
        }
    }

    fn refuse() -> SetpointLimits {
        SetpointLimits { ramp_policy: crate::RampPolicy::Refuse, ..lim() }
    }

    fn stamps(resync_after: u32) -> StampLimits {
        StampLimits { max_future_s: 0.5, max_past_s: 1.0, resync_after }
    }

    #[test]
    fn force_checks_each_reason() {
        let l = SetpointLimits { force_min: 0.0, force_max: 50.0, max_force_rate: 10.0, ramp_time_max: 5.0, ..refuse() };
        assert_eq!(l.check_force(0.0, f64::NAN, 1.0), Err(Counter::SetpointNonFinite));
        assert_eq!(l.check_force(0.0, f64::INFINITY, 1.0), Err(Counter::SetpointNonFinite));
        assert_eq!(l.check_force(0.0, 51.0, 10.0), Err(Counter::SetpointForceRange));
        assert_eq!(l.check_force(0.0, -0.1, 1.0), Err(Counter::SetpointForceRange));
        assert_eq!(l.check_force(0.0, 10.0, 6.0), Err(Counter::SetpointRampTime));
        assert_eq!(l.check_force(0.0, 10.0, f64::NAN), Err(Counter::SetpointNonFinite));
        assert_eq!(l.check_force(0.0, 10.0, -1.0), Err(Counter::SetpointRampTime));
        // 10 N over T: peak rate 1.875·10/T ≤ 10 N/s ⇔ T ≥ 1.875 s (the mean rate 10/T
        // alone would allow T = 1 s)
        assert_eq!(l.check_force(0.0, 10.0, 1.0), Err(Counter::SetpointForceRate));
        assert_eq!(l.check_force(0.0, 10.0, 1.87), Err(Counter::SetpointForceRate));
        assert_eq!(l.check_force(0.0, 10.0, 1.875), Ok(RampCheck { ramp_time: 1.875, stretched_by: None }));
        assert_eq!(l.check_force(20.0, 10.0, 1.875), Ok(RampCheck { ramp_time: 1.875, stretched_by: None }), "decreases too");
        assert_eq!(l.check_force(5.0, 5.0, 0.0), Ok(RampCheck { ramp_time: 0.0, stretched_by: None }));
        assert_eq!(l.check_force(5.0, 6.0, 0.0), Err(Counter::SetpointForceRate));
        // no current setpoint: no rate check
        assert_eq!(l.check_force(f64::NAN, 50.0, 0.0).map(|r| r.ramp_time), Ok(0.0));
    }

    #[test]
    fn position_checks_each_reason() {
        let l = SetpointLimits { workspace: [0.0, 1.0, -0.5, 0.5], max_speed: 0.1, ..refuse() };
        assert_eq!(l.check_position([0.5, 0.0], [f64::NAN, 0.0], 1.0), Err(Counter::SetpointNonFinite));
        assert_eq!(l.check_position([0.5, 0.0], [1.1, 0.0], 100.0), Err(Counter::SetpointWorkspace));
        assert_eq!(l.check_position([0.5, 0.0], [0.5, -0.6], 100.0), Err(Counter::SetpointWorkspace));
        // 0.5 m (3-4-5 triangle): peak speed 1.875·0.5/T ≤ 0.1 ⇔ T ≥ 9.375 s
        assert_eq!(l.check_position([0.5, 0.0], [0.8, 0.0], 1.0), Err(Counter::SetpointSpeed));
        assert_eq!(l.check_position([0.5, 0.0], [0.8, 0.4], 9.3), Err(Counter::SetpointSpeed));
        assert!(l.check_position([0.5, 0.0], [0.8, 0.4], 9.375).is_ok());
        assert!(l.check_position([f64::NAN, 0.0], [0.8, 0.4], 0.0).is_ok());
    }

    #[test]
    fn stretch_policy_stretches_to_the_binding_limit() {
        let l = SetpointLimits { max_force_rate: 100.0, max_speed: 0.5, ramp_time_max: 2.0, ..lim() };
        // 40 N: needs 1.875·40/100 = 0.75 s; 0.1 m needs 0.375 s → the force sets it
        let r = l.check_setpoint(10.0, 50.0, [0.5, 0.0], Some([0.6, 0.0]), 0.3).unwrap();
        assert!((r.ramp_time - 0.75).abs() < 1e-12 && r.stretched_by == Some(Counter::SetpointForceRate), "{r:?}");
        // 0.4 m: needs 1.5 s, the force 0.1875 s → the speed sets it
        let r = l.check_setpoint(10.0, 20.0, [0.5, 0.0], Some([0.5, 0.4]), 0.3).unwrap();
        assert!((r.ramp_time - 1.5).abs() < 1e-12 && r.stretched_by == Some(Counter::SetpointSpeed), "{r:?}");
        // slow enough: untouched
        assert_eq!(l.check_setpoint(10.0, 20.0, [0.5, 0.0], Some([0.5, 0.0]), 1.0), Ok(RampCheck { ramp_time: 1.0, stretched_by: None }));
        // a stretch beyond ramp_time_max is refused: 0.6 m needs 2.25 s > 2 s
        assert_eq!(l.check_setpoint(10.0, 10.0, [0.0, 0.0], Some([0.6, 0.0]), 0.3), Err(Counter::SetpointSpeed));
        // the stretched ramp satisfies the rule it was stretched for (no second stretch)
        let r = l.check_setpoint(10.0, 50.0, [0.5, 0.0], None, 0.0).unwrap();
        assert_eq!(l.check_setpoint(10.0, 50.0, [0.5, 0.0], None, r.ramp_time).unwrap().stretched_by, None);
        // NaN changes never pass as "no change"
        assert_eq!(l.min_ramp_time(f64::NAN, 0.0).0, f64::INFINITY);
        assert_eq!(l.check_ramp_rates(0.0, f64::NAN, 1.0), Err(Counter::SetpointSpeed));
        assert_eq!(l.check_ramp_rates(0.0, 0.0, f64::NAN), Err(Counter::SetpointNonFinite));
    }

    #[test]
    fn stamps_backwards_future_past_and_resync() {
        let mut g = StampGuard::new(stamps(3));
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
        let mut g = StampGuard::new(stamps(0));
        assert_eq!(g.check(5.0, None), Ok(StampOk::InOrder));
        for k in 0..100 {
            assert_eq!(g.check(k as f64 * 0.01, None), Err(Counter::StampBackwards));
        }
    }
}
