//! The control thread: read stage (the sensor readers, the setpoint queue, the live
//! handoff, the re-arm flag) → [`control::Pipeline::update`] → write stage (the torque,
//! the snapshot, the events for the reporter), at a fixed rate against absolute
//! deadlines (phase-locked to the joint-state stream) or once per measurement
//! (lock-step). [`ControlLoop`] is that work without the DDS readers and writers, so the
//! counting-allocator test drives it.
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender};
use std::sync::Arc;
use std::time::Duration;

use control::lifecycle::{LifecycleState, Transition};
use control::{Event, Input, LiveControl, Output, Pipeline, RearmOutcome, SetpointRequest, Trigger, WrenchSample};
use ros2_client::Publisher;
use rustdds::mio1::{Events, Poll};

use super::intake::Intake;
use super::lifecycle::Record;
use crate::handoff::{Reader as HandoffReader, Writer as HandoffWriter};
use super::snapshot::{Snapshot, Stats};
use crate::msgs::Float64MultiArrayOut;
use crate::rt::{self, Ticker};
use crate::validate::{JointSample, Reject};

/// The node's per-period work around the pipeline (no DDS): what the read stage hands
/// in, what the write stage hands out.
pub struct ControlLoop {
    pub pipeline: Pipeline,
    setpoints: Option<Receiver<SetpointRequest>>,
    live: Option<HandoffReader<LiveControl>>,
    rearm_out: Option<HandoffWriter<RearmOutcome>>,
    events: Option<SyncSender<Event>>,
    stats: Arc<Stats>,
}

impl ControlLoop {
    pub fn new(pipeline: Pipeline, stats: Arc<Stats>) -> ControlLoop {
        ControlLoop { pipeline, setpoints: None, live: None, rearm_out: None, events: None, stats }
    }
    /// The statistics this loop counts into.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }
    /// Setpoint requests from the receiver (a bounded lock-free queue).
    pub fn attach_setpoints(&mut self, rx: Receiver<SetpointRequest>) {
        self.setpoints = Some(rx);
    }
    /// Run-time parameter changes (`ros2 param set`).
    pub fn attach_live(&mut self, r: HandoffReader<LiveControl>) {
        self.live = Some(r);
    }
    /// Where each re-arm outcome goes (the `~/rearm` service waits for it).
    pub fn attach_rearm_outcome(&mut self, w: HandoffWriter<RearmOutcome>) {
        self.rearm_out = Some(w);
    }
    /// Where the pipeline's events go (the reporter thread logs them).
    pub fn attach_events(&mut self, tx: SyncSender<Event>) {
        self.events = Some(tx);
    }

    /// One period: `js` / `w` the newest validated samples (`seq == 0`: none yet), `now`
    /// the monotonic clock. Allocation-free (the queues are bounded and preallocated).
    pub fn period(&mut self, now: i64, seq: u64, js: &JointSample, w: &WrenchSample, rearm: bool) -> Output {
        if let Some(rx) = &self.setpoints {
            while let Ok(r) = rx.try_recv() {
                self.pipeline.submit(r);
            }
        }
        let live = self.live.as_mut().and_then(|r| r.newer());
        let out = self.pipeline.update(&Input { now_ns: now, joint_seq: seq, joints: js, wrench: w, rearm, live });
        let (stats, rearm_out, events) = (&self.stats, &mut self.rearm_out, &self.events);
        self.pipeline.events().drain(|e| {
            match e {
                Event::Rearm(o) => {
                    if let Some(w) = rearm_out.as_mut() {
                        w.write(o);
                    }
                }
                Event::LawRefused(_) => stats.counters.count(Reject::StepError),
                Event::LiveApplied => {
                    stats.live_applied.fetch_add(1, Ordering::Relaxed);
                }
                Event::LiveRefused(_) => {
                    stats.live_refused.fetch_add(1, Ordering::Relaxed);
                }
                _ => {}
            }
            if let Some(tx) = events {
                if tx.try_send(e).is_err() {
                    stats.events_dropped.fetch_add(1, Ordering::Relaxed);
                }
            }
        });
        out
    }

    /// The write stage's result for this period's torque (`ok`: the writer took it),
    /// at `now`: to the pipeline (supervisor: counted, a run of failures latches
    /// `command_publish_failed`) and the statistics (`/diagnostics` warning).
    pub fn published(&mut self, ok: bool, now: i64) {
        if !ok {
            self.stats.publish_failures.fetch_add(1, Ordering::Relaxed);
        }
        self.pipeline.published(ok, now);
    }

