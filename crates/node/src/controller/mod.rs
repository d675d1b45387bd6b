//! `hybrid-smc controller`: the ROS 2 node `hybrid_smc_controller`. It moves bytes into
//! the deployed tick (`control::Pipeline`, the same code `hybrid-smc simulate` runs)
//! and out of it; it holds no control logic of its own.
//!
//! Threads (files):
//! - control (`tick.rs`): read stage (joint states and wrench straight from the readers,
//!   `intake.rs`; setpoint requests, live gains, re-arm) → `Pipeline::update` → write
//!   stage (torque, snapshot, events), at a fixed rate against absolute deadlines,
//!   phase-locked to the joint-state stream, or one step per measurement with
//!   `trigger:=measurement`. It never takes a lock across I/O, and the tick allocates
//!   nothing; RustDDS allocates inside the take of the samples and the write of the
//!   torque.
//! - ros-receive (`receiver.rs`): setpoint and re-arm topics → checked → a bounded
//!   lock-free queue of setpoint requests to the control thread;
//! - ros-report (`reporter.rs`): `/hybrid_smc/state`, `/diagnostics`, the log lines of
//!   the control thread's events;
//! - ros-rearm (the `~/rearm` service), ros-params (the parameter services, `live.rs`
//!   hands accepted changes over), ros-lifecycle (the `lifecycle_msgs` services and
//!   `~/transition_event`, `lifecycle.rs`; the control thread carries the transitions
//!   out), ros-spinner.
//!
//! Configuration: `configure.rs` (command line and the parameter table of crate
//! `control`). Wrench frame and λ: see `control::pipeline`.
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

pub use control::NODE_NAME;
use control::RearmOutcome;
use ros2_client::Publisher;

use crate::dds::{self, Mailbox};
use crate::handoff::{self, Reader};
use crate::msgs::{self, ControllerState, DiagnosticArray, Float64MultiArrayOut};
use crate::params;
use crate::qos;
use crate::rt;

pub mod configure;
pub mod intake;
pub mod lifecycle;
pub mod live;
pub mod receiver;
pub mod reporter;
pub mod snapshot;
pub mod tick;

pub use configure::{configure, configure_args, load_model, ControllerArgs, Configured};
pub(crate) use configure::fqn;
pub use intake::{Intake, WrenchSample};
pub use snapshot::{phase_of, rearm_response, SetpointRules, Snapshot, Stats};
pub use tick::{effective_rt_priority, ControlLoop};

/// Capacity of the setpoint-request queue to the control thread and of the event queue
/// from it (bounded, preallocated: neither side allocates or blocks).
pub const QUEUE: usize = 64;

pub fn controller_main(args: ControllerArgs) -> ExitCode {
    rt::set_default_thread_stack();
    crate::init_logging();
    let c = match configure_args(&args) {
        Ok(x) => x,
        Err((msg, code)) => {
            if code == 0 {
                use std::io::Write;
                let _ = writeln!(std::io::stdout(), "{msg}");
            } else {
                eprintln!("hybrid-smc controller: {msg}");
            }
            return ExitCode::from(code);
        }
    };
    match run(c) {
        Ok(()) => ExitCode::SUCCESS,
        Err((msg, code)) => {
            eprintln!("hybrid-smc controller: {msg}");
            ExitCode::from(code)
        }
    }
}

/// One `~/rearm` request (std_srvs/srv/Trigger, served by `crate::trigger_service` in
/// both request layouts): raises the same flag as the `hybrid_smc/rearm` topic, then
/// waits until the control thread has decided it and answers with the actual outcome.
fn rearm_answer(flag: &AtomicBool, out: &mut Reader<RearmOutcome>, names: &[String], answer_within: Duration) -> (bool, String) {
    let _ = out.newer(); // an outcome of an earlier request (the topic's) is not this one's
    flag.store(true, Ordering::Relaxed);
    match out.wait_newer(answer_within, Duration::from_millis(1)) {
        None => (false, format!("no answer from the control thread within {:.1} s", answer_within.as_secs_f64())),
        Some(o) => rearm_response(&o, names),
    }
}

