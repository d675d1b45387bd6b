//! The controller's per-period work on the control thread (`node::controller::ControlLoop`:
//! the read stage's queues, `control::Pipeline::update` — FK for λ, the safety
//! supervisor, the law, the clamps — and the write stage's events) allocates nothing,
//! with a tracing subscriber installed, on the nominal path and on every rejection /
//! fault path: no new sample, stale data (watchdog), refused re-arm, accepted re-arm
//! (bumpless law restart), a setpoint whose ramp is stretched to the rate limits, gains
//! and limits changed at run time (`ros2 param set`), NaN input, velocity limit, and the
//! shutdown command — and the answer to the `~/rearm` service (the outcome put into its
//! mailbox). A counting global allocator around each call.
use std::sync::Arc;

use node::controller::{self, ControlLoop, Stats, WrenchSample};
use node::validate::JointSample;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

use alloc_count::allocations;

const MS: i64 = 1_000_000;

struct Rig {
    lp: ControlLoop,
    rearm_out: node::handoff::Reader<control::RearmOutcome>,
    live: node::handoff::Writer<control::LiveControl>,
    sp_tx: std::sync::mpsc::SyncSender<control::SetpointRequest>,
    events: std::sync::mpsc::Receiver<control::Event>,
    cfg: control::Config,
    js: JointSample,
    w: WrenchSample,
    seq: u64,
    now: i64,
    t: f64,
}

impl Rig {
    fn lp_stats(&self) -> &Stats {
        self.lp.stats()
    }
    fn new() -> Rig {
        // a tracing subscriber is installed: a log line from the control thread would
        // allocate (formatting) and show here
        let _ = tracing_subscriber::fmt().with_max_level(tracing::Level::TRACE).with_writer(std::io::sink).try_init();
        let urdf = format!("{}/../../config/arm4dof.urdf", env!("CARGO_MANIFEST_DIR"));
        let args: Vec<String> = ["--ros-args", "-p", &format!("urdf:={urdf}")].iter().map(|s| s.to_string()).collect();
        let c = controller::configure(&args).unwrap_or_else(|(m, _)| panic!("{m}"));
        let (_, pipeline) = control::build(&c.values, c.urdf.clone()).unwrap();
        let mut lp = ControlLoop::new(pipeline, Arc::new(Stats::default()));
        let (rearm_w, rearm_out) = node::handoff::channel(control::RearmOutcome::default());
        lp.attach_rearm_outcome(rearm_w);
        let (live, live_r) = node::handoff::channel(c.cfg.live());
        lp.attach_live(live_r);
        let (sp_tx, sp_rx) = std::sync::mpsc::sync_channel(controller::QUEUE);
        lp.attach_setpoints(sp_rx);
        let (ev_tx, events) = std::sync::mpsc::sync_channel(controller::QUEUE);
        lp.attach_events(ev_tx);
        let mut js = JointSample { n: 4, ..Default::default() };
        js.q[..4].copy_from_slice(&[0.0, -0.5, 1.6, -0.1]);
        js.has_effort = true;
        js.effort[..4].copy_from_slice(&[0.0, -20.0, -5.0, -0.3]);
        Rig {
            lp,
            rearm_out,
            live,
            sp_tx,
            events,
            cfg: c.cfg,
            js,
            w: WrenchSample { stamp: 0.0, arrival_ns: 0, force: [0.0, 0.0, -10.0] },
            seq: 0,
            now: 1_000 * MS,
            t: 0.0,
        }
    }
    /// One period; `fresh`: a new sample arrived just now.
    fn period(&mut self, fresh: bool, rearm: bool) -> (usize, safety::State, bool) {
        self.now += MS;
        if fresh {
            self.t += 0.001;
            self.seq += 1;
            self.js.stamp = self.t;
            self.js.arrival_ns = self.now;
            self.w.stamp = self.t;
            self.w.arrival_ns = self.now;
        }
        let (lp, js, w, seq, now) = (&mut self.lp, &self.js, &self.w, self.seq, self.now);
        let (n, per) = allocations(|| lp.period(now, seq, js, w, rearm));
        // the reporter's side of the event queue (another thread in the node)
        while self.events.try_recv().is_ok() {}
        let c = per.command;
        assert!(c.tau().iter().all(|x| x.is_finite()), "non-finite command {:?}", c.tau());
        (n, per.decision.state, per.publish)
    }
}

