//! `hybrid-smc controller`: the ROS 2 node `hybrid_smc_controller`.
//!
//! Threads: a receiver (mio poll on every subscription: validates, maps joints by name,
//! writes single-slot mailboxes), the control thread (fixed rate against absolute
//! deadlines, or one step per measurement with `trigger:=measurement`), a reporter
//! (`/hybrid_smc/state` at `state_rate_hz`, `/diagnostics` at `diagnostics_rate_hz`)
//! and the ros2-client spinner. The control thread never takes a lock across I/O and
//! allocates nothing of its own; the only allocation in its loop is inside RustDDS's
//! write of the torque sample.
//!
//! ## Wrench frame
//! `/wrench` carries the force the environment applies to the tool, expressed in the
//! frame of the F/T sensor (`header.frame_id`; `wrench.frame_id` restricts it when
//! non-empty). With `wrench.frame:=sensor` (default) the node rotates it to world axes
//! with `world_R_sensor = world_R_tool(q) · tool_R_sensor`, `world_R_tool` from forward
//! kinematics of the URDF at the measured q and `tool_R_sensor` from
//! `wrench.sensor_rpy` (URDF roll-pitch-yaw). With `wrench.frame:=world` the force is
//! taken as already in world axes. Then λ = n · f_world (n = `plane.normal`, unit,
//! pointing from the surface toward the arm): λ > 0 while the tool presses.
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use nalgebra::{Matrix3, Vector3};
use ros2_client::{Publisher, Subscription};
use rustdds::mio1::{Events, Interest, Poll, Token};

use crate::dds::{self, Mailbox};
use crate::msgs::{self, phase, ControllerState, DiagnosticArray, DiagnosticStatus, Float64MultiArrayOut, KeyValue, MAX_JOINTS};
use crate::params::{self, Check, RosArgs};
use crate::qos;
use crate::rt::{self, Hist, Ticker};
use crate::validate::{self, Counters, JointSample, Reject};
use crate::param_table;

pub const NODE_NAME: &str = "hybrid_smc_controller";

