//! Thread `ros-receive`: the setpoint and re-arm topics. A setpoint is checked against
//! the setpoint rules ([`admit`]) and handed to the control thread as a
//! [`SetpointRequest`] through a bounded lock-free queue — the control thread merges it
//! into its own setpoint (the only writer of it). Re-arm raises a flag.
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::SyncSender;
use std::sync::Arc;
use std::time::Duration;

use control::SetpointRequest;
use ros2_client::Subscription;
use rustdds::mio1::{Events, Interest, Poll, Token};

use super::snapshot::{SetpointRules, Snapshot, Stats};
use crate::dds::Mailbox;
use crate::handoff::Reader;
use crate::msgs;
use crate::rt;
use crate::validate::{self, Counters, Reject};

/// The subscriptions the receiver serves.
pub struct Io {
    pub sp_force: Subscription<msgs::Float64>,
    pub sp_pos: Subscription<msgs::PointStamped>,
    pub sp_joint: Subscription<msgs::Float64MultiArray>,
    pub sp_hyb: Subscription<msgs::HybridSetpoint>,
    pub rearm: Subscription<msgs::Empty>,
}

/// The receiver's check of a new force and/or tool target: force range, workspace, ramp
/// time and the ramp rates ([`safety::SetpointLimits::check_setpoint`]) from the
/// controller's current force reference and measured tool position (the newest state
/// snapshot; before the law started: no rate check — the control thread re-checks the
/// ramp when it (re)starts the law). Accepted: the ramp time, possibly stretched.
/// Refused: counted per reason (`rejected.*` and the safety counter), logged at a
/// limited rate.
#[allow(clippy::too_many_arguments)]
pub fn admit(
    rules: &SetpointRules, snap: &mut Reader<Snapshot>, force: Option<f64>, pos: Option<[f64; 2]>, ramp_time: f64, c: &Counters, sc: &safety::SharedCounters,
    log: &mut safety::CounterLogLimiter, what: &str,
) -> Option<f64> {
    let s = snap.latest();
    let known = s.safety.is_some() && s.started;
    let from_force = if known { s.diag.lambda_d } else { f64::NAN };
    let from_pos = if known { [s.tool[0], s.tool[1]] } else { [f64::NAN; 2] };
    // a position-only change: the force stays (no force rate to check)
    let (cur_f, new_f) = match force {
        Some(f) => (from_force, f),
        None => (f64::NAN, if known { s.diag.lambda_d } else { rules.lim.force_min }),
    };
    match rules.lim.check_setpoint(cur_f, new_f, from_pos, pos, ramp_time) {
        Ok(r) => {
            if let Some(by) = r.stretched_by {
                sc.bump(safety::Counter::SetpointRampStretched);
                if let Some(k) = log.allow_counter(safety::Counter::SetpointRampStretched, rt::now_ns()) {
                    tracing::info!(
                        requested_s = ramp_time, stretched_s = r.ramp_time, limit = by.name(), suppressed = k,
                        "{what}: ramp stretched to {:.3} s to keep limits.force_rate_max = {} N/s and limits.speed_max = {} m/s",
                        r.ramp_time, rules.lim.max_force_rate, rules.lim.max_speed
                    );
                }
            }
            Some(r.ramp_time)
        }
        Err(k) => {
            sc.bump(k);
            let l = &rules.lim;
            let (reason, why) = match k {
                safety::Counter::SetpointNonFinite => (Reject::SetpointNonFinite, "a value is NaN/Inf".to_string()),
                safety::Counter::SetpointForceRange => (Reject::SetpointOutOfLimits, format!("force {new_f} outside [{}, {}] (limits.force_min/max)", l.force_min, l.force_max)),
                safety::Counter::SetpointWorkspace => (Reject::SetpointOutOfLimits, format!("target {pos:?} outside the workspace {:?} (limits.workspace)", l.workspace)),
                safety::Counter::SetpointRampTime => (Reject::SetpointOutOfLimits, format!("ramp time {ramp_time} outside [{}, {}] s (limits.ramp_time_min/max)", l.ramp_time_min, l.ramp_time_max)),
                other => {
                    let d_pos = pos.map_or(0.0, |p| ((p[0] - from_pos[0]).powi(2) + (p[1] - from_pos[1]).powi(2)).sqrt());
                    let d_force = if cur_f.is_finite() { new_f - cur_f } else { 0.0 };
                    let (need, _) = l.min_ramp_time(d_force, d_pos);
                    (Reject::SetpointRate, format!("{}: needs a ramp of {need:.3} s (requested {ramp_time} s, limits.ramp_policy {}, limits.ramp_time_max {} s)", other.name(), l.ramp_policy, l.ramp_time_max))
                }
            };
            c.reject(reason, &format!("{what} refused, the previous setpoint stays: {why}"));
            None
        }
    }
}

/// Everything the receiver thread needs.
pub struct Receiver {
    pub io: Io,
    /// Joints of q1 (the joint setpoint's length) and the q2 joint's name.
    pub n1: usize,
    pub q2_name: String,
    pub stop: Arc<AtomicBool>,
    pub stats: Arc<Stats>,
    pub setpoints: SyncSender<SetpointRequest>,
    pub rearm: Arc<AtomicBool>,
    pub rules: Arc<Mailbox<SetpointRules>>,
    pub snap: Reader<Snapshot>,
}

