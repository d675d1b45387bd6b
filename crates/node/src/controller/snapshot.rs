//! What the control thread shares with the other threads: the state snapshot (for the
//! reporter and the setpoint receiver), the statistics, and the texts made from them
//! (the `~/rearm` answer, the `/hybrid_smc/state` phase).
use std::sync::atomic::{AtomicBool, AtomicI64, AtomicU64};

use control::RearmOutcome;

use crate::msgs::{phase, MAX_JOINTS};
use crate::rt::Hist;
use crate::validate::Counters;

/// Everything the reporter shows, produced by the control thread (fixed size, `Copy`).
#[derive(Debug, Clone, Copy, Default)]
pub struct Snapshot {
    pub diag: hybrid::Diagnostics,
    pub started: bool,
    pub n: usize,
    pub q: [f64; MAX_JOINTS],
    pub tool: [f64; 3],
    pub target: [f64; 3],
    pub lateness_ns: i64,
    pub compute_ns: i64,
    pub age_ns: i64,
    pub stamp: f64,
    /// The supervisor's state and counters (None before the control thread ran).
    pub safety: Option<safety::Status>,
    pub lambda: f64,
    /// The command sent last (after the supervisor's clamps).
    pub cmd: [f64; MAX_JOINTS],
}

/// What the receiver checks a new setpoint against (live-settable: `ros2 param set`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetpointRules {
    pub lim: safety::SetpointLimits,
    /// Ramp time of the topic setpoints that carry none (`setpoint.ramp_time`).
    pub default_ramp: f64,
}

/// Shared statistics.
pub struct Stats {
    pub lateness: Hist,
    pub compute: Hist,
    pub age: Hist,
    pub overruns: AtomicU64,
    pub steps: AtomicU64,
    pub counters: Counters,
    /// Stamp checks of the intake (safety::Counter::Stamp*).
    pub stamps: safety::SharedCounters,
    /// Phase lock following the joint-state stream, and the tick's distance from
    /// (expected arrival + lead), ns.
    pub phase_locked: AtomicBool,
    pub phase_error_ns: AtomicI64,
    /// Joint states: the publisher's write call → RustDDS's receive here (source and
    /// receive stamps, both CLOCK_REALTIME of this machine), and receive → taken by the
    /// control thread. Where the arrival → torque latency and the round trip go.
    pub js_transit: Hist,
    pub js_handoff: Hist,
    /// What the control thread got for `rt.*` (set once at its start; /diagnostics
    /// `rt.scheduling`), e.g. "SCHED_FIFO priority 50" or the refusal.
    pub scheduling: std::sync::OnceLock<String>,
    /// Live parameter changes the control thread applied / the law refused.
    pub live_applied: AtomicU64,
    pub live_refused: AtomicU64,
    /// Control-thread events that did not fit the queue to the reporter.
    pub events_dropped: AtomicU64,
    /// Torque commands the writer did not take (refused / blocked past its time).
    pub publish_failures: AtomicU64,
    /// `/hybrid_smc/state` and `/diagnostics` samples their writers did not take.
    pub state_publish_failures: AtomicU64,
    pub diag_publish_failures: AtomicU64,
    /// The ROS 2 lifecycle state and the pending transition request (`lifecycle.rs`).
    pub lifecycle: super::lifecycle::LifecycleLink,
}

impl Default for Stats {
    fn default() -> Self {
        Stats {
            lateness: Hist::new(),
            compute: Hist::new(),
            age: Hist::new(),
            overruns: AtomicU64::new(0),
            steps: AtomicU64::new(0),
            counters: Counters::default(),
            stamps: safety::SharedCounters::default(),
            phase_locked: AtomicBool::new(false),
            phase_error_ns: AtomicI64::new(0),
            js_transit: Hist::new(),
            js_handoff: Hist::new(),
            scheduling: std::sync::OnceLock::new(),
            live_applied: AtomicU64::new(0),
            live_refused: AtomicU64::new(0),
            events_dropped: AtomicU64::new(0),
            publish_failures: AtomicU64::new(0),
            state_publish_failures: AtomicU64::new(0),
            diag_publish_failures: AtomicU64::new(0),
            lifecycle: super::lifecycle::LifecycleLink::default(),
        }
    }
}

/// The `std_srvs/srv/Trigger` answer `(success, message)` to a re-arm request;
/// `names` = model joint names.
pub fn rearm_response(o: &RearmOutcome, names: &[String]) -> (bool, String) {
    if o.already_running {
        return (true, "already running (nothing to re-arm)".into());
    }
    if o.accepted {
        return (true, "re-armed: running (control law restarted bumplessly)".into());
    }
    let state = match o.state.fault() {
        Some(f) => format!("faulted:{}", f.name()),
        None => o.state.name().to_string(),
    };
    let why = match o.refusal {
        Some(r @ (safety::RearmRefusal::PositionLimit { joint } | safety::RearmRefusal::VelocityLimit { joint })) => {
            let j = names.get(joint as usize).map(String::as_str).unwrap_or("?");
            format!("{} (joint '{j}')", r.name())
        }
        Some(r @ safety::RearmRefusal::NotArmable) => format!("{} (no fresh data yet, or stopped)", r.name()),
        Some(r) => r.name().to_string(),
        None => "unknown".into(),
    };
    (false, format!("refused: {why}; state {state}; a re-arm needs fresh joint states and wrench (watchdog.max_age) and every joint inside its limits"))
}

/// `/hybrid_smc/state` phase code and name from the snapshot: the law phase while the
/// supervisor is `running`, else the safety state (code STALE; the name says which:
/// `waiting`, `armed`, `holding:contact_lost`, `faulted:<fault>`, `stopped`).
pub fn phase_of(s: &Snapshot) -> (u8, String) {
    match s.safety.map(|x| x.state) {
        None | Some(safety::State::Inactive) => (phase::WAITING, "waiting".into()),
        Some(safety::State::Running) => {
            if !s.started {
                (phase::WAITING, "waiting".into())
            } else if s.diag.phase == hybrid::Phase::Sliding {
                (phase::SLIDING, "sliding".into())
            } else {
                (phase::REACHING, "reaching".into())
            }
        }
        Some(safety::State::Armed) => (phase::STALE, "armed".into()),
        Some(safety::State::ContactLost) => (phase::STALE, "holding:contact_lost".into()),
        Some(safety::State::Faulted(f)) => (phase::STALE, format!("faulted:{}", f.name())),
        Some(safety::State::Stopped) => (phase::STALE, "stopped".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rearm_answers_name_the_reason_and_joint() {
        let names: Vec<String> = ["a", "b"].iter().map(|s| s.to_string()).collect();
        let refused = RearmOutcome {
            state: safety::State::Faulted(safety::Fault::VelocityLimit { joint: 1 }),
            refusal: Some(safety::RearmRefusal::VelocityLimit { joint: 1 }),
            ..Default::default()
        };
        let (ok, m) = rearm_response(&refused, &names);
        assert!(!ok);
        assert!(m.starts_with("refused: joint_velocity_limit (joint 'b')"), "{m}");
        assert!(m.contains("faulted:joint_velocity_limit"), "{m}");
        let (ok, m) = rearm_response(&RearmOutcome { accepted: true, state: safety::State::Running, ..Default::default() }, &names);
        assert!(ok && m.starts_with("re-armed"), "{m}");
        let (ok, m) = rearm_response(&RearmOutcome { accepted: true, already_running: true, state: safety::State::Running, refusal: None }, &names);
        assert!(ok && m.starts_with("already running"), "{m}");
    }
}
