//! The read stage of the control thread for the sensor streams: joint states and
//! wrench taken straight from the RustDDS readers, validated, stamp-guarded, kept newest.
use std::sync::Arc;
use std::time::Duration;

use ros2_client::Subscription;
use rustdds::mio1::{Events, Interest, Poll, Token};

use super::snapshot::Stats;
use crate::msgs;
use crate::rt;
use crate::validate::{self, JointSample, Reject};

pub use control::WrenchSample;

/// The tick's wrench input from a message (the force, sensor frame as sent) arrived at
/// `arrival_ns`.
pub fn wrench_sample(m: &msgs::WrenchStamped, arrival_ns: i64) -> WrenchSample {
    WrenchSample { stamp: m.header.stamp.as_secs(), arrival_ns, force: [m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] }
}

/// Joint-state and wrench intake, owned by the control thread: it takes the samples
/// straight from the RustDDS readers at the tick (timer mode) or when they arrive
/// (lock-step, mio poll on the two readers) — no receive thread and no mailbox hop in
/// between — validates them (counted per reason, never reaching the torque) and keeps
/// the newest of each. `arrival_ns` of a sample is RustDDS's receive time of it (moved
/// onto CLOCK_MONOTONIC), not the time the control thread took it: ages, the watchdog
/// and the phase lock see when the sample really came in. Deserialising a sample
/// allocates inside ros2-client (names, arrays); the control step itself does not.
pub struct Intake {
    js: Subscription<msgs::JointState>,
    wr: Subscription<msgs::WrenchStamped>,
    names: Vec<String>,
    wrench_frame_id: String,
    g_js: safety::StampGuard,
    g_wr: safety::StampGuard,
    max_age_ns: i64,
    stats: Arc<Stats>,
    /// Newest accepted joint sample and how many were accepted (0 = none yet).
    pub joint: (u64, JointSample),
    /// Newest accepted wrench sample and how many were accepted.
    pub wrench: (u64, WrenchSample),
}

impl Intake {
    pub(crate) fn new(js: Subscription<msgs::JointState>, wr: Subscription<msgs::WrenchStamped>, names: Vec<String>, p: &control::Params, stats: Arc<Stats>) -> Intake {
        // One StampGuard per stream. Reference clock: the last accepted stamp extrapolated
        // on the monotonic clock (sim time has no /clock here), only while the stream is
        // fresh; after a silence longer than the watchdog age the distance check is off so
        // that a restarted publisher (stamps back to 0) is re-synchronised after
        // stamps.resync_after consecutive non-decreasing samples.
        let limits = safety::StampLimits { max_future_s: p.stamp_future, max_past_s: p.stamp_past, resync_after: p.stamp_resync.clamp(0, u32::MAX as i64) as u32 };
        Intake {
            js,
            wr,
            names,
            wrench_frame_id: p.wrench_frame_id.clone(),
            g_js: safety::StampGuard::new(limits.clone()),
            g_wr: safety::StampGuard::new(limits),
            max_age_ns: (p.max_age * 1e9) as i64,
            stats,
            joint: (0, JointSample::default()),
            wrench: (0, WrenchSample::default()),
        }
    }

    fn reference(g: &safety::StampGuard, last_arrival: i64, now: i64, max_age_ns: i64) -> Option<f64> {
        if last_arrival != 0 && now - last_arrival <= max_age_ns && g.last().is_finite() {
            Some(g.last() + (now - last_arrival) as f64 * 1e-9)
        } else {
            None
        }
    }

    /// RustDDS's receive time of a sample on CLOCK_MONOTONIC.
    fn arrival(info: &ros2_client::MessageInfo) -> i64 {
        let now = rt::now_ns();
        rt::monotonic_from_realtime(info.received_timestamp().map(|t| t.to_nanos()), rt::realtime_ns(), now)
    }

    /// Records source → receive and receive → now of a joint sample.
    fn record_hops(&self, info: &ros2_client::MessageInfo) {
        if let (Some(src), Some(rx)) = (info.source_timestamp(), info.received_timestamp()) {
            let (src, rx) = (src.to_nanos(), rx.to_nanos());
            self.stats.js_transit.record(rx - src);
            self.stats.js_handoff.record(rt::realtime_ns() - rx);
        }
    }