    /// A re-arm request while the lifecycle is not `active`: refused (the supervisor is
    /// `stopped` or not started), answered at once.
    pub fn refuse_rearm(&mut self) {
        if let Some(w) = self.rearm_out.as_mut() {
            let state = self.pipeline.supervisor().state();
            w.write(RearmOutcome { accepted: false, already_running: false, state, refusal: Some(safety::RearmRefusal::NotArmable) });
        }
    }

    /// The snapshot of the pipeline's state (without timing).
    pub fn snapshot(&self, js: &JointSample, into: &mut Snapshot) {
        let p = &self.pipeline;
        let n = p.model().n;
        into.n = n;
        into.diag = *p.law().diagnostics();
        into.started = p.law().is_started();
        into.safety = Some(p.supervisor().status());
        into.q[..n].copy_from_slice(&js.q[..n]);
        into.tool = p.tool();
        into.target = match p.setpoint().target {
            hybrid::Target::Tool { x, y, .. } => [x, y, p.model().plane.offset],
            _ => [f64::NAN; 3],
        };
        into.lambda = p.lambda();
        into.cmd[..n].copy_from_slice(p.supervisor().last_command().tau());
        into.stamp = js.stamp;
    }
}

pub fn effective_rt_priority(rt_priority: i64, trigger: Trigger) -> i64 {
    match rt_priority {
        p if p >= 0 => p,
        _ if trigger == Trigger::Measurement => 0,
        _ => 50,
    }
}

/// Applies the `rt.*` options to the calling (control) thread; Err = refused (fatal).
/// SCHED_FIFO is tried by default (`rt.priority` 50, as ros2_control's controller
/// manager does): beside CPU-bound work a normally scheduled loop is preempted
/// mid-period (docs/BENCHMARKS.md, "Under a CPU-bound load"). Refused (no CAP_SYS_NICE,
/// no rtprio rlimit, a container) it falls back to normal scheduling with a warning,
/// unless `rt.priority_required` / `--rt-priority`. Returns what is in effect.
fn apply_rt(p: &control::Params) -> Result<String, String> {
    if !rt::set_timer_slack_1ns() {
        tracing::warn!("prctl(PR_SET_TIMERSLACK, 1) refused");
    }
    let prio = effective_rt_priority(p.rt_priority, p.trigger);
    let sched = if prio > 0 {
        match rt::set_fifo_priority(prio as i32) {
            Ok(()) => format!("SCHED_FIFO priority {prio}"),
            Err(e) if p.rt_priority_required => {
                return Err(format!("rt.priority / --rt-priority {prio}: SCHED_FIFO refused: {e}"))
            }
            Err(e) => {
                tracing::warn!(
                    "rt.priority {prio}: SCHED_FIFO refused ({e}); running with normal scheduling. Allow it (CAP_SYS_NICE, \
                     `ulimit -r`, docker `--cap-add SYS_NICE`) for a loop that keeps its period beside other work, \
                     or set rt.priority:=0 to silence this"
                );
                format!("normal scheduling (SCHED_FIFO {prio} refused: {e})")
            }
        }
    } else {
        "normal scheduling (SCHED_OTHER)".to_string()
    };
    let cpus: Vec<usize> = if !p.cpu_affinity.is_empty() {
        rt::parse_cpu_list(&p.cpu_affinity).map_err(|e| format!("rt.cpu_affinity: {e}"))?
    } else if p.cpu >= 0 {
        vec![p.cpu as usize]
    } else {
        vec![]
    };
    let aff = if cpus.is_empty() {
        "no CPU pinning".to_string()
    } else {
        rt::set_affinity(&cpus).map_err(|e| format!("rt.cpu_affinity / --cpu-affinity {cpus:?}: sched_setaffinity refused: {e}"))?;
        format!("pinned to CPUs {cpus:?}")
    };
    let mem = if p.lock_memory { "memory locked (mlockall)" } else { "memory not locked" };
    tracing::info!("real-time options in effect for the control thread: {sched}; {aff}; {mem}");
    Ok(sched)
}

/// Everything the control thread owns.
pub struct ControlThread {
    pub lp: ControlLoop,
    pub p: control::Params,
    pub cmd_pub: Publisher<Float64MultiArrayOut>,
    pub stop: Arc<AtomicBool>,
    pub stats: Arc<Stats>,
    pub intake: Intake,
    /// The snapshot for the reporter and for the setpoint receiver.
    pub snaps: (HandoffWriter<Snapshot>, HandoffWriter<Snapshot>),
    pub rearm: Arc<AtomicBool>,
    /// Transitions carried out (for the lifecycle services' events and answers).
    pub lifecycle: SyncSender<Record>,
    /// `lifecycle.autostart`: configure and activate at start.
    pub autostart: bool,
}