#[test]
fn control_period_allocates_nothing_on_any_path() {
    let mut r = Rig::new();
    let mut total = 0;
    // nominal: start (bumpless), then stepping
    for _ in 0..50 {
        let (n, st, publish) = r.period(true, false);
        total += n;
        assert_eq!(st, safety::State::Running);
        assert!(publish);
    }
    // a force step (ramp 0) is adopted with its ramp stretched to the force-rate limit
    let from = r.lp.pipeline.law().diagnostics().lambda_d;
    r.sp_tx.send(control::SetpointRequest::Force { lambda_d: 60.0, ramp_time: 0.0 }).unwrap();
    let stretched0 = r.lp.pipeline.supervisor().counters().get(safety::Counter::SetpointRampStretched);
    let (n, st, _) = r.period(true, false);
    total += n;
    assert_eq!(st, safety::State::Running);
    let want = safety::QUINTIC_PEAK * (60.0 - from) / 500.0;
    assert!((r.lp.pipeline.setpoint().ramp_time - want).abs() < 1e-9, "ramp {} (want {want})", r.lp.pipeline.setpoint().ramp_time);
    assert_eq!(r.lp.pipeline.supervisor().counters().get(safety::Counter::SetpointRampStretched), stretched0 + 1);
    // `ros2 param set` of gains and ramp-rate limits: applied between two steps
    let mut lc = r.cfg.live();
    lc.gains.k2 = 20.0;
    lc.gains.wm[0] = 45.0;
    lc.gains.c[2] = 6.0;
    lc.sp_rate.max_force_rate = 50.0;
    r.live.write(lc);
    let (n, st, _) = r.period(true, false);
    total += n;
    assert_eq!(st, safety::State::Running);
    assert_eq!(r.lp.pipeline.law().live_gains(), lc.gains);
    let stats = |r: &Rig| (r.lp_stats().live_applied.load(std::sync::atomic::Ordering::Relaxed), r.lp_stats().live_refused.load(std::sync::atomic::Ordering::Relaxed));
    assert_eq!(stats(&r).0, 1);
    let mut bad = lc;
    bad.gains.beta[1] = 1.0; // outside Algorithm 1's [0.5, 1): the law refuses, nothing changes
    r.live.write(bad);
    let (n, _, _) = r.period(true, false);
    total += n;
    assert_eq!(r.lp.pipeline.law().live_gains(), lc.gains);
    assert_eq!(stats(&r).1, 1);
    // timer faster than the sensor: no new sample → nothing to publish
    let (n, st, publish) = r.period(false, false);
    total += n;
    assert_eq!(st, safety::State::Running);
    assert!(!publish);
    // watchdog: no data for 100 periods → faulted, hold torque keeps flowing
    let mut faulted = false;
    for _ in 0..100 {
        let (n, st, publish) = r.period(false, false);
        total += n;
        if let safety::State::Faulted(f) = st {
            assert_eq!(f, safety::Fault::JointStatesStale);
            assert!(publish, "the reaction's torque is published while faulted");
            faulted = true;
        }
    }
    assert!(faulted, "stale data must latch the fault");
    // re-arm refused while stale
    let (n, st, _) = r.period(false, true);
    total += n;
    assert!(matches!(st, safety::State::Faulted(_)));
    assert_eq!(r.lp.pipeline.supervisor().last_refusal(), Some(safety::RearmRefusal::JointStatesStale));
    let o = r.rearm_out.newer().expect("one outcome per re-arm request");
    assert!(r.rearm_out.newer().is_none(), "exactly one outcome per re-arm request");
    assert!(!o.accepted && o.refusal == Some(safety::RearmRefusal::JointStatesStale), "{o:?}");
    assert!(!controller::rearm_response(&o, &[]).0);
    // fresh data alone: no silent resume; valid input is not counted as rejected
    // while latched (issue 11: `rejected.*` counts refused input only)
    let rejected = r.lp_stats().counters.total();
    for _ in 0..10 {
        let (n, st, _) = r.period(true, false);
        total += n;
        assert!(matches!(st, safety::State::Faulted(_)));
    }
    assert_eq!(r.lp_stats().counters.total(), rejected, "valid samples counted as rejected while faulted");
    // re-arm with fresh data → running, law restarted
    let (n, st, _) = r.period(true, true);
    total += n;
    assert_eq!(st, safety::State::Running);
    let o = r.rearm_out.newer().expect("the outcome of the second request");
    assert!(o.accepted && !o.already_running && o.refusal.is_none(), "{o:?}");
    // a second request while running: accepted as "already running"
    let (n, _, _) = r.period(true, true);
    total += n;
    let o = r.rearm_out.newer().expect("the outcome of the third request");
    assert!(o.accepted && o.already_running, "{o:?}");
    for _ in 0..20 {
        let (n, _, _) = r.period(true, false);
        total += n;
    }
    // NaN sample (the receiver rejects these; the supervisor is the second line)
    r.js.q[1] = f64::NAN;
    for _ in 0..5 {
        let (n, _, _) = r.period(true, false);
        total += n;
    }
    // the law refuses NaN → after limits.law_failures_to_fault periods: law_failure (hold)
    assert_eq!(r.lp.pipeline.supervisor().state(), safety::State::Faulted(safety::Fault::LawFailure));
    r.js.q[1] = -0.5;
    let (n, st, _) = r.period(true, true);
    total += n;
    assert_eq!(st, safety::State::Running);
    // velocity limit → faulted (hold)
    r.js.v[0] = 100.0;
    let (n, st, publish) = r.period(true, false);
    total += n;
    assert!(matches!(st, safety::State::Faulted(safety::Fault::VelocityLimit { .. })), "{st:?}");
    assert!(publish);
    r.js.v[0] = 0.0;
    for _ in 0..5 {
        let (n, _, _) = r.period(true, false);
        total += n;
    }
    // the write stage's failures (issue 11): counted, then command_publish_failed (hold)
    let (n, st, _) = r.period(true, true);
    total += n;
    assert_eq!(st, safety::State::Running);
    let mut st = st;
    for _ in 0..60 {
        let (n, s, _) = r.period(true, false);
        st = s;
        total += n;
        let now = r.now;
        let (n, _) = allocations(|| r.lp.published(false, now));
        total += n;
    }
    assert_eq!(st, safety::State::Faulted(safety::Fault::CommandPublishFailed), "{st:?}");
    assert_eq!(r.lp_stats().publish_failures.load(std::sync::atomic::Ordering::Relaxed), 60);
    assert_eq!(r.lp.pipeline.supervisor().counters().get(safety::Counter::PublishFailures), 60);
    let (n, _) = allocations(|| r.lp.pipeline.shutdown());
    total += n;
    assert_eq!(total, 0, "the control period allocated {total} times");
    assert!(r.lp.pipeline.supervisor().counters().get(safety::Counter::JointInputInvalid) > 0);
}