param_table! {
    /// Parameters of `hybrid_smc_controller` (see `config/controller.yaml`).
    pub struct ControllerParams; pub const CONTROLLER_PARAMS;
    rate_hz: f64 = "rate_hz", Double, "1000.0", Check::Range(10.0, 20000.0), false, "Control rate (Hz); the period T of the sliding-mode law";
    trigger: String = "trigger", Str, "timer", Check::OneOf(&["timer", "measurement"]), false, "timer: fixed rate against absolute deadlines; measurement: one step per received joint state (lock-step with the simulator)";
    urdf: String = "urdf", Str, "config/arm4dof.urdf", Check::NonEmpty, false, "URDF of the arm (joint names, limits, nominal model)";
    tool_frame: String = "tool_frame", Str, "tool0", Check::NonEmpty, false, "URDF frame of the tool tip";
    plane_normal: Vec<f64> = "plane.normal", DoubleArray, "[0.0, 0.0, 1.0]", Check::Range(-1.0, 1.0), false, "Constraint plane unit normal (world), pointing from the surface toward the arm";
    plane_offset: f64 = "plane.offset", Double, "0.05", Check::Range(-10.0, 10.0), false, "Plane offset d (m): Φ = n·p_tool − d";
    mode: String = "mode", Str, "uncertain_j", Check::OneOf(&["uncertain_j", "known_j"]), false, "Hybrid law form: paper §4.1 (uncertain J) or §4 (known J)";
    law: String = "law", Str, "second_order", Check::OneOf(&["second_order", "second_order_observer", "first_order", "super_twisting"]), false, "Position-loop law on s1";
    start: String = "start", Str, "gravity_hold", Check::OneOf(&["gravity_hold", "measured_effort"]), false, "Initial torque of the integrators (bumpless start)";
    q2_joint: String = "q2_joint", Str, "shoulder", Check::Any, false, "Joint used as q2 (force channel, |J2| away from 0); empty = the last joint";
    c: Vec<f64> = "gains.c", DoubleArray, "[8.0, 8.0, 8.0]", Check::Range(0.0, 1e4), true, "c of s1 = e1' + c·e1 (1/s), one per q1 joint";
    wm: Vec<f64> = "gains.wm", DoubleArray, "[60.0, 30.0, 5.0]", Check::Range(0.0, 1e6), true, "Algorithm 1 amplitude WM (N·m/s) per q1 joint";
    alpha: Vec<f64> = "gains.alpha", DoubleArray, "[1.5, 1.5, 1.5]", Check::Range(1.0, 100.0), true, "Algorithm 1 α > 1 per q1 joint";
    beta: Vec<f64> = "gains.beta", DoubleArray, "[0.5, 0.5, 0.5]", Check::Range(0.5, 1.0), true, "Anticipation β ∈ [0.5, 1) per q1 joint";
    noise_guard: Vec<f64> = "gains.noise_guard", DoubleArray, "[]", Check::Range(0.0, 1e3), true, "Singular-point detector minimum excursion per q1 joint (empty = none)";
    k2: f64 = "gains.k2", Double, "30.0", Check::Above(0.0, 1e6), true, "Force-loop gain K2 (v2 = +K2·sign(J2)·sign(λ−λd))";
    sign_j2: f64 = "gains.sign_j2", Double, "-1.0", Check::Range(-1.0, 1.0), false, "sign(J2) at the working configurations (+1 or -1)";
    first_order_gain: Vec<f64> = "gains.first_order_gain", DoubleArray, "[]", Check::Range(0.0, 1e5), false, "First-order baseline amplitude per q1 joint (law first_order)";
    tau_max: Vec<f64> = "limits.tau_max", DoubleArray, "[]", Check::Range(0.0, 1e5), true, "Torque limit per joint (N·m); empty = URDF effort limits";
    tau_rate_max: Vec<f64> = "limits.tau_rate_max", DoubleArray, "[]", Check::Range(0.0, 1e8), true, "Torque-rate limit per joint (N·m/s); empty = 1e4 each";
    force_min: f64 = "limits.force_min", Double, "0.0", Check::Range(0.0, 1e4), true, "Smallest accepted force setpoint (N)";
    force_max: f64 = "limits.force_max", Double, "60.0", Check::Range(0.0, 1e4), true, "Largest accepted force setpoint (N)";
    workspace: Vec<f64> = "limits.workspace", DoubleArray, "[-1.0, 1.0, -1.0, 1.0]", Check::Range(-100.0, 100.0), true, "Accepted tool targets on the plane: [x_min, x_max, y_min, y_max] (m)";
    ramp_min: f64 = "limits.ramp_time_min", Double, "0.0", Check::Range(0.0, 100.0), true, "Shortest accepted ramp time (s)";
    contact_threshold: f64 = "contact_threshold", Double, "0.5", Check::Range(0.0, 1e4), false, "λ above this counts as contact (N)";
    sliding_threshold: f64 = "sliding_threshold", Double, "0.01", Check::Above(0.0, 1e3), false, "phase = sliding while max|s1| below this (rad/s)";
    sp_force: f64 = "setpoint.force", Double, "10.0", Check::Range(0.0, 1e4), true, "Initial force setpoint λd (N)";
    sp_ramp: f64 = "setpoint.ramp_time", Double, "0.3", Check::Range(0.0, 100.0), true, "Default ramp time of a new setpoint (s) (used when a message gives none)";
    sp_pitch: f64 = "setpoint.pitch", Double, "0.0", Check::Range(-3.2, 3.2), true, "Tool pitch ϑ = asin(−n·a) used for position setpoints (rad), when setpoint.keep_pitch is false";
    initial_tool: Vec<f64> = "setpoint.initial_tool", DoubleArray, "[]", Check::Range(-10.0, 10.0), false, "Initial position target [x, y, pitch] on the plane (m, m, rad); empty = hold the joint configuration found at start";
    gravity: Vec<f64> = "gravity", DoubleArray, "[0.0, 0.0, -9.81]", Check::Range(-100.0, 100.0), false, "Gravity of the nominal model (world, m/s²)";
    keep_pitch: bool = "setpoint.keep_pitch", Bool, "true", Check::Any, false, "Position setpoints keep the tool pitch measured at start";
    wrench_frame: String = "wrench.frame", Str, "sensor", Check::OneOf(&["sensor", "world"]), false, "Frame of /wrench: sensor (rotated with FK and wrench.sensor_rpy) or world";
    wrench_frame_id: String = "wrench.frame_id", Str, "", Check::Any, false, "Accepted header.frame_id of /wrench (empty = any)";
    sensor_rpy: Vec<f64> = "wrench.sensor_rpy", DoubleArray, "[0.0, 0.0, 0.0]", Check::Range(-7.0, 7.0), false, "tool_R_sensor as URDF roll-pitch-yaw (rad)";
    max_age: f64 = "watchdog.max_age", Double, "0.05", Check::Above(0.0, 10.0), false, "Measurements older than this (s, wall clock since arrival) are not used: torque frozen, phase stale";
    state_rate: f64 = "state_rate_hz", Double, "100.0", Check::Range(0.0, 1000.0), false, "Rate of /hybrid_smc/state (Hz; 0 = off)";
    diag_rate: f64 = "diagnostics_rate_hz", Double, "1.0", Check::Range(0.0, 100.0), false, "Rate of /diagnostics (Hz; 0 = off)";
    rt_priority: i64 = "rt.priority", Int, "0", Check::Range(0.0, 99.0), false, "SCHED_FIFO priority of the control thread (0 = normal scheduling); fails loudly if refused";
    lock_memory: bool = "rt.lock_memory", Bool, "false", Check::Any, false, "mlockall at start; fails loudly if refused";
    cpu: i64 = "rt.cpu", Int, "-1", Check::Range(-1.0, 1023.0), false, "Pin the control thread to this CPU (-1 = no pinning)";
}

/// Everything a step needs besides the law, produced by the control thread for the
/// reporter (fixed size, `Copy`).
#[derive(Debug, Clone, Copy, Default)]
pub struct Snapshot {
    pub diag: hybrid::Diagnostics,
    pub started: bool,
    pub stale: bool,
    pub n: usize,
    pub q: [f64; MAX_JOINTS],
    pub tool: [f64; 3],
    pub target: [f64; 3],
    pub lateness_ns: i64,
    pub compute_ns: i64,
    pub age_ns: i64,
    pub stamp: f64,
}

/// Wrench sample after frame checks (force still in the sensor frame).
#[derive(Debug, Clone, Copy, Default)]
struct WrenchSample {
    stamp: f64,
    arrival_ns: i64,
    force: [f64; 3],
}

/// Shared statistics.
pub struct Stats {
    pub lateness: Hist,
    pub compute: Hist,
    pub age: Hist,
    pub overruns: AtomicU64,
    pub steps: AtomicU64,
    pub counters: Counters,
}

fn usage() -> String {
    format!(
        "usage: hybrid-smc controller [--print-params | --print-params-yaml | --print-qos] [--ros-args -p name:=value --params-file FILE -r __ns:=/ns -r __node:=name -r from:=to]\n\nParameters:\n{}",
        params::markdown(CONTROLLER_PARAMS)
    )
}