/// Carries out lifecycle transition `t` on the pipeline (`control::lifecycle`): configure
/// marks the configuration (validated and built at process start) as in use; activate
/// restarts the supervisor from `inactive`; deactivate (and shutdown from active) sends the
/// `safety.shutdown` command once — if this node ever commanded the arm — and then
/// nothing; cleanup forgets the setpoints and the first start; shutdown stops the loop
/// (the process exits).
fn carry_out(t: Transition, lp: &mut ControlLoop, cmd_pub: &Publisher<Float64MultiArrayOut>, out: &mut Float64MultiArrayOut, published_any: bool, stop: &AtomicBool) {
    match t {
        Transition::Configure | Transition::UnconfiguredShutdown | Transition::InactiveShutdown => {}
        Transition::Activate => lp.pipeline.activate(),
        Transition::Cleanup => lp.pipeline.cleanup(),
        Transition::Deactivate | Transition::ActiveShutdown => {
            let c = lp.pipeline.deactivate();
            if c.publish && published_any {
                out.data.set(c.tau());
                if let Err(e) = cmd_pub.publish(*out) {
                    // a transition, not the periodic path: logged here
                    tracing::error!(tau = ?c.tau(), "lifecycle {}: shutdown command NOT published: {e:?}", t.label());
                }
            }
        }
    }
    if matches!(t, Transition::UnconfiguredShutdown | Transition::InactiveShutdown | Transition::ActiveShutdown) {
        stop.store(true, Ordering::SeqCst);
    }
}