    /// Takes every sample waiting in both readers (non-blocking). Returns whether a new
    /// joint sample was accepted. A sample that fails to deserialise is counted by
    /// reason (`joint_states_undecodable`, `..._unsupported_encoding`, …), logged at a
    /// limited rate and skipped (RustDDS advances past it); at most 64 per reader per call.
    pub fn drain(&mut self) -> bool {
        let mut new_js = false;
        let c = &self.stats.counters;
        let sc = &self.stats.stamps;
        for _ in 0..64 {
            let (m, info) = match self.js.take() {
                Ok(Some(x)) => x,
                Ok(None) => break,
                Err(e) => {
                    c.reject(validate::read_error(validate::Stream::Joint, &e), &e);
                    continue;
                }
            };
            let arrival = Self::arrival(&info);
            self.record_hops(&info);
            match validate::joint_state(&m, &self.names, f64::NEG_INFINITY) {
                Ok(mut s) => match self.g_js.check(s.stamp, Self::reference(&self.g_js, self.joint.1.arrival_ns, arrival, self.max_age_ns)) {
                    Ok(ok) => {
                        if ok == safety::StampOk::Resync {
                            sc.bump(safety::Counter::StampResync);
                            tracing::warn!(stamp = s.stamp, "joint_states: new time base accepted (publisher restarted)");
                        }
                        s.arrival_ns = arrival;
                        self.joint = (self.joint.0 + 1, s);
                        new_js = true;
                    }
                    Err(k) => {
                        sc.bump(k);
                        c.reject(Reject::JointTimeBackwards, &format_args!("{}: stamp {} (last accepted {})", k.name(), s.stamp, self.g_js.last()));
                    }
                },
                Err((r, why)) => c.reject(r, &why),
            }
        }
        for _ in 0..64 {
            let (m, info) = match self.wr.take() {
                Ok(Some(x)) => x,
                Ok(None) => break,
                Err(e) => {
                    c.reject(validate::read_error(validate::Stream::Wrench, &e), &e);
                    continue;
                }
            };
            let arrival = Self::arrival(&info);
            let WrenchSample { stamp: t, force: f, .. } = wrench_sample(&m, arrival);
            let tq = [m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z];
            if !validate::finite(&f) || !validate::finite(&tq) {
                c.reject(Reject::WrenchNonFinite, &format_args!("force {f:?} torque {tq:?}"));
            } else if !self.wrench_frame_id.is_empty() && m.header.frame_id != self.wrench_frame_id {
                c.reject(Reject::WrenchFrame, &format_args!("frame '{}' (expected '{}')", m.header.frame_id, self.wrench_frame_id));
            } else {
                match self.g_wr.check(t, Self::reference(&self.g_wr, self.wrench.1.arrival_ns, arrival, self.max_age_ns)) {
                    Ok(ok) => {
                        if ok == safety::StampOk::Resync {
                            sc.bump(safety::Counter::StampResync);
                            tracing::warn!(stamp = t, "wrench: new time base accepted (publisher restarted)");
                        }
                        self.wrench = (self.wrench.0 + 1, wrench_sample(&m, arrival));
                    }
                    Err(k) => {
                        sc.bump(k);
                        c.reject(Reject::WrenchTimeBackwards, &format_args!("{}: stamp {t} (last accepted {})", k.name(), self.g_wr.last()));
                    }
                }
            }
        }
        new_js
    }

    /// Registers the joint-state reader with `js_poll` and the wrench reader with
    /// `wr_poll` (lock-step mode).
    pub(crate) fn register(&mut self, js_poll: &Poll, wr_poll: &Poll) -> std::io::Result<()> {
        js_poll.registry().register(&mut self.js, Token(0), Interest::READABLE)?;
        wr_poll.registry().register(&mut self.wr, Token(1), Interest::READABLE)
    }

    /// Lock-step: waits until a joint sample newer than `seen` and the wrench of the same
    /// sample (published just before the joint state; at most 20 ms more) are in, or
    /// `timeout` passes without a new joint sample. Sleeps on the joint-state reader
    /// only (the wrench normally came in just before it: one wake-up per step, not
    /// two), then on the wrench reader if that one is behind.
    pub(crate) fn wait_newer(&mut self, polls: &mut (Poll, Poll), events: &mut Events, seen: u64, timeout: Duration) {
        let start = rt::now_ns();
        let timeout_ns = timeout.as_nanos() as i64;
        let mut got_js: Option<i64> = None;
        loop {
            self.drain();
            let now = rt::now_ns();
            let (poll, left) = if self.joint.0 != seen {
                let t = *got_js.get_or_insert(now);
                if self.wrench.1.stamp >= self.joint.1.stamp || now - t >= 20_000_000 {
                    return;
                }
                (&mut polls.1, 20_000_000 - (now - t))
            } else {
                if now - start >= timeout_ns {
                    return;
                }
                (&mut polls.0, timeout_ns - (now - start))
            };
            let _ = poll.poll(events, Some(Duration::from_nanos(left as u64)));
        }
    }
}