/// Parses the command line and the parameters; Err = (message, exit code).
pub fn configure(args: &[String]) -> Result<(RosArgs, ControllerParams, hybrid::ControllerConfig, arm::Model, arm::Plane), (String, u8)> {
    configure_values(args).map(|(a, p, c, m, pl, _)| (a, p, c, m, pl))
}

#[allow(clippy::type_complexity)]
fn configure_values(args: &[String]) -> Result<(RosArgs, ControllerParams, hybrid::ControllerConfig, arm::Model, arm::Plane, params::Values), (String, u8)> {
    let ra = RosArgs::parse(args).map_err(|e| (format!("{e}\n{}", usage()), 2))?;
    for o in &ra.other {
        match o.as_str() {
            "--help" | "-h" => return Err((usage(), 0)),
            "--print-params" => return Err((params::markdown(CONTROLLER_PARAMS), 0)),
            "--print-params-yaml" => return Err((params::yaml_file(NODE_NAME, CONTROLLER_PARAMS), 0)),
            "--print-qos" => return Err((qos::docs().to_string(), 0)),
            _ => return Err((format!("unknown argument '{o}'\n{}", usage()), 2)),
        }
    }
    let fqn = fqn(&ra, NODE_NAME);
    let vals = params::resolve(CONTROLLER_PARAMS, &ra, &fqn, "").map_err(|e| (e.to_string(), 2))?;
    let p = ControllerParams::from_values(&vals).map_err(|e| (e.to_string(), 2))?;
    let (cfg, model, plane) = build_config(&p).map_err(|e| (e, 2))?;
    Ok((ra, p, cfg, model, plane, vals))
}

pub(crate) fn fqn(ra: &RosArgs, default: &str) -> String {
    let ns = ra.namespace();
    let n = ra.node_name(default);
    if ns == "/" {
        format!("/{n}")
    } else {
        format!("{ns}/{n}")
    }
}

/// Loads the URDF (path as given, else relative to the executable's repo) .
pub fn load_model(path: &str, tool: &str) -> Result<arm::Model, String> {
    let mut cands = vec![std::path::PathBuf::from(path)];
    if let Ok(exe) = std::env::current_exe() {
        for up in exe.ancestors().skip(1).take(4) {
            cands.push(up.join(path));
        }
    }
    let found = cands.iter().find(|c| c.exists()).cloned();
    match found {
        Some(f) => arm::Model::from_urdf_file(&f, tool).map_err(|e| format!("parameter 'urdf': {}: {e}", f.display())),
        None => Err(format!("parameter 'urdf': file '{path}' not found")),
    }
}

fn build_config(p: &ControllerParams) -> Result<(hybrid::ControllerConfig, arm::Model, arm::Plane), String> {
    let model = load_model(&p.urdf, &p.tool_frame)?;
    if p.gravity.len() != 3 {
        return Err("parameter 'gravity': needs 3 elements".into());
    }
    if !(p.initial_tool.is_empty() || p.initial_tool.len() == 3) {
        return Err(format!("parameter 'setpoint.initial_tool': needs [x, y, pitch] or [], got {} values", p.initial_tool.len()));
    }
    let model = model.with_gravity(Vector3::new(p.gravity[0], p.gravity[1], p.gravity[2]));
    if p.plane_normal.len() != 3 {
        return Err(format!("parameter 'plane.normal': needs 3 elements, got {}", p.plane_normal.len()));
    }
    let plane = arm::Plane::new(Vector3::new(p.plane_normal[0], p.plane_normal[1], p.plane_normal[2]), p.plane_offset)
        .map_err(|e| format!("parameter 'plane.normal': {e}"))?;
    let names: Vec<String> = model.joint_names().to_vec();
    let n = names.len();
    if n > MAX_JOINTS {
        return Err(format!("parameter 'urdf': {n} joints, at most {MAX_JOINTS} supported"));
    }
    let q2 = if p.q2_joint.is_empty() { names.last().cloned().unwrap_or_default() } else { p.q2_joint.clone() };
    let tau_max = if p.tau_max.is_empty() {
        model.joint_limits().iter().map(|l| if l.effort > 0.0 && l.effort.is_finite() { l.effort } else { 1e3 }).collect()
    } else {
        p.tau_max.clone()
    };
    let tau_rate_max = if p.tau_rate_max.is_empty() { vec![1e4; n] } else { p.tau_rate_max.clone() };
    let y = |s: &str| serde_yaml::Value::String(s.to_string());
    let mode: hybrid::Mode = serde_yaml::from_value(y(&p.mode)).map_err(|e| format!("parameter 'mode': {e}"))?;
    let start: hybrid::Start = serde_yaml::from_value(y(&p.start)).map_err(|e| format!("parameter 'start': {e}"))?;
    let law = match p.law.as_str() {
        "second_order" => hybrid::Law::SecondOrder,
        "second_order_observer" => hybrid::Law::SecondOrderObserver,
        "first_order" => hybrid::Law::FirstOrder { boundary_layer: 0.0 },
        _ => hybrid::Law::SuperTwisting,
    };
    if !(p.sign_j2 == 1.0 || p.sign_j2 == -1.0) {
        return Err(format!("parameter 'gains.sign_j2': {} is not allowed; expected +1 or -1", p.sign_j2));
    }
    if p.workspace.len() != 4 {
        return Err(format!("parameter 'limits.workspace': needs 4 elements [x_min, x_max, y_min, y_max], got {}", p.workspace.len()));
    }
    if p.force_min > p.force_max {
        return Err(format!("parameter 'limits.force_min': {} is above limits.force_max = {}", p.force_min, p.force_max));
    }
    if p.sensor_rpy.len() != 3 {
        return Err(format!("parameter 'wrench.sensor_rpy': needs 3 elements, got {}", p.sensor_rpy.len()));
    }
    let cfg = hybrid::ControllerConfig {
        joint_names: names,
        q2_joint: q2,
        mode,
        law,
        period_s: 1.0 / p.rate_hz,
        c: p.c.clone(),
        wm: p.wm.clone(),
        alpha: p.alpha.clone(),
        beta: p.beta.clone(),
        noise_guard: p.noise_guard.clone(),
        k2: p.k2,
        sign_j2: p.sign_j2,
        tau_max,
        tau_rate_max,
        start,
        observer: None,
        first_order_gain: p.first_order_gain.clone(),
        super_twisting: None,
        first_order_k2: None,
        bounds: None,
        contact_threshold_n: p.contact_threshold,
        sliding_threshold: p.sliding_threshold,
    };
    cfg.validate().map_err(|e| format!("parameters (controller configuration): {e}"))?;
    Ok((cfg, model, plane))
}