impl ControlThread {
    /// Runs until `stop`, then sends the shutdown command.
    pub fn run(self) -> Result<(), String> {
        let ControlThread { mut lp, p, cmd_pub, stop, stats, mut intake, mut snaps, rearm, lifecycle, autostart } = self;
        // this thread's (rate-limited) warnings go to stderr only: /rosout's queue is fed
        // by formatting, which allocates
        crate::rosout::exclude_this_thread();
        let _ = stats.scheduling.set(apply_rt(&p)?);
        let n = lp.pipeline.model().n;
        let period_ns = (1e9 / p.rate_hz).round() as i64;
        let lockstep = p.trigger == Trigger::Measurement;
        // lock-step: wake at least every half watchdog age so a dead publisher is seen
        let wait_timeout = Duration::from_nanos(((p.max_age * 0.5 * 1e9) as u64).clamp(1_000_000, 100_000_000));
        let mut ticker = Ticker::new(period_ns, rt::now_ns());
        let lead_ns = ((p.phase_lead * 1e9) as i64).min(period_ns / 4);
        let mut phase = (p.phase_lock && !lockstep).then(|| rt::PhaseLock::new(period_ns, lead_ns, period_ns / 100));
        let mut polls = (Poll::new().map_err(|e| format!("mio poll: {e}"))?, Poll::new().map_err(|e| format!("mio poll: {e}"))?);
        let mut events = Events::with_capacity(8);
        if lockstep {
            intake.register(&polls.0, &polls.1).map_err(|e| format!("cannot register the joint_states / wrench readers with mio: {e}"))?;
        }
        let mut out = Float64MultiArrayOut::default();
        let mut last_seq = 0u64;
        let mut snap = Snapshot { n, ..Default::default() };
        let state_every = if p.state_rate > 0.0 { ((p.rate_hz / p.state_rate).round() as u64).max(1) } else { u64::MAX };
        let state_every_ns = if p.state_rate > 0.0 { (1e9 / p.state_rate) as i64 } else { i64::MAX };
        let mut last_snap_ns = 0i64;
        let mut k: u64 = 0;
        let mut published_any = false;
        let mut life = LifecycleState::Unconfigured;
        let transition = |t: Transition, lp: &mut ControlLoop, out: &mut Float64MultiArrayOut, published_any: bool, life: &mut LifecycleState| {
            carry_out(t, lp, &cmd_pub, out, published_any, &stop);
            *life = t.path().2;
            stats.lifecycle.current.store(life.id(), Ordering::Release);
            let _ = lifecycle.try_send(Record::Done(t));
        };
        if autostart {
            transition(Transition::Configure, &mut lp, &mut out, false, &mut life);
            transition(Transition::Activate, &mut lp, &mut out, false, &mut life);
        }
        while !stop.load(Ordering::Relaxed) {
            // read stage
            let (wake_ns, late_ns) = if lockstep {
                intake.wait_newer(&mut polls, &mut events, last_seq, wait_timeout);
                last_seq = intake.joint.0;
                (rt::now_ns(), 0)
            } else {
                let (deadline, late) = ticker.wait();
                stats.overruns.store(ticker.overruns, Ordering::Relaxed);
                stats.lateness.record(late);
                if intake.drain() {
                    if let Some(pl) = phase.as_mut() {
                        pl.observe(intake.joint.1.arrival_ns);
                    }
                }
                (deadline + late, late)
            };
            let (seq, js) = intake.joint;
            let (_, w) = intake.wrench;
            let now = rt::now_ns();
            let rq = rearm.swap(false, Ordering::Relaxed);
            // lifecycle transition requested by `~/change_state` (taken once, carried out here)
            let req = stats.lifecycle.request.swap(0, Ordering::AcqRel);
            if req != 0 {
                match Transition::requested(life, req, "") {
                    Ok(t) => transition(t, &mut lp, &mut out, published_any, &mut life),
                    Err(_) => {
                        let _ = lifecycle.try_send(Record::Refused(req));
                    }
                }
            }
            // update (only while active: otherwise nothing is published)
            let active = life == LifecycleState::Active;
            let mut stepped = false;
            if active {
                let per = lp.period(now, seq, &js, &w, rq);
                stepped = per.stepped;
                // write stage
                if per.publish {
                    out.data.set(per.command.tau());
                    // a refused or timed-out write is the controller's business: the drive
                    // is not getting the torque (counted, warned, a run of them latches
                    // command_publish_failed)
                    let ok = cmd_pub.publish(out).is_ok();
                    lp.published(ok, rt::now_ns());
                    published_any |= ok;
                }
            } else if rq {
                lp.refuse_rearm();
            }
            let done = rt::now_ns();
            let compute = done - wake_ns.min(now);
            if let Some(pl) = phase.as_ref() {
                // slew the next deadline toward expected arrival + lead (no-op when not locked)
                ticker.shift(pl.correction(ticker.next_deadline(), done));
                let on = pl.active(done);
                stats.phase_locked.store(on, Ordering::Relaxed);
                stats.phase_error_ns.store(if on { pl.error_ns(ticker.next_deadline()) } else { 0 }, Ordering::Relaxed);
            }
            if stepped {
                stats.compute.record(compute);
                stats.age.record(done - js.arrival_ns);
                k += 1;
                stats.steps.store(k, Ordering::Relaxed);
            }
            // state snapshot: every state_every steps while running, by time otherwise
            let due = if stepped { k.is_multiple_of(state_every) } else { done - last_snap_ns >= state_every_ns };
            if due && (seq != 0 || done - last_snap_ns >= state_every_ns) {
                last_snap_ns = done;
                lp.snapshot(&js, &mut snap);
                snap.lateness_ns = late_ns;
                snap.compute_ns = compute;
                snap.age_ns = if seq != 0 { done - js.arrival_ns } else { 0 };
                snaps.0.write(snap);
                snaps.1.write(snap);
            }
        }
        // SIGINT/SIGTERM: the supervisor's final command (unless a lifecycle transition
        // out of `active` sent it already), then a clean exit
        let c = lp.pipeline.shutdown();
        if life == LifecycleState::Active && c.publish && published_any {
            out.data.set(c.tau());
            match cmd_pub.publish(out) {
                Ok(()) => tracing::info!(tau = ?c.tau(), source = ?c.source, "final shutdown command published"),
                Err(e) => tracing::error!(tau = ?c.tau(), source = ?c.source, "final shutdown command NOT published: {e:?}"),
            }
            // let the reliable writer hand the sample out before the participant goes away
            std::thread::sleep(Duration::from_millis(100));
        }
        snap.safety = Some(lp.pipeline.supervisor().status());
        snaps.0.write(snap);
        snaps.1.write(snap);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rt_priority_auto_is_fifo_50_on_the_timer_only() {
        assert_eq!(effective_rt_priority(-1, Trigger::Timer), 50);
        assert_eq!(effective_rt_priority(-1, Trigger::Measurement), 0);
        assert_eq!(effective_rt_priority(70, Trigger::Measurement), 70);
        assert_eq!(effective_rt_priority(0, Trigger::Timer), 0);
    }
}