fn run(c: Configured) -> Result<(), (String, u8)> {
    let Configured { ra, values, cfg, urdf } = c;
    let p = cfg.params.clone();
    let (_, pipeline) = control::build(&values, urdf.clone()).map_err(|e| (e, 2))?;
    let names: Vec<String> = urdf.joint_names().to_vec();
    tracing::info!(
        reaction = %p.reaction, max_age_s = p.max_age, check_wrench = p.check_wrench, auto_arm = p.auto_arm,
        contact = p.contact_enabled, joint_limits = p.check_joint_limits, shutdown = %p.shutdown,
        tau_max = ?pipeline.supervisor().tau_max(), "safety supervisor configured"
    );
    let stats = Arc::new(Stats::default());
    let mut lp = ControlLoop::new(pipeline, stats.clone());
    let (rearm_w, mut rearm_r) = handoff::channel(RearmOutcome::default());
    lp.attach_rearm_outcome(rearm_w);
    let (sp_tx, sp_rx) = std::sync::mpsc::sync_channel(QUEUE);
    lp.attach_setpoints(sp_rx);
    let (ev_tx, ev_rx) = std::sync::mpsc::sync_channel(QUEUE);
    lp.attach_events(ev_tx);
    if p.lock_memory {
        rt::lock_memory().map_err(|e| (format!("rt.lock_memory: mlockall refused: {e}"), 2))?;
        tracing::info!("memory locked (mlockall)");
    }
    let name = ra.node_name(NODE_NAME).to_string();
    let rules_box = Arc::new(Mailbox::new(live::setpoint_rules(&cfg)));
    let (live_w, live_r) = handoff::channel(cfg.live());
    lp.attach_live(live_r);
    let controller_live: Arc<dyn params::LiveParams> = Arc::new(live::ControllerLive::new(values.clone(), cfg.clone(), urdf.clone(), rules_box.clone(), live_w));
    let rules = params::ParamRules::new(control::TABLE, &values, Some(controller_live));
    let (ctx, mut node) = dds::open_node(&ra, NODE_NAME, rules.node_options()).map_err(|e| (e, 1))?;
    let t = |n: &str| ra.resolve_topic(&name, n);
    let e = |x: String| (x, 1u8);
    macro_rules! sub {
        ($T:ty, $topic:expr, $pkg:expr, $ty:expr, $q:expr, $key:expr, $max:expr) => {{
            let full = t($topic);
            dds::limit_sample_size(&full, $key, $max);
            let tp = dds::topic(&node, &full, $pkg, $ty, &$q).map_err(e)?;
            node.create_subscription::<$T>(&tp, Some($q)).map_err(|x| e(format!("subscribe {full}: {x:?}")))?
        }};
    }
    macro_rules! publ {
        ($T:ty, $topic:expr, $pkg:expr, $ty:expr, $q:expr) => {{
            let full = t($topic);
            let tp = dds::topic(&node, &full, $pkg, $ty, &$q).map_err(e)?;
            node.create_publisher::<$T>(&tp, Some($q)).map_err(|x| e(format!("publish {full}: {x:?}")))?
        }};
    }
    let js_sub = sub!(msgs::JointState, "joint_states", "sensor_msgs", "JointState", qos::SENSOR_READER, "joint_states", dds::JOINT_STATE_MAX_BYTES);
    let wr_sub = sub!(msgs::WrenchStamped, "wrench", "geometry_msgs", "WrenchStamped", qos::SENSOR_READER, "wrench", dds::WRENCH_MAX_BYTES);
    let io = receiver::Io {
        sp_force: sub!(msgs::Float64, "hybrid_smc/force_setpoint", "std_msgs", "Float64", qos::SETPOINT_READER, "force_setpoint", dds::SMALL_MAX_BYTES),
        sp_pos: sub!(msgs::PointStamped, "hybrid_smc/position_setpoint", "geometry_msgs", "PointStamped", qos::SETPOINT_READER, "position_setpoint", dds::SMALL_MAX_BYTES),
        sp_joint: sub!(msgs::Float64MultiArray, "hybrid_smc/joint_setpoint", "std_msgs", "Float64MultiArray", qos::SETPOINT_READER, "joint_setpoint", dds::SMALL_MAX_BYTES),
        sp_hyb: sub!(msgs::HybridSetpoint, "hybrid_smc/setpoint", "hybrid_smc_msgs", "HybridSetpoint", qos::SETPOINT_READER, "setpoint", dds::SMALL_MAX_BYTES),
        rearm: sub!(msgs::Empty, "hybrid_smc/rearm", "std_msgs", "Empty", qos::SETPOINT_READER, "rearm", dds::SMALL_MAX_BYTES),
    };
    let cmd_pub: Publisher<Float64MultiArrayOut> = publ!(Float64MultiArrayOut, "effort_controller/commands", "std_msgs", "Float64MultiArray", qos::RELIABLE10);
    let state_pub: Publisher<ControllerState> = publ!(ControllerState, "hybrid_smc/state", "hybrid_smc_msgs", "ControllerState", qos::RELIABLE10);
    let diag_pub: Publisher<DiagnosticArray> = publ!(DiagnosticArray, "/diagnostics", "diagnostic_msgs", "DiagnosticArray", qos::RELIABLE10);
    let rearm_server = crate::trigger_service::TriggerServer::new(&ctx, &mut node, &t("~/rearm")).map_err(e)?;
    let param_services = crate::param_service::ParamServices::new(&ctx, &mut node, &fqn(&ra, NODE_NAME), rules).map_err(e)?;
    let lifecycle_services = lifecycle::LifecycleServices::new(&ctx, &mut node, &fqn(&ra, NODE_NAME), stats.clone()).map_err(e)?;
    let (life_tx, life_rx) = std::sync::mpsc::sync_channel(QUEUE);

    // logs on /rosout from here on (rosout thread; never from the control thread)
    let rosout = crate::rosout::start(node.logging_handle(), &fqn(&ra, NODE_NAME)).map_err(e)?;
    let stop = dds::stop_flag();
    let spinner = dds::spawn_spinner(&mut node, stop.clone()).map_err(e)?;
    // shared with the parameter services' thread (get/set through ros2-client's store)
    let node = Arc::new(node);
    let param_thread = param_services.spawn(node.clone(), stop.clone()).map_err(e)?;
    let life_thread = lifecycle_services.spawn(life_rx, stop.clone()).map_err(e)?;

    let intake = Intake::new(js_sub, wr_sub, names.clone(), &p, stats.clone());
    let (snap_rep_w, snap_rep_r) = handoff::channel(Snapshot::default());
    let (snap_rx_w, snap_rx_r) = handoff::channel(Snapshot::default());
    let rearm_flag = Arc::new(AtomicBool::new(false));
    tracing::info!(
        node = %fqn(&ra, NODE_NAME), rate_hz = p.rate_hz, trigger = %p.trigger, domain = dds::domain_id().unwrap_or(0),
        joints = ?names, "controller configured"
    );
    let q2 = cfg.law.q2_index().unwrap_or(0);
    let rx = receiver::Receiver {
        io,
        n1: names.len() - 1,
        q2_name: names[q2].clone(),
        stop: stop.clone(),
        stats: stats.clone(),
        setpoints: sp_tx,
        rearm: rearm_flag.clone(),
        rules: rules_box,
        snap: snap_rx_r,
    };
    let rx = std::thread::Builder::new().name("ros-receive".into()).spawn(move || rx.run()).map_err(|x| e(x.to_string()))?;
    let srv = {
        let (stop, rf) = (stop.clone(), rearm_flag.clone());
        let names = names.clone();
        rearm_server.spawn("ros-rearm", stop, move || rearm_answer(&rf, &mut rearm_r, &names, Duration::from_secs(1))).map_err(e)?
    };
    let rep = {
        let (stop, stats, snap) = (stop.clone(), stats.clone(), snap_rep_r);
        let p = p.clone();
        let n1 = names.len() - 1;
        std::thread::Builder::new()
            .name("ros-report".into())
            .spawn(move || reporter::reporter(state_pub, diag_pub, p, n1, stop, stats, snap, ev_rx))
            .map_err(|x| e(x.to_string()))?
    };
    let ctl = tick::ControlThread {
        lp,
        p: p.clone(),
        cmd_pub,
        stop: stop.clone(),
        stats: stats.clone(),
        intake,
        snaps: (snap_rep_w, snap_rx_w),
        rearm: rearm_flag,
        lifecycle: life_tx,
        autostart: p.lifecycle_autostart,
    };
    let ctl_thread = std::thread::Builder::new().name("control".into()).spawn(move || ctl.run()).map_err(|x| e(x.to_string()))?;
    let ctl_result = ctl_thread.join().unwrap_or(Err("control thread panicked".into()));
    if stats.lifecycle.state() == control::LifecycleState::Finalized {
        // `ros2 lifecycle set … shutdown`: let ros-lifecycle send its reply (and the reliable
        // writer repair it) before the participant goes away; without this wait the
        // rmw_fastrtps client never got it
        std::thread::sleep(Duration::from_millis(500));
    }
    stop.store(true, Ordering::SeqCst);
    let _ = rx.join();
    let _ = srv.join();
    let _ = param_thread.join();
    let _ = life_thread.join();
    let _ = rep.join();
    let _ = spinner.join();
    let tot = stats.lateness.total();
    tracing::info!(
        steps = stats.steps.load(Ordering::Relaxed),
        overruns = stats.overruns.load(Ordering::Relaxed),
        lateness_p50_us = tot.p50_us, lateness_p99_us = tot.p99_us, rejected = stats.counters.total(),
        "controller stopped"
    );
    drop(rosout); // its writer before the node
    if let Ok(path) = std::env::var("HYBRID_SMC_BENCH_REPORT") {
        write_bench_report(&path, &stats);
    }
    ctl_result.map_err(|m| (m, 1))
}