fn rpy(r: &[f64]) -> Matrix3<f64> {
    let (cr, sr) = (r[0].cos(), r[0].sin());
    let (cp, sp) = (r[1].cos(), r[1].sin());
    let (cy, sy) = (r[2].cos(), r[2].sin());
    let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    rz * ry * rx
}

pub fn controller_main(args: Vec<String>) -> ExitCode {
    crate::init_logging();
    let (ra, p, cfg, model, plane, vals) = match configure_values(&args) {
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
    match run(ra, p, cfg, model, plane, vals) {
        Ok(()) => ExitCode::SUCCESS,
        Err((msg, code)) => {
            eprintln!("hybrid-smc controller: {msg}");
            ExitCode::from(code)
        }
    }
}

struct Io {
    js: Subscription<msgs::JointState>,
    wr: Subscription<msgs::WrenchStamped>,
    sp_force: Subscription<msgs::Float64>,
    sp_pos: Subscription<msgs::PointStamped>,
    sp_joint: Subscription<msgs::Float64MultiArray>,
    sp_hyb: Subscription<msgs::HybridSetpoint>,
}

fn run(ra: RosArgs, p: ControllerParams, cfg: hybrid::ControllerConfig, model: arm::Model, plane: arm::Plane, vals: params::Values) -> Result<(), (String, u8)> {
    let ctl = hybrid::Controller::new(cfg.clone(), Some(model.clone()), plane).map_err(|e| (format!("controller configuration: {e}"), 2))?;
    if p.lock_memory {
        rt::lock_memory().map_err(|e| (format!("rt.lock_memory: mlockall refused: {e}"), 2))?;
        tracing::info!("memory locked (mlockall)");
    }
    let name = ra.node_name(NODE_NAME).to_string();
    let opts = params::node_options(CONTROLLER_PARAMS, &vals);
    let (_ctx, mut node) = dds::open_node(&ra, NODE_NAME, opts).map_err(|e| (e, 1))?;
    let t = |n: &str| ra.resolve_topic(&name, n);
    let e = |x: String| (x, 1u8);
    macro_rules! sub {
        ($T:ty, $topic:expr, $pkg:expr, $ty:expr, $q:expr) => {{
            let full = t($topic);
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
    let io = Io {
        js: sub!(msgs::JointState, "joint_states", "sensor_msgs", "JointState", qos::SENSOR_READER),
        wr: sub!(msgs::WrenchStamped, "wrench", "geometry_msgs", "WrenchStamped", qos::SENSOR_READER),
        sp_force: sub!(msgs::Float64, "hybrid_smc/force_setpoint", "std_msgs", "Float64", qos::RELIABLE10),
        sp_pos: sub!(msgs::PointStamped, "hybrid_smc/position_setpoint", "geometry_msgs", "PointStamped", qos::RELIABLE10),
        sp_joint: sub!(msgs::Float64MultiArray, "hybrid_smc/joint_setpoint", "std_msgs", "Float64MultiArray", qos::RELIABLE10),
        sp_hyb: sub!(msgs::HybridSetpoint, "hybrid_smc/setpoint", "hybrid_smc_msgs", "HybridSetpoint", qos::RELIABLE10),
    };
    let cmd_pub: Publisher<Float64MultiArrayOut> = publ!(Float64MultiArrayOut, "effort_controller/commands", "std_msgs", "Float64MultiArray", qos::RELIABLE10);
    let state_pub: Publisher<ControllerState> = publ!(ControllerState, "hybrid_smc/state", "hybrid_smc_msgs", "ControllerState", qos::RELIABLE10);
    let diag_pub: Publisher<DiagnosticArray> = publ!(DiagnosticArray, "/diagnostics", "diagnostic_msgs", "DiagnosticArray", qos::RELIABLE10);

    let stop = dds::stop_flag();
    let spinner = dds::spawn_spinner(&mut node, stop.clone()).map_err(e)?;

    let stats = Arc::new(Stats {
        lateness: Hist::new(),
        compute: Hist::new(),
        age: Hist::new(),
        overruns: AtomicU64::new(0),
        steps: AtomicU64::new(0),
        counters: Counters::default(),
    });
    let joint_box = Arc::new(Mailbox::new(JointSample::default()));
    let wrench_box = Arc::new(Mailbox::new(WrenchSample::default()));
    let sp_box: Arc<Mailbox<hybrid::Setpoint>> = Arc::new(Mailbox::new(hybrid::Setpoint::joint(p.sp_force, &[], p.sp_ramp)));
    let snap_box = Arc::new(Mailbox::new(Snapshot::default()));
    let pitch_cell = Arc::new(AtomicU64::new(p.sp_pitch.to_bits()));

    tracing::info!(
        node = %fqn(&ra, NODE_NAME), rate_hz = p.rate_hz, trigger = %p.trigger, domain = dds::domain_id().unwrap_or(0),
        joints = ?cfg.joint_names, "controller configured"
    );

    // receiver
    let rx = {
        let (stop, stats, jb, wb, sb) = (stop.clone(), stats.clone(), joint_box.clone(), wrench_box.clone(), sp_box.clone());
        let names = cfg.joint_names.clone();
        let q2i = cfg.q2_index().unwrap_or(0);
        let p = p.clone();
        let pc = pitch_cell.clone();
        std::thread::Builder::new()
            .name("ros-receive".into())
            .spawn(move || receiver(io, names, q2i, p, pc, stop, stats, jb, wb, sb))
            .map_err(|x| e(x.to_string()))?
    };
    // reporter
    let rep = {
        let (stop, stats, snap) = (stop.clone(), stats.clone(), snap_box.clone());
        let p = p.clone();
        let n1 = cfg.n() - 1;
        std::thread::Builder::new()
            .name("ros-report".into())
            .spawn(move || reporter(state_pub, diag_pub, p, n1, stop, stats, snap))
            .map_err(|x| e(x.to_string()))?
    };
    // control thread
    let ctl_thread = {
        let (stop, stats) = (stop.clone(), stats.clone());
        let (jb, wb, sb, snap) = (joint_box.clone(), wrench_box.clone(), sp_box.clone(), snap_box.clone());
        let p2 = p.clone();
        let pc = pitch_cell.clone();
        std::thread::Builder::new()
            .name("control".into())
            .spawn(move || control_loop(ctl, model, plane, p2, pc, cmd_pub, stop, stats, jb, wb, sb, snap))
            .map_err(|x| e(x.to_string()))?
    };
    let ctl_result = ctl_thread.join().unwrap_or(Err("control thread panicked".into()));
    stop.store(true, Ordering::SeqCst);
    let _ = rx.join();
    let _ = rep.join();
    let _ = spinner.join();
    let tot = stats.lateness.total();
    tracing::info!(
        steps = stats.steps.load(Ordering::Relaxed),
        overruns = stats.overruns.load(Ordering::Relaxed),
        lateness_p50_us = tot.p50_us, lateness_p99_us = tot.p99_us, rejected = stats.counters.total(),
        "controller stopped"
    );
    if let Ok(path) = std::env::var("HYBRID_SMC_BENCH_REPORT") {
        let (rss, cpu) = rt::rss_and_cpu();
        let c = stats.compute.total();
        let a = stats.age.total();
        let s = format!(
            "{{\"steps\": {}, \"overruns\": {}, \"lateness_us\": {{\"p50\": {}, \"p99\": {}, \"max\": {}}}, \"compute_us\": {{\"p50\": {}, \"p99\": {}, \"max\": {}}}, \"age_us\": {{\"p50\": {}, \"p99\": {}, \"max\": {}}}, \"rss_mb\": {:.1}, \"cpu_s\": {:.3}, \"rejected\": {}}}\n",
            stats.steps.load(Ordering::Relaxed), stats.overruns.load(Ordering::Relaxed),
            tot.p50_us, tot.p99_us, tot.max_us, c.p50_us, c.p99_us, c.max_us, a.p50_us, a.p99_us, a.max_us, rss, cpu, stats.counters.total()
        );
        let _ = std::fs::write(path, s);
    }
    ctl_result.map_err(|m| (m, 1))
}

#[allow(clippy::too_many_arguments)]
fn receiver(
    mut io: Io, names: Vec<String>, q2i: usize, p: ControllerParams, pitch: Arc<AtomicU64>, stop: Arc<AtomicBool>, stats: Arc<Stats>,
    jb: Arc<Mailbox<JointSample>>, wb: Arc<Mailbox<WrenchSample>>, sb: Arc<Mailbox<hybrid::Setpoint>>,
) {
    let mut poll = match Poll::new() {
        Ok(p) => p,
        Err(e) => {
            tracing::error!("mio poll: {e}");
            stop.store(true, Ordering::SeqCst);
            return;
        }
    };
    let reg = poll.registry();
    let ok = reg.register(&mut io.js, Token(0), Interest::READABLE).is_ok()
        && reg.register(&mut io.wr, Token(1), Interest::READABLE).is_ok()
        && reg.register(&mut io.sp_force, Token(2), Interest::READABLE).is_ok()
        && reg.register(&mut io.sp_pos, Token(3), Interest::READABLE).is_ok()
        && reg.register(&mut io.sp_joint, Token(4), Interest::READABLE).is_ok()
        && reg.register(&mut io.sp_hyb, Token(5), Interest::READABLE).is_ok();
    if !ok {
        tracing::error!("cannot register subscriptions with mio");
        stop.store(true, Ordering::SeqCst);
        return;
    }
    let mut events = Events::with_capacity(64);
    let mut last_js = f64::NEG_INFINITY;
    let mut last_wr = f64::NEG_INFINITY;
    let n1 = names.len() - 1;
    let c = &stats.counters;
    let ws = &p.workspace;
    // current setpoint (merged from the partial setpoint topics)
    let current = |sb: &Mailbox<hybrid::Setpoint>| sb.get();
    let limits_force = |f: f64| f.is_finite() && f >= p.force_min && f <= p.force_max;
    let ramp_of = |r: f64| if r > 0.0 { r } else { p.sp_ramp };
    while !stop.load(Ordering::Relaxed) {
        if poll.poll(&mut events, Some(Duration::from_millis(100))).is_err() {
            continue;
        }
        // Drain every reader every wake-up (edge-triggered; cheap when empty).
        loop {
            let mut any = false;
            while let Ok(Some((m, _))) = io.js.take() {
                any = true;
                let arrival = rt::now_ns();
                match validate::joint_state(&m, &names, last_js) {
                    Ok(mut s) => {
                        last_js = s.stamp;
                        s.arrival_ns = arrival;
                        jb.put(s);
                    }
                    Err((r, why)) => c.reject(r, &why),
                }
            }
            while let Ok(Some((m, _))) = io.wr.take() {
                any = true;
                let arrival = rt::now_ns();
                let f = [m.wrench.force.x, m.wrench.force.y, m.wrench.force.z];
                let tq = [m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z];
                let t = m.header.stamp.as_secs();
                if !validate::finite(&f) || !validate::finite(&tq) {
                    c.reject(Reject::WrenchNonFinite, &format!("force {f:?} torque {tq:?}"));
                } else if !p.wrench_frame_id.is_empty() && m.header.frame_id != p.wrench_frame_id {
                    c.reject(Reject::WrenchFrame, &format!("frame '{}' (expected '{}')", m.header.frame_id, p.wrench_frame_id));
                } else if t < last_wr {
                    c.reject(Reject::WrenchTimeBackwards, &format!("stamp {t} < {last_wr}"));
                } else {
                    last_wr = t;
                    wb.put(WrenchSample { stamp: t, arrival_ns: arrival, force: f });
                }
            }
            while let Ok(Some((m, _))) = io.sp_force.take() {
                any = true;
                if !m.data.is_finite() {
                    c.reject(Reject::SetpointNonFinite, &m.data);
                } else if !limits_force(m.data) {
                    c.reject(Reject::SetpointOutOfLimits, &format!("force {} outside [{}, {}]", m.data, p.force_min, p.force_max));
                } else {
                    let (_, mut sp) = current(&sb);
                    sp.lambda_d = m.data;
                    sp.ramp_time = p.sp_ramp;
                    tracing::info!(force = m.data, "force setpoint");
                    sb.put(sp);
                }
            }
            let in_ws = |x: f64, y: f64| x >= ws[0] && x <= ws[1] && y >= ws[2] && y <= ws[3];
            while let Ok(Some((m, _))) = io.sp_pos.take() {
                any = true;
                let (x, y) = (m.point.x, m.point.y);
                if !(x.is_finite() && y.is_finite() && m.point.z.is_finite()) {
                    c.reject(Reject::SetpointNonFinite, &format!("{:?}", m.point));
                } else if !in_ws(x, y) {
                    c.reject(Reject::SetpointOutOfLimits, &format!("position ({x}, {y}) outside workspace {ws:?}"));
                } else {
                    let (_, mut sp) = current(&sb);
                    sp.target = hybrid::Target::Tool { x, y, pitch: f64::from_bits(pitch.load(Ordering::Relaxed)) };
                    sp.ramp_time = p.sp_ramp;
                    tracing::info!(x, y, "position setpoint");
                    sb.put(sp);
                }
            }
            while let Ok(Some((m, _))) = io.sp_joint.take() {
                any = true;
                if m.data.len() != n1 {
                    c.reject(Reject::SetpointLength, &format!("joint setpoint has {} values, expected {n1} (q1: all joints but '{}')", m.data.len(), names[q2i]));
                } else if !validate::finite(&m.data) {
                    c.reject(Reject::SetpointNonFinite, &format!("{:?}", m.data));
                } else {
                    let (_, sp) = current(&sb);
                    let new = hybrid::Setpoint::joint(sp.lambda_d, &m.data, p.sp_ramp);
                    tracing::info!(q1d = ?m.data, "joint setpoint");
                    sb.put(new);
                }
            }
            while let Ok(Some((m, _))) = io.sp_hyb.take() {
                any = true;
                let (x, y) = (m.position.x, m.position.y);
                if !(x.is_finite() && y.is_finite() && m.force.is_finite() && m.ramp_time.is_finite()) {
                    c.reject(Reject::SetpointNonFinite, &format!("{m:?}"));
                } else if !limits_force(m.force) || !in_ws(x, y) || (m.ramp_time > 0.0 && m.ramp_time < p.ramp_min) || m.ramp_time > 100.0 {
                    c.reject(Reject::SetpointOutOfLimits, &format!("setpoint {m:?} outside limits"));
                } else {
                    let sp = hybrid::Setpoint { lambda_d: m.force, target: hybrid::Target::Tool { x, y, pitch: f64::from_bits(pitch.load(Ordering::Relaxed)) }, ramp_time: ramp_of(m.ramp_time) };
                    tracing::info!(x, y, force = m.force, ramp = sp.ramp_time, "hybrid setpoint");
                    sb.put(sp);
                }
            }
            if !any {
                break;
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn control_loop(
    mut ctl: hybrid::Controller, model: arm::Model, plane: arm::Plane, p: ControllerParams, pitch: Arc<AtomicU64>, cmd_pub: Publisher<Float64MultiArrayOut>,
    stop: Arc<AtomicBool>, stats: Arc<Stats>, jb: Arc<Mailbox<JointSample>>, wb: Arc<Mailbox<WrenchSample>>,
    sb: Arc<Mailbox<hybrid::Setpoint>>, snap_box: Arc<Mailbox<Snapshot>>,
) -> Result<(), String> {
    if !rt::set_timer_slack_1ns() {
        tracing::warn!("prctl(PR_SET_TIMERSLACK, 1) refused");
    }
    if p.rt_priority > 0 {
        rt::set_fifo_priority(p.rt_priority as i32).map_err(|e| format!("rt.priority {}: SCHED_FIFO refused: {e}", p.rt_priority))?;
        tracing::info!(priority = p.rt_priority, "SCHED_FIFO");
    }
    if p.cpu >= 0 {
        // SAFETY: cpu_set_t is plain data; sched_setaffinity on the calling thread.
        let r = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(p.cpu as usize, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
        };
        if r != 0 {
            return Err(format!("rt.cpu {}: sched_setaffinity refused: {}", p.cpu, std::io::Error::last_os_error()));
        }
        tracing::info!(cpu = p.cpu, "control thread pinned");
    }
    let n = model.nv();
    let normal = plane.normal;
    let tool_r_sensor = rpy(&p.sensor_rpy);
    let sensor_frame = p.wrench_frame == "sensor";
    let mut data = arm::Data::new(&model);
    let period_ns = (1e9 / p.rate_hz).round() as i64;
    let max_age_ns = (p.max_age * 1e9) as i64;
    let lockstep = p.trigger == "measurement";
    let mut ticker = Ticker::new(period_ns, rt::now_ns());
    let mut tau = [0.0; MAX_JOINTS];
    let mut out = Float64MultiArrayOut::default();
    let mut last_seq = 0u64;
    let mut last_t = f64::NEG_INFINITY;
    let mut have_tau = false;
    let mut snap = Snapshot { n, ..Default::default() };
    let mut sp_seen = 0u64;
    let mut sp = hybrid::Setpoint::joint(p.sp_force, &[], p.sp_ramp);
    let state_every = if p.state_rate > 0.0 { ((p.rate_hz / p.state_rate).round() as u64).max(1) } else { u64::MAX };
    let mut k: u64 = 0;
    let mut fresh_target = false;
    while !stop.load(Ordering::Relaxed) {
        let (wake_ns, late_ns, js) = if lockstep {
            let (seq, js) = jb.wait_newer(last_seq, Duration::from_millis(100));
            if seq == last_seq {
                continue;
            }
            // the wrench of the same sample (published just before the joint state)
            let mut w = wb.get();
            let t_wait = rt::now_ns();
            while w.1.stamp < js.stamp && rt::now_ns() - t_wait < 20_000_000 {
                w = wb.wait_newer(w.0, Duration::from_millis(2));
            }
            last_seq = seq;
            (js.arrival_ns, 0, (seq, js))
        } else {
            let (deadline, late) = ticker.wait();
            stats.overruns.store(ticker.overruns, Ordering::Relaxed);
            stats.lateness.record(late);
            (deadline + late, late, jb.get())
        };
        let (seq, js) = js;
        if seq == 0 {
            continue; // nothing received yet
        }
        let (_, w) = wb.get();
        let now = rt::now_ns();
        let age = now - js.arrival_ns;
        let stale = age > max_age_ns || (w.arrival_ns > 0 && now - w.arrival_ns > max_age_ns) || w.arrival_ns == 0;
        snap.stale = stale;
        if stale {
            // Watchdog (issue 5 widens this): never switch on old data; the last torque
            // stays applied by the ZOH of the receiver.
            stats.counters.count(Reject::Stale);
            continue;
        }
        if js.stamp <= last_t {
            continue; // no new sample since the last step (timer faster than the sensor)
        }
        // λ along the normal from the sensor-frame force
        let fs = Vector3::new(w.force[0], w.force[1], w.force[2]);
        arm::forward_kinematics(&model, &mut data, &js.q[..n]);
        let fw = if sensor_frame { data.tool_rotation * tool_r_sensor * fs } else { fs };
        let lambda = normal.dot(&fw);
        let m = hybrid::Measurement {
            t: js.stamp,
            q: &js.q[..n],
            v: &js.v[..n],
            lambda,
            effort: if js.has_effort { Some(&js.effort[..n]) } else { None },
        };
        if !ctl.is_started() {
            if let Err(e) = ctl.start(&m) {
                stats.counters.reject(Reject::StepError, &e);
                continue;
            }
            // initial target: hold the joint configuration at start
            let mut q1 = [0.0; MAX_JOINTS];
            let q2i = ctl.config().q2_index().unwrap_or(n - 1);
            let mut j = 0;
            for i in 0..n {
                if i != q2i {
                    q1[j] = js.q[i];
                    j += 1;
                }
            }
            let (s, cur) = sb.get();
            if s == 0 {
                sp = if p.initial_tool.len() == 3 {
                    let t = &p.initial_tool;
                    hybrid::Setpoint { lambda_d: cur.lambda_d, target: hybrid::Target::Tool { x: t[0], y: t[1], pitch: t[2] }, ramp_time: p.sp_ramp }
                } else {
                    hybrid::Setpoint::joint(cur.lambda_d, &q1[..n - 1], p.sp_ramp)
                };
                sb.put(sp);
            }
            fresh_target = true;
            if p.keep_pitch {
                let a = data.tool_rotation.column(0).into_owned();
                let th = (-normal.dot(&a)).clamp(-1.0, 1.0).asin();
                pitch.store(th.to_bits(), Ordering::Relaxed);
                tracing::info!(pitch = th, "position setpoints keep the start pitch");
            }
        }
        let (s, cur) = sb.get();
        if s != sp_seen || fresh_target {
            sp_seen = s;
            sp = cur;
            fresh_target = false;
        }
        let t0 = rt::now_ns();
        match ctl.step(&m, &sp, &mut tau[..n]) {
            Ok(()) => {
                last_t = js.stamp;
                have_tau = true;
            }
            Err(e) => {
                stats.counters.reject(Reject::StepError, &e);
                if !have_tau {
                    continue;
                }
            }
        }
        if have_tau && validate::finite(&tau[..n]) {
            out.data.set(&tau[..n]);
            let _ = cmd_pub.publish(out);
        }
        let done = rt::now_ns();
        let compute = done - wake_ns.min(t0);
        stats.compute.record(compute);
        stats.age.record(done - js.arrival_ns);
        k += 1;
        stats.steps.store(k, Ordering::Relaxed);
        if k % state_every == 0 {
            snap.diag = *ctl.diagnostics();
            snap.started = true;
            snap.q[..n].copy_from_slice(&js.q[..n]);
            snap.tool = [data.tool_position.x, data.tool_position.y, data.tool_position.z];
            snap.target = match sp.target {
                hybrid::Target::Tool { x, y, .. } => [x, y, plane.offset],
                _ => [f64::NAN; 3],
            };
            snap.lateness_ns = late_ns;
            snap.compute_ns = compute;
            snap.age_ns = done - js.arrival_ns;
            snap.stamp = js.stamp;
            snap_box.put(snap);
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn reporter(
    state_pub: Publisher<ControllerState>, diag_pub: Publisher<DiagnosticArray>, p: ControllerParams, n1: usize,
    stop: Arc<AtomicBool>, stats: Arc<Stats>, snap: Arc<Mailbox<Snapshot>>,
) {
    let state_period = if p.state_rate > 0.0 { Duration::from_secs_f64(1.0 / p.state_rate) } else { Duration::from_secs(3600) };
    let diag_period_ns = if p.diag_rate > 0.0 { (1e9 / p.diag_rate) as i64 } else { i64::MAX };
    let mut last_diag = rt::now_ns();
    let mut seen = 0;
    let names: Vec<String> = (0..n1).map(|i| format!("s1[{i}]: eq. (4) WM condition")).collect();
    while !stop.load(Ordering::Relaxed) {
        let (seq, s) = snap.wait_newer(seen, state_period.max(Duration::from_millis(10)));
        if seq != seen && p.state_rate > 0.0 {
            seen = seq;
            let d = &s.diag;
            let n = d.n.max(s.n);
            let phase_code = if !s.started {
                phase::WAITING
            } else if s.stale {
                phase::STALE
            } else if d.phase == hybrid::Phase::Sliding {
                phase::SLIDING
            } else {
                phase::REACHING
            };
            let msg = ControllerState {
                header: msgs::Header { stamp: msgs::Time::from_secs(s.stamp), frame_id: "world".into() },
                phase: phase_code,
                phase_name: phase::NAMES[phase_code as usize].into(),
                s1: d.s1[..d.n1.min(MAX_JOINTS)].to_vec(),
                s2: d.s2,
                lambda: d.lambda,
                lambda_d: d.lambda_d,
                tau: d.tau[..n.min(MAX_JOINTS)].to_vec(),
                tau_dot: d.tau_dot[..n.min(MAX_JOINTS)].to_vec(),
                q: s.q[..s.n].to_vec(),
                q1d: d.q1d[..d.n1.min(MAX_JOINTS)].to_vec(),
                tool_position: msgs::Point { x: s.tool[0], y: s.tool[1], z: s.tool[2] },
                position_setpoint: msgs::Point { x: s.target[0], y: s.target[1], z: s.target[2] },
                gain_condition_names: names.clone(),
                gain_conditions_ok: d.gain_condition_holds[..n1.min(MAX_JOINTS)].to_vec(),
                period_error: s.lateness_ns as f64 * 1e-9,
                compute_time: s.compute_ns as f64 * 1e-9,
                measurement_age: s.age_ns as f64 * 1e-9,
                overruns: stats.overruns.load(Ordering::Relaxed),
                rejected_inputs: stats.counters.total(),
                steps: stats.steps.load(Ordering::Relaxed),
            };
            let _ = state_pub.publish(msg);
        }
        let now = rt::now_ns();
        if now - last_diag >= diag_period_ns {
            last_diag = now;
            let l = stats.lateness.take_window();
            let c = stats.compute.take_window();
            let a = stats.age.take_window();
            let (rss, cpu) = rt::rss_and_cpu();
            let kv = |k: &str, v: String| KeyValue { key: k.into(), value: v };
            let mut values = vec![
                kv("steps", stats.steps.load(Ordering::Relaxed).to_string()),
                kv("period_error_p50_us", format!("{:.1}", l.p50_us)),
                kv("period_error_p99_us", format!("{:.1}", l.p99_us)),
                kv("period_error_max_us", format!("{:.1}", l.max_us)),
                kv("compute_p50_us", format!("{:.1}", c.p50_us)),
                kv("compute_p99_us", format!("{:.1}", c.p99_us)),
                kv("compute_max_us", format!("{:.1}", c.max_us)),
                kv("measurement_age_p50_us", format!("{:.1}", a.p50_us)),
                kv("measurement_age_p99_us", format!("{:.1}", a.p99_us)),
                kv("measurement_age_max_us", format!("{:.1}", a.max_us)),
                kv("overruns", stats.overruns.load(Ordering::Relaxed).to_string()),
                kv("rejected_inputs", stats.counters.total().to_string()),
                kv("rss_mb", format!("{rss:.1}")),
                kv("cpu_time_s", format!("{cpu:.2}")),
            ];
            for r in Reject::ALL {
                values.push(kv(&format!("rejected.{}", r.name()), stats.counters.get(r).to_string()));
            }
            let (_, s) = snap.get();
            let (level, message) = if !s.started {
                (1u8, "waiting for joint_states and wrench".to_string())
            } else if s.stale {
                (2u8, "measurements stale: torque frozen".to_string())
            } else {
                (0u8, "running".to_string())
            };
            let _ = diag_pub.publish(DiagnosticArray {
                header: msgs::Header { stamp: msgs::Time::now(), frame_id: String::new() },
                status: vec![DiagnosticStatus {
                    level,
                    name: format!("{}: control loop", NODE_NAME),
                    message,
                    hardware_id: "hybrid_smc".into(),
                    values,
                }],
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_defaults_are_valid() {
        let p = ControllerParams::defaults();
        assert_eq!(p.rate_hz, 1000.0);
        assert_eq!(p.trigger, "timer");
    }
}