/// The lifecycle transitions the control thread carries out (`control::lifecycle`):
/// deactivate sends the `safety.shutdown` command (gravity by default) and stops the
/// supervisor; activate starts it over (fresh data → running again with `auto_arm`,
/// the law restarted); cleanup forgets a setpoint received. None of them allocates.
#[test]
fn lifecycle_transitions_allocate_nothing_and_restart_the_supervisor() {
    let mut r = Rig::new();
    for _ in 0..30 {
        assert_eq!(r.period(true, false).1, safety::State::Running);
    }
    r.sp_tx.send(control::SetpointRequest::Force { lambda_d: 20.0, ramp_time: 0.5 }).unwrap();
    r.period(true, false);
    assert_eq!(r.lp.pipeline.setpoint().lambda_d, 20.0);
    let (n, c) = allocations(|| r.lp.pipeline.deactivate());
    assert_eq!(n, 0, "deactivate allocated");
    assert!(c.publish);
    assert_eq!(c.source, safety::Source::Shutdown);
    assert_eq!(r.lp.pipeline.supervisor().state(), safety::State::Stopped);
    let (n, ()) = allocations(|| r.lp.pipeline.cleanup());
    assert_eq!(n, 0, "cleanup allocated");
    assert_eq!(r.lp.pipeline.setpoint().lambda_d, 10.0, "cleanup forgets the setpoint received");
    let (n, ()) = allocations(|| r.lp.pipeline.activate());
    assert_eq!(n, 0, "activate allocated");
    assert_eq!(r.lp.pipeline.supervisor().state(), safety::State::Inactive);
    let mut total = 0;
    let mut running = 0;
    for _ in 0..30 {
        let (n, st, _) = r.period(true, false);
        total += n;
        running += (st == safety::State::Running) as usize;
    }
    assert_eq!(total, 0, "periods after re-activation allocated");
    assert!(running >= 29, "not running again after activate ({running}/30)");
    assert!(r.lp.pipeline.law().is_started());
}
