//! Named event counters (a fixed array, published on `/diagnostics` as
//! `safety.<name>`) and an allocation-free log rate limiter.
use std::sync::atomic::{AtomicU64, Ordering};

macro_rules! counters {
    ($( $(#[$m:meta])* $v:ident = $name:literal ),* $(,)?) => {
        /// One counted event or rejection reason.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[repr(usize)]
        pub enum Counter { $( $(#[$m])* $v ),* }
        impl Counter {
            pub const ALL: &'static [Counter] = &[$(Counter::$v),*];
            pub const COUNT: usize = Self::ALL.len();
            /// Stable snake_case name (the `/diagnostics` key without the `safety.` prefix).
            pub const fn name(self) -> &'static str {
                match self { $(Counter::$v => $name),* }
            }
        }
    };
}

counters! {
    /// A joint sample given to the supervisor with a wrong length or non-finite value.
    JointInputInvalid = "joint_input_invalid",
    /// A non-finite λ given to the supervisor.
    WrenchInputInvalid = "wrench_input_invalid",
    /// Transitions into the stale-joint-states fault.
    WatchdogJointStates = "watchdog_joint_states_stale",
    /// Transitions into the stale-wrench fault.
    WatchdogWrench = "watchdog_wrench_stale",
    /// Periods in which a stream was stale.
    StalePeriods = "stale_periods",
    /// Safe stops on a joint position limit.
    PositionLimit = "joint_position_limit",
    /// Safe stops on a joint velocity limit.
    VelocityLimit = "joint_velocity_limit",
    /// Periods in which the law's torque was refused (missing, wrong length, non-finite).
    LawRejected = "law_output_rejected",
    /// Faults after `law_failures_to_fault` consecutive refusals.
    LawFault = "law_failure_fault",
    /// A candidate torque component that was non-finite and replaced.
    NonFiniteCandidate = "non_finite_candidate",
    /// Periods with at least one joint clamped to its torque limit.
    TorqueClamped = "torque_clamped",
    /// Periods with at least one joint clamped by the torque-rate limit.
    TorqueRateClamped = "torque_rate_clamped",
    /// Transitions into ContactLost.
    ContactLost = "contact_lost",
    /// Returns from ContactLost to Running.
    ContactRegained = "contact_regained",
    /// Re-arm requests that led to Running.
    RearmAccepted = "rearm_accepted",
    /// Re-arm requests refused (data stale, limits violated, stopped).
    RearmRefused = "rearm_refused",
    /// Setpoint with a NaN/Inf field.
    SetpointNonFinite = "setpoint_non_finite",
    /// Force setpoint outside [force_min, force_max].
    SetpointForceRange = "setpoint_force_range",
    /// Position setpoint outside the workspace box on the plane.
    SetpointWorkspace = "setpoint_workspace",
    /// Ramp time outside [ramp_time_min, ramp_time_max].
    SetpointRampTime = "setpoint_ramp_time",
    /// Refused: the force ramp's peak rate above max_force_rate (policy refuse, or the
    /// stretched ramp beyond ramp_time_max).
    SetpointForceRate = "setpoint_force_rate",
    /// Refused: the position ramp's peak speed above max_speed (same cases).
    SetpointSpeed = "setpoint_speed",
    /// Accepted with the ramp time stretched to keep max_force_rate / max_speed.
    SetpointRampStretched = "setpoint_ramp_stretched",
    /// A non-finite time stamp.
    StampNonFinite = "stamp_non_finite",
    /// A stamp older than the previous accepted one.
    StampBackwards = "stamp_backwards",
    /// A stamp too far ahead of the reference clock.
    StampFuture = "stamp_future",
    /// A stamp too far behind the reference clock.
    StampPast = "stamp_past",
    /// A new time base accepted after `resync_after` consistent backwards stamps.
    StampResync = "stamp_resync",
    /// Final safe commands computed on shutdown.
    Shutdown = "shutdown",
    /// Torque commands the writer did not accept (refused, or blocked past its time).
    PublishFailures = "command_publish_failures",
    /// Transitions into the command_publish_failed fault.
    WatchdogPublish = "watchdog_command_publish_failed",
}

/// Plain counters, owned by one thread (the supervisor's, `Copy` for snapshots).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Counters(pub [u64; Counter::COUNT]);

impl Default for Counters {
    fn default() -> Self {
        Counters([0; Counter::COUNT])
    }
}

impl Counters {
    #[inline]
    pub fn bump(&mut self, c: Counter) {
        let x = &mut self.0[c as usize];
        *x = x.saturating_add(1);
    }
    #[inline]
    pub fn get(&self, c: Counter) -> u64 {
        self.0[c as usize]
    }
    /// (name, value) pairs in declaration order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, u64)> + '_ {
        Counter::ALL.iter().map(move |c| (c.name(), self.0[*c as usize]))
    }
}

/// Counters shared between threads (e.g. bumped by the receiver thread's validators,
/// read by the diagnostics thread). Relaxed atomics, allocation-free.
#[derive(Debug)]
pub struct SharedCounters([AtomicU64; Counter::COUNT]);

impl Default for SharedCounters {
    fn default() -> Self {
        SharedCounters(std::array::from_fn(|_| AtomicU64::new(0)))
    }
}

impl SharedCounters {
    /// Bumps `c` and returns the new count.
    #[inline]
    pub fn bump(&self, c: Counter) -> u64 {
        self.0[c as usize].fetch_add(1, Ordering::Relaxed).wrapping_add(1)
    }
    #[inline]
    pub fn get(&self, c: Counter) -> u64 {
        self.0[c as usize].load(Ordering::Relaxed)
    }
    pub fn snapshot(&self) -> Counters {
        Counters(std::array::from_fn(|i| self.0[i].load(Ordering::Relaxed)))
    }
}

/// At most `max_per_second` log lines per reason per one-second window; the rest are
/// counted as suppressed and reported with the next allowed line. Allocation-free,
/// never panics (an out-of-range reason index is simply refused).
#[derive(Debug, Clone)]
pub struct LogLimiter<const N: usize> {
    max_per_second: u32,
    window_start_ns: [i64; N],
    in_window: [u32; N],
    suppressed: [u64; N],
}

impl<const N: usize> LogLimiter<N> {
    pub fn new(max_per_second: u32) -> Self {
        LogLimiter { max_per_second, window_start_ns: [i64::MIN; N], in_window: [0; N], suppressed: [0; N] }
    }

    /// `Some(k)`: log now, and say that `k` lines of this reason were suppressed since
    /// the last allowed one. `None`: stay quiet (counted as suppressed).
    #[inline]
    pub fn allow(&mut self, reason: usize, now_ns: i64) -> Option<u64> {
        if reason >= N {
            return None;
        }
        let start = self.window_start_ns[reason];
        // a new window when a second has passed, or the clock went backwards
        if start == i64::MIN || now_ns.saturating_sub(start) >= 1_000_000_000 || now_ns < start {
            self.window_start_ns[reason] = now_ns;
            self.in_window[reason] = 0;
        }
        if self.in_window[reason] < self.max_per_second {
            self.in_window[reason] += 1;
            let k = self.suppressed[reason];
            self.suppressed[reason] = 0;
            Some(k)
        } else {
            self.suppressed[reason] = self.suppressed[reason].saturating_add(1);
            None
        }
    }

    /// For the [`Counter`] reasons.
    #[inline]
    pub fn allow_counter(&mut self, c: Counter, now_ns: i64) -> Option<u64> {
        self.allow(c as usize, now_ns)
    }
}

/// The limiter sized for [`Counter`].
pub type CounterLogLimiter = LogLimiter<{ Counter::COUNT }>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_snake_case() {
        let mut names: Vec<&str> = Counter::ALL.iter().map(|c| c.name()).collect();
        for n in &names {
            assert!(n.chars().all(|c| c.is_ascii_lowercase() || c == '_'), "{n}");
        }
        names.sort();
        names.dedup();
        assert_eq!(names.len(), Counter::COUNT);
        for (i, c) in Counter::ALL.iter().enumerate() {
            assert_eq!(*c as usize, i);
        }
    }

    #[test]
    fn limiter_allows_n_per_second_per_reason() {
        let mut l: LogLimiter<3> = LogLimiter::new(2);
        let t0 = 5_000_000_000;
        assert_eq!(l.allow(0, t0), Some(0));
        assert_eq!(l.allow(0, t0 + 1), Some(0));
        assert_eq!(l.allow(0, t0 + 2), None);
        assert_eq!(l.allow(0, t0 + 3), None);
        // other reasons are independent
        assert_eq!(l.allow(1, t0 + 3), Some(0));
        // next window reports the two suppressed lines
        assert_eq!(l.allow(0, t0 + 1_000_000_000), Some(2));
        assert_eq!(l.allow(0, t0 + 1_000_000_001), Some(0));
        assert_eq!(l.allow(0, t0 + 1_000_000_002), None);
        // out of range, clock backwards: no panic
        assert_eq!(l.allow(3, t0), None);
        assert_eq!(l.allow(0, i64::MIN + 1), Some(1));
        assert_eq!(l.allow(0, i64::MAX), Some(0));
    }

    #[test]
    fn limiter_zero_rate_is_silent() {
        let mut l: CounterLogLimiter = LogLimiter::new(0);
        assert_eq!(l.allow_counter(Counter::StampFuture, 0), None);
    }

    #[test]
    fn shared_counters_snapshot() {
        let s = SharedCounters::default();
        assert_eq!(s.bump(Counter::StampPast), 1);
        assert_eq!(s.bump(Counter::StampPast), 2);
        let snap = s.snapshot();
        assert_eq!(snap.get(Counter::StampPast), 2);
        assert_eq!(snap.iter().filter(|(_, v)| *v > 0).count(), 1);
    }
}