/// The figures `crates/node/benches/ros_bench.sh` reads (`HYBRID_SMC_BENCH_REPORT`).
fn write_bench_report(path: &str, stats: &Stats) {
    let tot = stats.lateness.total();
    let (rss, cpu) = rt::rss_and_cpu();
    let c = stats.compute.total();
    let a = stats.age.total();
    let (jt, jh) = (stats.js_transit.total(), stats.js_handoff.total());
    // Samples our writers sent from the writing thread vs via RustDDS's event
    // loop (the vendored patch, vendor/rustdds/HYBRID_SMC_PATCH.md).
    let (fast, slow) = rustdds::fast_send_stats();
    let s = format!(
        "{{\"steps\": {}, \"overruns\": {}, \"lateness_us\": {{\"p50\": {}, \"p99\": {}, \"max\": {}}}, \"compute_us\": {{\"p50\": {}, \"p99\": {}, \"max\": {}}}, \"age_us\": {{\"p50\": {}, \"p99\": {}, \"max\": {}}}, \"rss_mb\": {:.1}, \"cpu_s\": {:.3}, \"rejected\": {}, \"phase_locked\": {}, \"phase_error_us\": {:.1}, \"js_write_to_receive_us\": {{\"p50\": {}, \"p99\": {}}}, \"js_receive_to_take_us\": {{\"p50\": {}, \"p99\": {}}}, \"dds_fast_sends\": {}, \"dds_event_loop_sends\": {}}}\n",
        stats.steps.load(Ordering::Relaxed), stats.overruns.load(Ordering::Relaxed),
        tot.p50_us, tot.p99_us, tot.max_us, c.p50_us, c.p99_us, c.max_us, a.p50_us, a.p99_us, a.max_us, rss, cpu, stats.counters.total(),
        stats.phase_locked.load(Ordering::Relaxed), stats.phase_error_ns.load(Ordering::Relaxed) as f64 * 1e-3,
        jt.p50_us, jt.p99_us, jh.p50_us, jh.p99_us, fast, slow
    );
    let _ = std::fs::write(path, s);
}