/// The next sample of `sub` (`any` set when something was taken). One the reader
/// cannot decode is counted by reason (`setpoint_undecodable`,
/// `setpoint_unsupported_encoding`), logged at a limited rate and skipped, and the
/// samples behind it are still served.
fn next<M: 'static + serde::de::DeserializeOwned>(sub: &Subscription<M>, c: &Counters, any: &mut bool) -> Option<M> {
    // bounded: an error that does not advance the reader (poisoned) cannot spin here
    for _ in 0..64 {
        match sub.take() {
            Ok(Some((m, _))) => {
                *any = true;
                return Some(m);
            }
            Ok(None) => return None,
            Err(e) => {
                c.reject(validate::read_error(validate::Stream::Setpoint, &e), &e);
            }
        }
    }
    None
}

impl Receiver {
    fn hand_over(&self, r: SetpointRequest, what: &str) {
        if self.setpoints.try_send(r).is_err() {
            self.stats.counters.reject(Reject::SetpointRate, &format!("{what} dropped: the control thread's setpoint queue is full"));
        }
    }

    /// Serves until `stop`.
    pub fn run(mut self) {
        let mut poll = match Poll::new() {
            Ok(p) => p,
            Err(e) => {
                tracing::error!("mio poll: {e}");
                self.stop.store(true, Ordering::SeqCst);
                return;
            }
        };
        let reg = poll.registry();
        let io = &mut self.io;
        let ok = reg.register(&mut io.sp_force, Token(2), Interest::READABLE).is_ok()
            && reg.register(&mut io.sp_pos, Token(3), Interest::READABLE).is_ok()
            && reg.register(&mut io.sp_joint, Token(4), Interest::READABLE).is_ok()
            && reg.register(&mut io.sp_hyb, Token(5), Interest::READABLE).is_ok()
            && reg.register(&mut io.rearm, Token(6), Interest::READABLE).is_ok();
        if !ok {
            tracing::error!("cannot register subscriptions with mio");
            self.stop.store(true, Ordering::SeqCst);
            return;
        }
        let mut events = Events::with_capacity(64);
        let mut log = safety::CounterLogLimiter::new(5);
        while !self.stop.load(Ordering::Relaxed) {
            if poll.poll(&mut events, Some(Duration::from_millis(100))).is_err() {
                continue;
            }
            // Drain every reader every wake-up (edge-triggered; cheap when empty).
            while self.drain_once(&mut log) {}
        }
    }

    /// One pass over every reader; whether anything was taken.
    fn drain_once(&mut self, log: &mut safety::CounterLogLimiter) -> bool {
        let mut any = false;
        let c = &self.stats.counters;
        let sc = &self.stats.stamps;
        while let Some(m) = next(&self.io.sp_force, c, &mut any) {
            let (_, r) = self.rules.get();
            if !m.data.is_finite() {
                c.reject(Reject::SetpointNonFinite, &m.data);
            } else if let Some(ramp) = admit(&r, &mut self.snap, Some(m.data), None, r.default_ramp, c, sc, log, "force setpoint") {
                tracing::info!(force = m.data, ramp_s = ramp, "force setpoint");
                self.hand_over(SetpointRequest::Force { lambda_d: m.data, ramp_time: ramp }, "force setpoint");
            }
        }
        while let Some(m) = next(&self.io.sp_pos, c, &mut any) {
            let (x, y) = (m.point.x, m.point.y);
            let (_, r) = self.rules.get();
            if !(x.is_finite() && y.is_finite() && m.point.z.is_finite()) {
                c.reject(Reject::SetpointNonFinite, &format!("{:?}", m.point));
            } else if let Some(ramp) = admit(&r, &mut self.snap, None, Some([x, y]), r.default_ramp, c, sc, log, "position setpoint") {
                tracing::info!(x, y, ramp_s = ramp, "position setpoint");
                self.hand_over(SetpointRequest::Tool { x, y, ramp_time: ramp }, "position setpoint");
            }
        }
        while let Some(m) = next(&self.io.sp_joint, c, &mut any) {
            if m.data.len() != self.n1 {
                c.reject(Reject::SetpointLength, &format!("joint setpoint has {} values, expected {} (q1: all joints but '{}')", m.data.len(), self.n1, self.q2_name));
            } else if !validate::finite(&m.data) {
                c.reject(Reject::SetpointNonFinite, &format!("{:?}", m.data));
            } else {
                let mut q1d = [0.0; arm::MAX_DOF];
                q1d[..self.n1].copy_from_slice(&m.data);
                tracing::info!(q1d = ?m.data, "joint setpoint");
                self.hand_over(SetpointRequest::Joint { q1d, ramp_time: self.rules.get().1.default_ramp }, "joint setpoint");
            }
        }
        while let Some(m) = next(&self.io.sp_hyb, c, &mut any) {
            let (x, y) = (m.position.x, m.position.y);
            let (_, r) = self.rules.get();
            if !(x.is_finite() && y.is_finite() && m.force.is_finite() && m.ramp_time.is_finite()) {
                c.reject(Reject::SetpointNonFinite, &format!("{m:?}"));
            } else {
                // ramp_time 0 = the default ramp; negative is refused (ramp-time range)
                let ramp = if m.ramp_time == 0.0 { r.default_ramp } else { m.ramp_time };
                if let Some(ramp) = admit(&r, &mut self.snap, Some(m.force), Some([x, y]), ramp, c, sc, log, "hybrid setpoint") {
                    tracing::info!(x, y, force = m.force, ramp_s = ramp, "hybrid setpoint");
                    self.hand_over(SetpointRequest::Hybrid { lambda_d: m.force, x, y, ramp_time: ramp }, "hybrid setpoint");
                }
            }
        }
        while next(&self.io.rearm, c, &mut any).is_some() {
            tracing::info!("re-arm requested (hybrid_smc/rearm)");
            self.rearm.store(true, Ordering::Relaxed);
        }
        any
    }
}
