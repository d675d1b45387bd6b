//! What happened in a tick that someone should hear about (a log line, a counter, a
//! service answer). The tick formats nothing and logs nothing: it appends `Copy` events
//! to a fixed ring, which the caller drains after each update (the node hands them to
//! its reporter thread through a lock-free queue; `simulate` prints or ignores them).
use hybrid::{GainError, StepError};
use safety::State;

use crate::rearm::RearmOutcome;

/// One event of a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// The supervisor's state changed.
    State { from: State, to: State },
    /// A re-arm request was decided.
    Rearm(RearmOutcome),
    /// The law refused to start or step (the supervisor then freezes or holds).
    LawRefused(StepError),
    /// New live gains were applied / refused by the law.
    LiveApplied,
    LiveRefused(GainError),
    /// An adopted setpoint's ramp was stretched to keep the rate limits.
    RampStretched { requested_s: f64, stretched_s: f64 },
    /// The first start kept this tool pitch for position setpoints (rad).
    StartPitch(f64),
    /// The write stage could not send this period's torque (counted by the supervisor,
    /// `command_publish_failures`; a long run latches `command_publish_failed`).
    PublishFailed,
}

/// Capacity of one tick's events (more are counted as dropped).
pub const EVENTS_PER_TICK: usize = 16;

/// The events of one tick, in order. Allocation-free.
#[derive(Debug, Clone)]
pub struct EventLog {
    buf: [Option<Event>; EVENTS_PER_TICK],
    len: usize,
    dropped: u64,
}

impl Default for EventLog {
    fn default() -> Self {
        EventLog { buf: [None; EVENTS_PER_TICK], len: 0, dropped: 0 }
    }
}

impl EventLog {
    pub(crate) fn push(&mut self, e: Event) {
        if self.len < EVENTS_PER_TICK {
            self.buf[self.len] = Some(e);
            self.len += 1;
        } else {
            self.dropped += 1;
        }
    }
    /// Hands every event to `f` in order and empties the log.
    pub fn drain(&mut self, mut f: impl FnMut(Event)) {
        for e in self.buf[..self.len].iter_mut().filter_map(Option::take) {
            f(e);
        }
        self.len = 0;
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Events that did not fit (since start).
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}
