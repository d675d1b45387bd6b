//! `hybrid-smc controller`: the ROS 2 node `hybrid_smc_controller`.
//!
//! Threads: the control thread (fixed rate against absolute deadlines, phase-locked to
//! the joint-state stream, or one step per measurement with `trigger:=measurement`; it
//! takes joint states and wrench straight from the readers, see [`Intake`]), a receiver
//! for setpoints and re-arm (mio poll: validates, writes single-slot mailboxes), a
//! reporter (`/hybrid_smc/state` at `state_rate_hz`, `/diagnostics` at
//! `diagnostics_rate_hz`) and the ros2-client spinner. The control thread never takes a
//! lock across I/O and the control step allocates nothing; RustDDS allocates inside the
//! take of the samples and the write of the torque.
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
    noise_guard: Vec<f64> = "gains.noise_guard", DoubleArray, "[]", Check::Range(0.0, 1e3), false, "Singular-point detector minimum excursion per q1 joint (empty = none)";
    k2: f64 = "gains.k2", Double, "30.0", Check::Above(0.0, 1e6), true, "Force-loop gain K2 (v2 = +K2·sign(J2)·sign(λ−λd))";
    sign_j2: f64 = "gains.sign_j2", Double, "-1.0", Check::Range(-1.0, 1.0), false, "sign(J2) at the working configurations (+1 or -1)";
    first_order_gain: Vec<f64> = "gains.first_order_gain", DoubleArray, "[]", Check::Range(0.0, 1e5), false, "First-order baseline amplitude per q1 joint (law first_order)";
    tau_max: Vec<f64> = "limits.tau_max", DoubleArray, "[]", Check::Range(0.0, 1e5), false, "Torque limit per joint (N·m); empty = URDF effort limits";
    tau_rate_max: Vec<f64> = "limits.tau_rate_max", DoubleArray, "[]", Check::Range(0.0, 1e8), false, "Torque-rate limit per joint (N·m/s); empty = 1e4 each";
    force_min: f64 = "limits.force_min", Double, "0.0", Check::Range(0.0, 1e4), true, "Smallest accepted force setpoint (N)";
    force_max: f64 = "limits.force_max", Double, "60.0", Check::Range(0.0, 1e4), true, "Largest accepted force setpoint (N)";
    workspace: Vec<f64> = "limits.workspace", DoubleArray, "[-1.0, 1.0, -1.0, 1.0]", Check::Range(-100.0, 100.0), true, "Accepted tool targets on the plane: [x_min, x_max, y_min, y_max] (m)";
    ramp_min: f64 = "limits.ramp_time_min", Double, "0.0", Check::Range(0.0, 100.0), true, "Shortest accepted ramp time (s)";
    ramp_max: f64 = "limits.ramp_time_max", Double, "100.0", Check::Range(0.0, 1000.0), true, "Longest accepted (or stretched) ramp time (s)";
    force_rate_max: f64 = "limits.force_rate_max", Double, "500.0", Check::Above(0.0, 1e9), true, "Peak rate of λd along a setpoint ramp (N/s): 1.875·|Δλd|/ramp_time ≤ this (quintic ramp)";
    speed_max: f64 = "limits.speed_max", Double, "1.0", Check::Above(0.0, 1e3), true, "Peak speed of the tool target along a setpoint ramp (m/s, on the plane): 1.875·|Δp|/ramp_time ≤ this";
    ramp_policy: String = "limits.ramp_policy", Str, "stretch", Check::OneOf(&["stretch", "refuse"]), true, "A setpoint faster than limits.force_rate_max / limits.speed_max: stretch its ramp time to the shortest allowed one (refused only beyond limits.ramp_time_max), or refuse it (the previous setpoint stays)";
    contact_threshold: f64 = "contact_threshold", Double, "0.5", Check::Range(0.0, 1e4), false, "λ above this counts as contact (N)";
    sliding_threshold: f64 = "sliding_threshold", Double, "0.01", Check::Above(0.0, 1e3), false, "phase = sliding while max|s1| below this (rad/s)";
    sp_force: f64 = "setpoint.force", Double, "10.0", Check::Range(0.0, 1e4), false, "Initial force setpoint λd (N)";
    sp_ramp: f64 = "setpoint.ramp_time", Double, "0.3", Check::Range(0.0, 100.0), true, "Default ramp time of a new setpoint (s) (used when a message gives none)";
    sp_pitch: f64 = "setpoint.pitch", Double, "0.0", Check::Range(-3.2, 3.2), false, "Tool pitch ϑ = asin(−n·a) used for position setpoints (rad), when setpoint.keep_pitch is false";
    initial_tool: Vec<f64> = "setpoint.initial_tool", DoubleArray, "[]", Check::Range(-10.0, 10.0), false, "Initial position target [x, y, pitch] on the plane (m, m, rad); empty = hold the joint configuration found at start";
    gravity: Vec<f64> = "gravity", DoubleArray, "[0.0, 0.0, -9.81]", Check::Range(-100.0, 100.0), false, "Gravity of the nominal model (world, m/s²)";
    keep_pitch: bool = "setpoint.keep_pitch", Bool, "true", Check::Any, false, "Position setpoints keep the tool pitch measured at start";
    wrench_frame: String = "wrench.frame", Str, "sensor", Check::OneOf(&["sensor", "world"]), false, "Frame of /wrench: sensor (rotated with FK and wrench.sensor_rpy) or world";
    wrench_frame_id: String = "wrench.frame_id", Str, "", Check::Any, false, "Accepted header.frame_id of /wrench (empty = any)";
    sensor_rpy: Vec<f64> = "wrench.sensor_rpy", DoubleArray, "[0.0, 0.0, 0.0]", Check::Range(-7.0, 7.0), false, "tool_R_sensor as URDF roll-pitch-yaw (rad)";
    max_age: f64 = "watchdog.max_age", Double, "0.05", Check::Above(0.0, 10.0), false, "Watchdog: joint states / wrench older than this (s, monotonic clock since arrival) latch the fault joint_states_stale / wrench_stale (at least one period)";
    reaction: String = "watchdog.reaction", Str, "hold", Check::OneOf(&["hold", "freeze_last_torque", "zero_torque"]), false, "Safe reaction to stale data: hold (gravity-compensated joint hold, nominal model), freeze_last_torque, zero_torque (reached at the torque-rate limit)";
    check_wrench: bool = "watchdog.check_wrench", Bool, "true", Check::Any, false, "The watchdog also watches /wrench";
    auto_arm: bool = "safety.auto_arm", Bool, "true", Check::Any, false, "Start controlling by itself on the first fresh data (else hold until a re-arm request)";
    shutdown: String = "safety.shutdown", Str, "gravity", Check::OneOf(&["gravity", "zero", "freeze_last_torque"]), false, "Final command on SIGINT/SIGTERM: gravity g(q) of the nominal model, zero, or the last torque";
    hold_kp: Vec<f64> = "hold.kp", DoubleArray, "[]", Check::Range(0.0, 1e6), false, "Hold reaction stiffness per joint (N·m/rad); empty = derived from hold.bandwidth_rad_s";
    hold_kd: Vec<f64> = "hold.kd", DoubleArray, "[]", Check::Range(0.0, 1e5), false, "Hold reaction damping per joint (N·m·s/rad); empty = critically damped";
    hold_bw: f64 = "hold.bandwidth_rad_s", Double, "30.0", Check::Range(0.1, 1e5), false, "ω of the derived hold gains (rad/s), at most 0.2/T";
    check_joint_limits: bool = "limits.check_joint_limits", Bool, "true", Check::Any, false, "URDF joint position/velocity limits → safe stop (hold)";
    position_margin: f64 = "limits.position_margin", Double, "0.05", Check::Range(0.0, 1.0), false, "Position limit margin inside each URDF limit (rad or m)";
    velocity_factor: f64 = "limits.velocity_factor", Double, "1.0", Check::Range(0.01, 10.0), false, "Velocity limit = this × URDF velocity";
    law_failures: i64 = "limits.law_failures_to_fault", Int, "3", Check::Range(1.0, 1e6), false, "Consecutive periods without a usable law torque before the law_failure fault";
    contact_enabled: bool = "contact.enabled", Bool, "true", Check::Any, false, "Contact-loss detection (λ < contact_threshold for contact.loss_time_s → hold without force action)";
    contact_loss_time: f64 = "contact.loss_time_s", Double, "0.05", Check::Range(0.0, 10.0), false, "λ below contact_threshold this long (s) after contact was established = contact lost";
    contact_regain_time: f64 = "contact.regain_time_s", Double, "0.05", Check::Range(0.0, 10.0), false, "λ at or above contact_threshold this long (s) = contact (re-)established";
    contact_resume: String = "contact.resume", Str, "auto", Check::OneOf(&["auto", "rearm"]), false, "After a contact loss: resume by itself when contact returns (auto) or only on a re-arm request";
    stamp_future: f64 = "stamps.max_future_s", Double, "0.5", Check::Range(0.0, 1e6), false, "Reject a sample stamped more than this ahead of the stream's extrapolated clock (s)";
    stamp_past: f64 = "stamps.max_past_s", Double, "1.0", Check::Range(0.0, 1e6), false, "Reject a sample stamped more than this behind the stream's extrapolated clock (s)";
    stamp_resync: i64 = "stamps.resync_after", Int, "20", Check::Range(0.0, 1e6), false, "After this many consecutive non-decreasing backwards stamps of a stale stream, accept the new time base (publisher restarted); 0 = never";
    state_rate: f64 = "state_rate_hz", Double, "100.0", Check::Range(0.0, 1000.0), false, "Rate of /hybrid_smc/state (Hz; 0 = off)";
    diag_rate: f64 = "diagnostics_rate_hz", Double, "1.0", Check::Range(0.0, 100.0), false, "Rate of /diagnostics (Hz; 0 = off)";
    rt_priority: i64 = "rt.priority", Int, "-1", Check::Range(-1.0, 99.0), false, "SCHED_FIFO priority of the control thread (0 = normal scheduling; -1 = auto: 50 with trigger timer, 0 with trigger measurement, whose pace is the data's). Tried at start like ros2_control's controller manager: if refused, a warning, normal scheduling, reported in /diagnostics (rt.scheduling) unless rt.priority_required";
    rt_priority_required: bool = "rt.priority_required", Bool, "false", Check::Any, false, "Exit with an error (code 1) if SCHED_FIFO is refused instead of falling back to normal scheduling; --rt-priority N sets it";
    lock_memory: bool = "rt.lock_memory", Bool, "false", Check::Any, false, "mlockall at start; fails loudly if refused";
    cpu: i64 = "rt.cpu", Int, "-1", Check::Range(-1.0, 1023.0), false, "Pin the control thread to this CPU (-1 = no pinning)";
    cpu_affinity: String = "rt.cpu_affinity", Str, "", Check::Any, false, "Pin the control thread to these CPUs, e.g. \"0,2-3\" (empty = rt.cpu); --cpu-affinity LIST; fails loudly if refused";
    phase_lock: bool = "phase_lock.enabled", Bool, "true", Check::Any, false, "trigger:=timer: slew the tick phase (at most 1 % of a period per period) so the tick falls phase_lock.lead after the expected /joint_states arrival; free-running while the stream is absent or not at the control rate (or an integer fraction of it)";
    phase_lead: f64 = "phase_lock.lead", Double, "0.0001", Check::Range(0.0, 0.1), false, "Wanted time from the expected /joint_states arrival to the tick (s); at most a quarter period is used";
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
    /// The supervisor's state and counters (None before the control thread ran).
    pub safety: Option<safety::Status>,
    pub lambda: f64,
    /// The command sent last (after the supervisor's clamps).
    pub cmd: [f64; MAX_JOINTS],
}

/// What the control thread decided on a re-arm request (read by the `~/rearm` service).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RearmOutcome {
    /// The supervisor is `running` after the request.
    pub accepted: bool,
    /// It was `running` already (nothing to re-arm).
    pub already_running: bool,
    pub state: safety::State,
    /// Why it was refused (the supervisor's last refusal).
    pub refusal: Option<safety::RearmRefusal>,
}

impl Default for RearmOutcome {
    fn default() -> Self {
        RearmOutcome { accepted: false, already_running: false, state: safety::State::Inactive, refusal: None }
    }
}

impl RearmOutcome {
    /// The `std_srvs/srv/Trigger` answer `(success, message)`; `names` = model joint names.
    pub fn response(&self, names: &[String]) -> (bool, String) {
        if self.already_running {
            return (true, "already running (nothing to re-arm)".into());
        }
        if self.accepted {
            return (true, "re-armed: running (control law restarted bumplessly)".into());
        }
        let state = match self.state.fault() {
            Some(f) => format!("faulted:{}", f.name()),
            None => self.state.name().to_string(),
        };
        let why = match self.refusal {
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
}

/// What the receiver checks a new setpoint against (live-settable: `ros2 param set`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetpointRules {
    pub lim: safety::SetpointLimits,
    /// Ramp time of the topic setpoints that carry none (`setpoint.ramp_time`).
    pub default_ramp: f64,
}

/// The tool target (x, y) of a setpoint, if it is a point on the plane.
fn tool_xy(t: &hybrid::Target) -> Option<[f64; 2]> {
    match *t {
        hybrid::Target::Tool { x, y, .. } => Some([x, y]),
        _ => None,
    }
}

/// The receiver's check of a merged setpoint `new` (about to replace the current one):
/// force range, workspace, ramp time and the ramp rates ([`safety::SetpointLimits::check_setpoint`])
/// from the controller's current force reference and measured tool position (the newest
/// state snapshot; before the law started: the current setpoint's force, no speed
/// check — the control thread re-checks the ramp when it (re)starts the law). Accepted:
/// `new.ramp_time` may be stretched. Refused: counted per reason (`rejected.*` and the
/// safety counter), logged at a limited rate; the caller keeps the old setpoint.
#[allow(clippy::too_many_arguments)]
fn admit_setpoint(
    rules: &SetpointRules, snap: &Mailbox<Snapshot>, cur: &hybrid::Setpoint, new: &mut hybrid::Setpoint, c: &Counters,
    sc: &safety::SharedCounters, log: &mut safety::CounterLogLimiter, what: &str,
) -> bool {
    let (seq, s) = snap.get();
    let known = seq != 0 && s.started;
    let from_force = if known { s.diag.lambda_d } else { cur.lambda_d };
    let from_pos = if known { [s.tool[0], s.tool[1]] } else { [f64::NAN; 2] };
    match rules.lim.check_setpoint(from_force, new.lambda_d, from_pos, tool_xy(&new.target), new.ramp_time) {
        Ok(r) => {
            if let Some(by) = r.stretched_by {
                sc.bump(safety::Counter::SetpointRampStretched);
                if let Some(k) = log.allow_counter(safety::Counter::SetpointRampStretched, rt::now_ns()) {
                    tracing::info!(
                        requested_s = new.ramp_time, stretched_s = r.ramp_time, limit = by.name(), suppressed = k,
                        "{what}: ramp stretched to {:.3} s to keep limits.force_rate_max = {} N/s and limits.speed_max = {} m/s",
                        r.ramp_time, rules.lim.max_force_rate, rules.lim.max_speed
                    );
                }
            }
            new.ramp_time = r.ramp_time;
            true
        }
        Err(k) => {
            sc.bump(k);
            let l = &rules.lim;
            let (reason, why) = match k {
                safety::Counter::SetpointNonFinite => (Reject::SetpointNonFinite, "a value is NaN/Inf".to_string()),
                safety::Counter::SetpointForceRange => (Reject::SetpointOutOfLimits, format!("force {} outside [{}, {}] (limits.force_min/max)", new.lambda_d, l.force_min, l.force_max)),
                safety::Counter::SetpointWorkspace => (Reject::SetpointOutOfLimits, format!("target {:?} outside the workspace {:?} (limits.workspace)", tool_xy(&new.target), l.workspace)),
                safety::Counter::SetpointRampTime => (Reject::SetpointOutOfLimits, format!("ramp time {} outside [{}, {}] s (limits.ramp_time_min/max)", new.ramp_time, l.ramp_time_min, l.ramp_time_max)),
                other => {
                    let (need, _) = l.min_ramp_time(new.lambda_d - from_force, tool_xy(&new.target).map_or(0.0, |p| ((p[0] - from_pos[0]).powi(2) + (p[1] - from_pos[1]).powi(2)).sqrt()));
                    (Reject::SetpointRate, format!("{}: needs a ramp of {need:.3} s (requested {} s, limits.ramp_policy {:?}, limits.ramp_time_max {} s)", other.name(), new.ramp_time, l.ramp_policy, l.ramp_time_max))
                }
            };
            c.reject(reason, &format!("{what} refused, the previous setpoint stays: {why}"));
            false
        }
    }
}

/// Wrench sample after frame checks (force still in the sensor frame).
#[derive(Debug, Clone, Copy, Default)]
pub struct WrenchSample {
    pub stamp: f64,
    pub arrival_ns: i64,
    pub force: [f64; 3],
}

/// Shared statistics.
pub struct Stats {
    pub lateness: Hist,
    pub compute: Hist,
    pub age: Hist,
    pub overruns: AtomicU64,
    pub steps: AtomicU64,
    pub counters: Counters,
    /// Stamp checks of the receiver (safety::Counter::Stamp*).
    pub stamps: safety::SharedCounters,
    /// Phase lock following the joint-state stream, and the tick's distance from
    /// (expected arrival + lead), ns.
    pub phase_locked: AtomicBool,
    pub phase_error_ns: std::sync::atomic::AtomicI64,
    /// Joint states: the publisher's write call → RustDDS's receive here (source and
    /// receive stamps, both CLOCK_REALTIME of this machine), and receive → taken by the
    /// control thread. Where the arrival → torque latency and the round trip go.
    pub js_transit: Hist,
    pub js_handoff: Hist,
    /// What the control thread got for `rt.*` (set once at its start; /diagnostics
    /// `rt.scheduling`), e.g. "SCHED_FIFO priority 50" or the refusal.
    pub scheduling: std::sync::OnceLock<String>,
}

fn usage() -> String {
    format!(
        "usage: hybrid-smc controller [--print-params | --print-params-yaml | --print-qos] [--rt-priority N] [--lock-memory] [--cpu-affinity LIST] [--ros-args -p name:=value --params-file FILE -r __ns:=/ns -r __node:=name -r from:=to]\n\nParameters:\n{}",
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
    // real-time flags (override rt.* parameters): --rt-priority N, --lock-memory, --cpu-affinity LIST
    let mut rt_prio: Option<i64> = None;
    let mut lock = false;
    let mut affinity: Option<String> = None;
    let mut i = 0;
    while i < ra.other.len() {
        let o = ra.other[i].as_str();
        let next = |i: usize| ra.other.get(i + 1).cloned().ok_or_else(|| (format!("{o} needs a value\n{}", usage()), 2u8));
        match o {
            "--help" | "-h" => return Err((usage(), 0)),
            "--print-params" => return Err((params::markdown(CONTROLLER_PARAMS), 0)),
            "--print-params-yaml" => return Err((params::yaml_file(NODE_NAME, CONTROLLER_PARAMS), 0)),
            "--print-qos" => return Err((qos::docs().to_string(), 0)),
            "--rt-priority" => {
                let v = next(i)?;
                let n: i64 = v.parse().map_err(|_| (format!("--rt-priority: '{v}' is not an integer in [1, 99]"), 2u8))?;
                if !(1..=99).contains(&n) {
                    return Err((format!("--rt-priority: {n} is not allowed; allowed: [1, 99]"), 2));
                }
                rt_prio = Some(n);
                i += 1;
            }
            "--lock-memory" => lock = true,
            "--cpu-affinity" => {
                let v = next(i)?;
                rt::parse_cpu_list(&v).map_err(|e| (format!("--cpu-affinity: {e}"), 2u8))?;
                affinity = Some(v);
                i += 1;
            }
            _ => return Err((format!("unknown argument '{o}'\n{}", usage()), 2)),
        }
        i += 1;
    }
    let fqn = fqn(&ra, NODE_NAME);
    let vals = params::resolve(CONTROLLER_PARAMS, &ra, &fqn, "").map_err(|e| (e.to_string(), 2))?;
    let mut p = ControllerParams::from_values(&vals).map_err(|e| (e.to_string(), 2))?;
    if let Some(n) = rt_prio {
        // asked for on the command line: a refusal is fatal
        p.rt_priority = n;
        p.rt_priority_required = true;
    }
    if lock {
        p.lock_memory = true;
    }
    if let Some(a) = affinity {
        p.cpu_affinity = a;
    }
    if !p.cpu_affinity.is_empty() {
        rt::parse_cpu_list(&p.cpu_affinity).map_err(|e| (format!("parameter 'rt.cpu_affinity': {e}"), 2u8))?;
    }
    let (cfg, model, plane) = build_config(&p).map_err(|e| (e, 2))?;
    let scfg = safety_config(&p, &cfg);
    safety::Supervisor::new(&scfg, &model).map_err(|e| (translate_safety_error(e), 2))?;
    Ok((ra, p, cfg, model, plane, vals))
}

/// A `safety::ConfigError` names the supervisor's key; name the node parameter instead.
pub(crate) fn translate_safety_error(e: safety::ConfigError) -> String {
    let k = e.key.strip_prefix("safety.").unwrap_or(&e.key);
    let param = match k {
        "period_s" => "rate_hz".to_string(),
        "watchdog.max_age_periods" => "watchdog.max_age".to_string(),
        "contact.threshold_n" => "contact_threshold".to_string(),
        "setpoints.max_force_rate" => "limits.force_rate_max".to_string(),
        "setpoints.max_speed" => "limits.speed_max".to_string(),
        k if k.starts_with("setpoints.") => format!("limits.{}", &k["setpoints.".len()..]),
        _ => k.to_string(),
    };
    format!("parameter '{param}': {} is not allowed; allowed: {} (safety supervisor key '{}')", e.value, e.allowed, e.key)
}

/// The supervisor's configuration from the node parameters (docs/SAFETY.md, Wiring).
#[allow(clippy::field_reassign_with_default)]
pub fn safety_config(p: &ControllerParams, cfg: &hybrid::ControllerConfig) -> safety::SafetyConfig {
    use safety::{ContactResume, Reaction, ShutdownCommand};
    let mut s = safety::SafetyConfig::default();
    s.period_s = 1.0 / p.rate_hz;
    s.auto_arm = p.auto_arm;
    s.watchdog.max_age_periods = (p.max_age * p.rate_hz).max(1.0);
    s.watchdog.check_wrench = p.check_wrench;
    s.watchdog.reaction = match p.reaction.as_str() {
        "freeze_last_torque" => Reaction::FreezeLastTorque,
        "zero_torque" => Reaction::ZeroTorque,
        _ => Reaction::Hold,
    };
    s.hold.kp = p.hold_kp.clone();
    s.hold.kd = p.hold_kd.clone();
    s.hold.bandwidth_rad_s = p.hold_bw;
    s.limits.tau_max = cfg.tau_max.clone();
    s.limits.tau_rate_max = cfg.tau_rate_max.clone();
    s.limits.check_joint_limits = p.check_joint_limits;
    s.limits.position_margin = p.position_margin;
    s.limits.velocity_factor = p.velocity_factor;
    s.limits.law_failures_to_fault = p.law_failures.clamp(0, u32::MAX as i64) as u32;
    s.contact.enabled = p.contact_enabled;
    s.contact.threshold_n = p.contact_threshold;
    s.contact.loss_time_s = p.contact_loss_time;
    s.contact.regain_time_s = p.contact_regain_time;
    s.contact.resume = if p.contact_resume == "rearm" { ContactResume::Rearm } else { ContactResume::Auto };
    s.setpoints = setpoint_limits(p);
    s.stamps.max_future_s = p.stamp_future;
    s.stamps.max_past_s = p.stamp_past;
    s.stamps.resync_after = p.stamp_resync.clamp(0, u32::MAX as i64) as u32;
    s.shutdown = match p.shutdown.as_str() {
        "zero" => ShutdownCommand::Zero,
        "freeze_last_torque" => ShutdownCommand::FreezeLastTorque,
        _ => ShutdownCommand::Gravity,
    };
    s
}

/// The setpoint limits from the node parameters (`limits.force_*`, `workspace`,
/// `ramp_time_*`, `force_rate_max`, `speed_max`, `ramp_policy`).
pub fn setpoint_limits(p: &ControllerParams) -> safety::SetpointLimits {
    let mut l = safety::SetpointLimits {
        force_min: p.force_min,
        force_max: p.force_max,
        ramp_time_min: p.ramp_min,
        ramp_time_max: p.ramp_max,
        max_force_rate: p.force_rate_max,
        max_speed: p.speed_max,
        ramp_policy: if p.ramp_policy == "refuse" { safety::RampPolicy::Refuse } else { safety::RampPolicy::Stretch },
        ..Default::default()
    };
    if p.workspace.len() == 4 {
        l.workspace = [p.workspace[0], p.workspace[1], p.workspace[2], p.workspace[3]];
    }
    l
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
    if !(p.sp_ramp >= p.ramp_min && p.sp_ramp <= p.ramp_max) {
        return Err(format!("parameter 'setpoint.ramp_time': {} is outside [limits.ramp_time_min, limits.ramp_time_max] = [{}, {}]", p.sp_ramp, p.ramp_min, p.ramp_max));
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
    rt::set_default_thread_stack();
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
    sp_force: Subscription<msgs::Float64>,
    sp_pos: Subscription<msgs::PointStamped>,
    sp_joint: Subscription<msgs::Float64MultiArray>,
    sp_hyb: Subscription<msgs::HybridSetpoint>,
    rearm: Subscription<msgs::Empty>,
}

fn run(ra: RosArgs, p: ControllerParams, cfg: hybrid::ControllerConfig, model: arm::Model, plane: arm::Plane, vals: params::Values) -> Result<(), (String, u8)> {
    let ctl = hybrid::Controller::new(cfg.clone(), Some(model.clone()), plane).map_err(|e| (format!("controller configuration: {e}"), 2))?;
    let scfg = safety_config(&p, &cfg);
    let sup = safety::Supervisor::new(&scfg, &model).map_err(|e| (translate_safety_error(e), 2))?;
    tracing::info!(
        reaction = %p.reaction, max_age_s = p.max_age, check_wrench = p.check_wrench, auto_arm = p.auto_arm,
        contact = p.contact_enabled, joint_limits = p.check_joint_limits, shutdown = %p.shutdown,
        tau_max = ?sup.tau_max(), "safety supervisor configured"
    );
    let mut lp = Loop::new(ctl, sup, model, &plane, &p);
    let rearm_box = Arc::new(Mailbox::new(RearmOutcome::default()));
    lp.attach_rearm_outcome(rearm_box.clone());
    if p.lock_memory {
        rt::lock_memory().map_err(|e| (format!("rt.lock_memory: mlockall refused: {e}"), 2))?;
        tracing::info!("memory locked (mlockall)");
    }
    let name = ra.node_name(NODE_NAME).to_string();
    let rules_box = Arc::new(Mailbox::new(SetpointRules { lim: setpoint_limits(&p), default_ramp: p.sp_ramp }));
    let live_box = Arc::new(crate::live::LiveBox::new(crate::live::live_control(&p, &cfg)));
    lp.attach_live(live_box.clone());
    let live: Arc<dyn params::LiveParams> = Arc::new(crate::live::ControllerLive::new(vals.clone(), p.clone(), cfg.clone(), rules_box.clone(), live_box.clone()));
    let rules = params::ParamRules::new(CONTROLLER_PARAMS, &vals, Some(live));
    let (ctx, mut node) = dds::open_node(&ra, NODE_NAME, rules.node_options()).map_err(|e| (e, 1))?;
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
    let js_sub = sub!(msgs::JointState, "joint_states", "sensor_msgs", "JointState", qos::SENSOR_READER);
    let wr_sub = sub!(msgs::WrenchStamped, "wrench", "geometry_msgs", "WrenchStamped", qos::SENSOR_READER);
    let io = Io {
        sp_force: sub!(msgs::Float64, "hybrid_smc/force_setpoint", "std_msgs", "Float64", qos::RELIABLE10),
        sp_pos: sub!(msgs::PointStamped, "hybrid_smc/position_setpoint", "geometry_msgs", "PointStamped", qos::RELIABLE10),
        sp_joint: sub!(msgs::Float64MultiArray, "hybrid_smc/joint_setpoint", "std_msgs", "Float64MultiArray", qos::RELIABLE10),
        sp_hyb: sub!(msgs::HybridSetpoint, "hybrid_smc/setpoint", "hybrid_smc_msgs", "HybridSetpoint", qos::RELIABLE10),
        rearm: sub!(msgs::Empty, "hybrid_smc/rearm", "std_msgs", "Empty", qos::RELIABLE10),
    };
    let cmd_pub: Publisher<Float64MultiArrayOut> = publ!(Float64MultiArrayOut, "effort_controller/commands", "std_msgs", "Float64MultiArray", qos::RELIABLE10);
    let state_pub: Publisher<ControllerState> = publ!(ControllerState, "hybrid_smc/state", "hybrid_smc_msgs", "ControllerState", qos::RELIABLE10);
    let diag_pub: Publisher<DiagnosticArray> = publ!(DiagnosticArray, "/diagnostics", "diagnostic_msgs", "DiagnosticArray", qos::RELIABLE10);
    let rearm_server = crate::trigger_service::TriggerServer::new(&ctx, &mut node, &t("~/rearm")).map_err(e)?;
    let param_services = crate::param_service::ParamServices::new(&ctx, &mut node, &fqn(&ra, NODE_NAME), rules).map_err(e)?;

    let stop = dds::stop_flag();
    let spinner = dds::spawn_spinner(&mut node, stop.clone()).map_err(e)?;
    // shared with the parameter services' thread (get/set through ros2-client's store)
    let node = Arc::new(node);
    let param_thread = param_services.spawn(node.clone(), stop.clone()).map_err(e)?;

    let stats = Arc::new(Stats {
        lateness: Hist::new(),
        compute: Hist::new(),
        age: Hist::new(),
        overruns: AtomicU64::new(0),
        steps: AtomicU64::new(0),
        counters: Counters::default(),
        stamps: safety::SharedCounters::default(),
        phase_locked: AtomicBool::new(false),
        phase_error_ns: std::sync::atomic::AtomicI64::new(0),
        js_transit: Hist::new(),
        js_handoff: Hist::new(),
        scheduling: std::sync::OnceLock::new(),
    });
    let intake = Intake::new(js_sub, wr_sub, cfg.joint_names.clone(), &p, stats.clone());
    let sp_box: Arc<Mailbox<hybrid::Setpoint>> = Arc::new(Mailbox::new(hybrid::Setpoint::joint(p.sp_force, &[], p.sp_ramp)));
    let snap_box = Arc::new(Mailbox::new(Snapshot::default()));
    let pitch_cell = Arc::new(AtomicU64::new(p.sp_pitch.to_bits()));
    let rearm_flag = Arc::new(AtomicBool::new(false));

    tracing::info!(
        node = %fqn(&ra, NODE_NAME), rate_hz = p.rate_hz, trigger = %p.trigger, domain = dds::domain_id().unwrap_or(0),
        joints = ?cfg.joint_names, "controller configured"
    );

    // receiver
    let rx = {
        let (stop, stats, sb) = (stop.clone(), stats.clone(), sp_box.clone());
        let names = cfg.joint_names.clone();
        let q2i = cfg.q2_index().unwrap_or(0);
        let pc = pitch_cell.clone();
        let rf = rearm_flag.clone();
        let (rules, snap) = (rules_box.clone(), snap_box.clone());
        std::thread::Builder::new()
            .name("ros-receive".into())
            .spawn(move || receiver(io, names, q2i, pc, stop, stats, sb, rf, rules, snap))
            .map_err(|x| e(x.to_string()))?
    };
    // ~/rearm service
    let srv = {
        let (stop, rf, rb) = (stop.clone(), rearm_flag.clone(), rearm_box.clone());
        let names = cfg.joint_names.clone();
        rearm_server.spawn("ros-rearm", stop, move || rearm_answer(&rf, &rb, &names, Duration::from_secs(1))).map_err(e)?
    };
    // reporter
    let rep = {
        let (stop, stats, snap, live) = (stop.clone(), stats.clone(), snap_box.clone(), live_box.clone());
        let p = p.clone();
        let n1 = cfg.n() - 1;
        std::thread::Builder::new()
            .name("ros-report".into())
            .spawn(move || reporter(state_pub, diag_pub, p, n1, stop, stats, snap, live))
            .map_err(|x| e(x.to_string()))?
    };
    // control thread
    let ctl_thread = {
        let (stop, stats) = (stop.clone(), stats.clone());
        let (sb, snap) = (sp_box.clone(), snap_box.clone());
        let p2 = p.clone();
        let pc = pitch_cell.clone();
        let rf = rearm_flag.clone();
        std::thread::Builder::new()
            .name("control".into())
            .spawn(move || control_loop(lp, plane, p2, pc, cmd_pub, stop, stats, intake, sb, snap, rf))
            .map_err(|x| e(x.to_string()))?
    };
    let ctl_result = ctl_thread.join().unwrap_or(Err("control thread panicked".into()));
    stop.store(true, Ordering::SeqCst);
    let _ = rx.join();
    let _ = srv.join();
    let _ = param_thread.join();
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
    ctl_result.map_err(|m| (m, 1))
}

#[allow(clippy::too_many_arguments)]
fn receiver(
    mut io: Io, names: Vec<String>, q2i: usize, pitch: Arc<AtomicU64>, stop: Arc<AtomicBool>, stats: Arc<Stats>,
    sb: Arc<Mailbox<hybrid::Setpoint>>, rearm: Arc<AtomicBool>, rules: Arc<Mailbox<SetpointRules>>, snap: Arc<Mailbox<Snapshot>>,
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
    let ok = reg.register(&mut io.sp_force, Token(2), Interest::READABLE).is_ok()
        && reg.register(&mut io.sp_pos, Token(3), Interest::READABLE).is_ok()
        && reg.register(&mut io.sp_joint, Token(4), Interest::READABLE).is_ok()
        && reg.register(&mut io.sp_hyb, Token(5), Interest::READABLE).is_ok()
        && reg.register(&mut io.rearm, Token(6), Interest::READABLE).is_ok();
    if !ok {
        tracing::error!("cannot register subscriptions with mio");
        stop.store(true, Ordering::SeqCst);
        return;
    }
    let mut events = Events::with_capacity(64);
    let n1 = names.len() - 1;
    let c = &stats.counters;
    let sc = &stats.stamps;
    // current setpoint (merged from the partial setpoint topics)
    let current = |sb: &Mailbox<hybrid::Setpoint>| sb.get();
    let mut log = safety::CounterLogLimiter::new(5);
    while !stop.load(Ordering::Relaxed) {
        if poll.poll(&mut events, Some(Duration::from_millis(100))).is_err() {
            continue;
        }
        // Drain every reader every wake-up (edge-triggered; cheap when empty).
        loop {
            let mut any = false;
            while let Ok(Some((m, _))) = io.sp_force.take() {
                any = true;
                if !m.data.is_finite() {
                    c.reject(Reject::SetpointNonFinite, &m.data);
                } else {
                    let (_, r) = rules.get();
                    let (_, cur) = current(&sb);
                    let mut sp = cur;
                    sp.lambda_d = m.data;
                    sp.ramp_time = r.default_ramp;
                    if admit_setpoint(&r, &snap, &cur, &mut sp, c, sc, &mut log, "force setpoint") {
                        tracing::info!(force = m.data, ramp_s = sp.ramp_time, "force setpoint");
                        sb.put(sp);
                    }
                }
            }
            while let Ok(Some((m, _))) = io.sp_pos.take() {
                any = true;
                let (x, y) = (m.point.x, m.point.y);
                if !(x.is_finite() && y.is_finite() && m.point.z.is_finite()) {
                    c.reject(Reject::SetpointNonFinite, &format!("{:?}", m.point));
                } else {
                    let (_, r) = rules.get();
                    let (_, cur) = current(&sb);
                    let mut sp = cur;
                    sp.target = hybrid::Target::Tool { x, y, pitch: f64::from_bits(pitch.load(Ordering::Relaxed)) };
                    sp.ramp_time = r.default_ramp;
                    if admit_setpoint(&r, &snap, &cur, &mut sp, c, sc, &mut log, "position setpoint") {
                        tracing::info!(x, y, ramp_s = sp.ramp_time, "position setpoint");
                        sb.put(sp);
                    }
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
                    let new = hybrid::Setpoint::joint(sp.lambda_d, &m.data, rules.get().1.default_ramp);
                    tracing::info!(q1d = ?m.data, "joint setpoint");
                    sb.put(new);
                }
            }
            while let Ok(Some((m, _))) = io.sp_hyb.take() {
                any = true;
                let (x, y) = (m.position.x, m.position.y);
                if !(x.is_finite() && y.is_finite() && m.force.is_finite() && m.ramp_time.is_finite()) {
                    c.reject(Reject::SetpointNonFinite, &format!("{m:?}"));
                } else {
                    let (_, r) = rules.get();
                    let (_, cur) = current(&sb);
                    // ramp_time 0 = the default ramp; negative is refused (ramp-time range)
                    let ramp = if m.ramp_time == 0.0 { r.default_ramp } else { m.ramp_time };
                    let mut sp = hybrid::Setpoint { lambda_d: m.force, target: hybrid::Target::Tool { x, y, pitch: f64::from_bits(pitch.load(Ordering::Relaxed)) }, ramp_time: ramp };
                    if admit_setpoint(&r, &snap, &cur, &mut sp, c, sc, &mut log, "hybrid setpoint") {
                        tracing::info!(x, y, force = m.force, ramp_s = sp.ramp_time, "hybrid setpoint");
                        sb.put(sp);
                    }
                }
            }
            while let Ok(Some(_)) = io.rearm.take() {
                any = true;
                tracing::info!("re-arm requested (hybrid_smc/rearm)");
                rearm.store(true, Ordering::Relaxed);
            }
            if !any {
                break;
            }
        }
    }
}

/// One `~/rearm` request (std_srvs/srv/Trigger, served by `crate::trigger_service` in
/// both request layouts): raises the same flag as the `hybrid_smc/rearm` topic, then
/// waits until the control thread has decided it (`Loop::period` puts a
/// [`RearmOutcome`]) and answers with the actual outcome.
fn rearm_answer(flag: &AtomicBool, out: &Mailbox<RearmOutcome>, names: &[String], answer_within: Duration) -> (bool, String) {
    let (s0, _) = out.get();
    flag.store(true, Ordering::Relaxed);
    let (s1, o) = out.wait_newer(s0, answer_within);
    if s1 == s0 {
        (false, format!("no answer from the control thread within {:.1} s", answer_within.as_secs_f64()))
    } else {
        o.response(names)
    }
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
    fn new(js: Subscription<msgs::JointState>, wr: Subscription<msgs::WrenchStamped>, names: Vec<String>, p: &ControllerParams, stats: Arc<Stats>) -> Intake {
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
    /// joint sample was accepted. A sample that fails to deserialise is skipped (RustDDS
    /// advances past it); at most 64 per reader per call.
    pub fn drain(&mut self) -> bool {
        let mut new_js = false;
        let c = &self.stats.counters;
        let sc = &self.stats.stamps;
        for _ in 0..64 {
            let (m, info) = match self.js.take() {
                Ok(Some(x)) => x,
                Ok(None) => break,
                Err(_) => continue,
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
                Err(_) => continue,
            };
            let arrival = Self::arrival(&info);
            let f = [m.wrench.force.x, m.wrench.force.y, m.wrench.force.z];
            let tq = [m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z];
            let t = m.header.stamp.as_secs();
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
                        self.wrench = (self.wrench.0 + 1, WrenchSample { stamp: t, arrival_ns: arrival, force: f });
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
    fn register(&mut self, js_poll: &Poll, wr_poll: &Poll) -> std::io::Result<()> {
        js_poll.registry().register(&mut self.js, Token(0), Interest::READABLE)?;
        wr_poll.registry().register(&mut self.wr, Token(1), Interest::READABLE)
    }

    /// Lock-step: waits until a joint sample newer than `seen` and the wrench of the same
    /// sample (published just before the joint state; at most 20 ms more) are in, or
    /// `timeout` passes without a new joint sample. Sleeps on the joint-state reader
    /// only (the wrench normally came in just before it: one wake-up per step, not
    /// two), then on the wrench reader if that one is behind.
    fn wait_newer(&mut self, polls: &mut (Poll, Poll), events: &mut Events, seen: u64, timeout: Duration) {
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

/// `rt.priority` as applied: -1 (auto, the default) is 50 for the timer trigger and 0
/// (normal scheduling) for the measurement trigger. A lock-step loop has no period of
/// its own to keep, and there SCHED_FIFO cost throughput on this 2-core VM: the RustDDS
/// threads it wakes (normal priority) received 4× later at p50, ≈ 1 ms at p99, and the
/// back-to-back lock-step rate fell from ≈ 12,000 to 800–2,800 steps/s
/// (docs/BENCHMARKS.md). An explicit value applies in both modes.
pub fn effective_rt_priority(rt_priority: i64, trigger: &str) -> i64 {
    match rt_priority {
        p if p >= 0 => p,
        _ if trigger == "measurement" => 0,
        _ => 50,
    }
}

/// Applies the `rt.*` options to the calling (control) thread; Err = refused (fatal).
/// SCHED_FIFO is tried by default (`rt.priority` 50, as ros2_control's controller
/// manager does): beside CPU-bound work a normally scheduled loop is preempted
/// mid-period (docs/BENCHMARKS.md, "Under a CPU-bound load"). Refused (no CAP_SYS_NICE,
/// no rtprio rlimit, a container) it falls back to normal scheduling with a warning,
/// unless `rt.priority_required` / `--rt-priority`. Returns what is in effect.
fn apply_rt(p: &ControllerParams) -> Result<String, String> {
    if !rt::set_timer_slack_1ns() {
        tracing::warn!("prctl(PR_SET_TIMERSLACK, 1) refused");
    }
    let prio = effective_rt_priority(p.rt_priority, &p.trigger);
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

/// Per-period work of the control thread that does not depend on DDS: feeds the
/// supervisor, steps the law when allowed, returns the command to publish. Kept apart
/// from I/O so that the counting-allocator test can drive it.
pub struct Loop {
    pub ctl: hybrid::Controller,
    pub sup: safety::Supervisor,
    model: arm::Model,
    data: arm::Data,
    normal: Vector3<f64>,
    tool_r_sensor: Matrix3<f64>,
    sensor_frame: bool,
    initial_tool: Option<[f64; 3]>,
    keep_pitch: bool,
    sp_ramp: f64,
    n: usize,
    tau: [f64; MAX_JOINTS],
    have_tau: bool,
    last_step_seq: u64,
    started_once: bool,
    sp_seen: u64,
    sp: hybrid::Setpoint,
    fresh_target: bool,
    pub lambda: f64,
    /// Outcome of each re-arm request, for the `~/rearm` service (None: not served).
    rearm_out: Option<Arc<Mailbox<RearmOutcome>>>,
    /// Ramp-rate limits re-applied when a setpoint is adopted (backstop of the receiver's
    /// check: exact reference, and the law (re)starts from the measured state).
    sp_rate: safety::SetpointLimits,
    period_s: f64,
    /// Run-time parameter changes (gains, ramp-rate limits), applied between steps.
    live: Option<Arc<crate::live::LiveBox>>,
    live_seen: u64,
}

/// What one period produced.
#[derive(Debug, Clone, Copy)]
pub struct Period {
    pub publish: bool,
    pub stepped: bool,
    pub decision: safety::Decision,
}

impl Loop {
    pub fn new(ctl: hybrid::Controller, sup: safety::Supervisor, model: arm::Model, plane: &arm::Plane, p: &ControllerParams) -> Loop {
        let n = model.nv();
        Loop {
            ctl,
            sup,
            data: arm::Data::new(&model),
            model,
            normal: plane.normal,
            tool_r_sensor: rpy(&p.sensor_rpy),
            sensor_frame: p.wrench_frame == "sensor",
            initial_tool: (p.initial_tool.len() == 3).then(|| [p.initial_tool[0], p.initial_tool[1], p.initial_tool[2]]),
            keep_pitch: p.keep_pitch,
            sp_ramp: p.sp_ramp,
            n,
            tau: [0.0; MAX_JOINTS],
            have_tau: false,
            last_step_seq: 0,
            started_once: false,
            sp_seen: 0,
            sp: hybrid::Setpoint::joint(p.sp_force, &[], p.sp_ramp),
            fresh_target: false,
            lambda: 0.0,
            rearm_out: None,
            sp_rate: setpoint_limits(p),
            period_s: 1.0 / p.rate_hz,
            live: None,
            live_seen: 0,
        }
    }

    /// New gains and ramp-rate limits from `ros2 param set` arrive here; each period
    /// checks the version (one atomic load) and applies a new value before the step.
    pub fn attach_live(&mut self, b: Arc<crate::live::LiveBox>) {
        self.live = Some(b);
    }

    /// Applies a pending run-time parameter change (between two steps; allocation-free).
    fn apply_live(&mut self) {
        let Some(lc) = self.live.as_ref().and_then(|b| b.newer(&mut self.live_seen)) else { return };
        self.sp_rate = lc.sp_rate;
        let r = self.ctl.set_gains(&lc.gains);
        if let Some(b) = &self.live {
            match r {
                Ok(true) => b.applied.fetch_add(1, Ordering::Relaxed),
                Ok(false) => 0,
                Err(_) => b.refused.fetch_add(1, Ordering::Relaxed),
            };
        }
    }

    /// Stretches the adopted setpoint's ramp time when its quintic would exceed
    /// `limits.force_rate_max` / `limits.speed_max` from where the reference starts:
    /// `from_lambda` (the current λd reference, or the measured λ after a law (re)start)
    /// and the measured tool position (FK of this period). A margin of 1 % + one period
    /// keeps the receiver's own stretch (from a slightly older snapshot) from being
    /// re-stretched. Counted `setpoint_ramp_stretched`. Allocation-free.
    fn limit_ramp(&mut self, from_lambda: f64) {
        let t = &self.data.tool_position;
        let d_pos = tool_xy(&self.sp.target).map_or(0.0, |[x, y]| ((x - t.x).powi(2) + (y - t.y).powi(2)).sqrt());
        let (need, _) = self.sp_rate.min_ramp_time(self.sp.lambda_d - from_lambda, d_pos);
        if need.is_finite() && need > self.sp.ramp_time * 1.01 + self.period_s {
            self.sp.ramp_time = need;
            self.sup.counters_mut().bump(safety::Counter::SetpointRampStretched);
        }
    }

    /// After each period with a re-arm request, the outcome is put here (the `~/rearm`
    /// service waits for it). Allocation-free: a `Copy` value into a single-slot mailbox.
    pub fn attach_rearm_outcome(&mut self, m: Arc<Mailbox<RearmOutcome>>) {
        self.rearm_out = Some(m);
    }

    fn report_rearm(&self, was_running: bool, d: &safety::Decision) {
        if let Some(m) = &self.rearm_out {
            let running = d.state == safety::State::Running;
            m.put(RearmOutcome {
                accepted: running,
                already_running: running && was_running,
                state: d.state,
                refusal: if running { None } else { self.sup.last_refusal() },
            });
        }
    }

    pub fn setpoint(&self) -> &hybrid::Setpoint {
        &self.sp
    }
    pub fn data(&self) -> &arm::Data {
        &self.data
    }

    /// One control period: `js` / `w` the newest validated samples (`seq == 0`: none
    /// yet), `now` the monotonic clock. The command to send is `self.sup.last_command()`
    /// when `publish`.
    #[allow(clippy::too_many_arguments)]
    pub fn period(
        &mut self, now: i64, seq: u64, js: &JointSample, w: &WrenchSample, rearm: bool, sb: &Mailbox<hybrid::Setpoint>, pitch: &AtomicU64,
        counters: &Counters,
    ) -> Period {
        let n = self.n;
        self.apply_live();
        let was_running = rearm && self.sup.state() == safety::State::Running;
        if rearm {
            self.sup.request_rearm();
        }
        // λ along the normal from the sensor-frame force, FK at the newest q
        if seq != 0 {
            arm::forward_kinematics(&self.model, &mut self.data, &js.q[..n]);
            let fs = Vector3::new(w.force[0], w.force[1], w.force[2]);
            let fw = if self.sensor_frame { self.data.tool_rotation * self.tool_r_sensor * fs } else { fs };
            self.lambda = self.normal.dot(&fw);
        }
        let input = safety::Input {
            now_ns: now,
            joints: (seq != 0).then(|| safety::Joints { q: &js.q[..n], v: &js.v[..n], arrival_ns: js.arrival_ns }),
            wrench: (w.arrival_ns != 0 && seq != 0).then_some(safety::Wrench { lambda: self.lambda, arrival_ns: w.arrival_ns }),
        };
        let d = self.sup.begin(&input);
        if rearm {
            self.report_rearm(was_running, &d);
        }
        let mut stepped = false;
        let mut law_ok = false;
        if d.run_law {
            let m = hybrid::Measurement {
                t: js.stamp,
                q: &js.q[..n],
                v: &js.v[..n],
                lambda: self.lambda,
                effort: if js.has_effort { Some(&js.effort[..n]) } else { None },
            };
            let mut ready = true;
            if d.restart_law || !self.ctl.is_started() {
                match self.ctl.start(&m) {
                    Ok(()) => {
                        if !self.started_once {
                            self.first_start(js, sb, pitch);
                            if js.has_effort {
                                self.sup.set_previous_torque(&js.effort[..n]);
                            }
                        }
                        self.fresh_target = true;
                        self.last_step_seq = 0;
                    }
                    Err(e) => {
                        counters.reject(Reject::StepError, &e);
                        ready = false;
                    }
                }
            }
            if ready {
                let (s, cur) = sb.get();
                if s != self.sp_seen || self.fresh_target {
                    let from_lambda = if self.fresh_target { self.lambda.max(0.0) } else { self.ctl.diagnostics().lambda_d };
                    self.sp_seen = s;
                    self.sp = cur;
                    self.fresh_target = false;
                    self.limit_ramp(from_lambda);
                }
                if seq != self.last_step_seq {
                    match self.ctl.step(&m, &self.sp, &mut self.tau[..n]) {
                        Ok(()) => {
                            self.have_tau = true;
                            law_ok = true;
                            stepped = true;
                            self.last_step_seq = seq;
                        }
                        Err(e) => counters.reject(Reject::StepError, &e),
                    }
                } else if self.have_tau {
                    // no new sample since the last step (timer faster than the sensor):
                    // nothing new to send, the drive's ZOH keeps the last command
                    return Period { publish: false, stepped: false, decision: d };
                }
            }
        }
        let law = if law_ok { Some(&self.tau[..n]) } else { None };
        let cmd = self.sup.finish(law);
        Period { publish: cmd.publish, stepped, decision: d }
    }

    /// The very first start: the initial target (hold the start joint configuration, or
    /// `setpoint.initial_tool`) and the pitch kept by position setpoints.
    fn first_start(&mut self, js: &JointSample, sb: &Mailbox<hybrid::Setpoint>, pitch: &AtomicU64) {
        let n = self.n;
        self.started_once = true;
        let mut q1 = [0.0; MAX_JOINTS];
        let q2i = self.ctl.config().q2_index().unwrap_or(n - 1);
        let mut j = 0;
        for i in 0..n {
            if i != q2i {
                q1[j] = js.q[i];
                j += 1;
            }
        }
        let (s, cur) = sb.get();
        if s == 0 {
            let sp = match self.initial_tool {
                Some(t) => hybrid::Setpoint { lambda_d: cur.lambda_d, target: hybrid::Target::Tool { x: t[0], y: t[1], pitch: t[2] }, ramp_time: self.sp_ramp },
                None => hybrid::Setpoint::joint(cur.lambda_d, &q1[..n - 1], self.sp_ramp),
            };
            sb.put(sp);
        }
        if self.keep_pitch {
            let a = self.data.tool_rotation.column(0).into_owned();
            let th = (-self.normal.dot(&a)).clamp(-1.0, 1.0).asin();
            pitch.store(th.to_bits(), Ordering::Relaxed);
            tracing::info!(pitch = th, "position setpoints keep the start pitch");
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn control_loop(
    mut lp: Loop, plane: arm::Plane, p: ControllerParams, pitch: Arc<AtomicU64>, cmd_pub: Publisher<Float64MultiArrayOut>,
    stop: Arc<AtomicBool>, stats: Arc<Stats>, mut intake: Intake,
    sb: Arc<Mailbox<hybrid::Setpoint>>, snap_box: Arc<Mailbox<Snapshot>>, rearm: Arc<AtomicBool>,
) -> Result<(), String> {
    let _ = stats.scheduling.set(apply_rt(&p)?);
    let n = lp.n;
    let period_ns = (1e9 / p.rate_hz).round() as i64;
    let lockstep = p.trigger == "measurement";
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
    let mut last_state = safety::State::Inactive;
    while !stop.load(Ordering::Relaxed) {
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
        let t0 = now;
        let per = lp.period(now, seq, &js, &w, rq, &sb, &pitch, &stats.counters);
        let st = per.decision.state;
        if st != last_state {
            match st {
                safety::State::Faulted(f) => tracing::error!(fault = f.name(), reaction = %p.reaction, "safety: FAULTED ({}); re-arm on hybrid_smc/rearm needed", f.name()),
                safety::State::Running => tracing::info!(from = last_state.name(), "safety: running"),
                other => tracing::warn!(from = last_state.name(), "safety: {}", other.name()),
            }
            last_state = st;
        }
        if rq && !matches!(st, safety::State::Running) {
            if let Some(r) = lp.sup.last_refusal() {
                tracing::warn!(reason = r.name(), "re-arm refused");
            }
        }
        if !matches!(st, safety::State::Running | safety::State::Inactive) {
            stats.counters.count(Reject::Stale);
        }
        if per.publish {
            out.data.set(lp.sup.last_command().tau());
            let _ = cmd_pub.publish(out);
            published_any = true;
        }
        let done = rt::now_ns();
        let compute = done - wake_ns.min(t0);
        if let Some(pl) = phase.as_ref() {
            // slew the next deadline toward expected arrival + lead (no-op when not locked)
            ticker.shift(pl.correction(ticker.next_deadline(), done));
            let on = pl.active(done);
            stats.phase_locked.store(on, Ordering::Relaxed);
            stats.phase_error_ns.store(if on { pl.error_ns(ticker.next_deadline()) } else { 0 }, Ordering::Relaxed);
        }
        if per.stepped {
            stats.compute.record(compute);
            stats.age.record(done - js.arrival_ns);
            k += 1;
            stats.steps.store(k, Ordering::Relaxed);
        }
        // state snapshot: every state_every steps while running, by time otherwise
        let due = if per.stepped { k.is_multiple_of(state_every) } else { done - last_snap_ns >= state_every_ns };
        if due && (seq != 0 || done - last_snap_ns >= state_every_ns) {
            last_snap_ns = done;
            snap.diag = *lp.ctl.diagnostics();
            snap.started = lp.ctl.is_started();
            snap.stale = !matches!(st, safety::State::Running);
            snap.safety = Some(lp.sup.status());
            snap.q[..n].copy_from_slice(&js.q[..n]);
            let d = lp.data();
            snap.tool = [d.tool_position.x, d.tool_position.y, d.tool_position.z];
            snap.target = match lp.setpoint().target {
                hybrid::Target::Tool { x, y, .. } => [x, y, plane.offset],
                _ => [f64::NAN; 3],
            };
            snap.lambda = lp.lambda;
            let c = lp.sup.last_command();
            snap.cmd[..n].copy_from_slice(c.tau());
            snap.lateness_ns = late_ns;
            snap.compute_ns = compute;
            snap.age_ns = if seq != 0 { done - js.arrival_ns } else { 0 };
            snap.stamp = js.stamp;
            snap_box.put(snap);
        }
    }
    // SIGINT/SIGTERM: the supervisor's final command, then a clean exit
    let c = *lp.sup.shutdown();
    if c.publish && published_any {
        out.data.set(c.tau());
        let _ = cmd_pub.publish(out);
        tracing::info!(tau = ?c.tau(), source = ?c.source, "final shutdown command published");
        // let the reliable writer hand the sample out before the participant goes away
        std::thread::sleep(Duration::from_millis(100));
    }
    snap.safety = Some(lp.sup.status());
    snap_box.put(snap);
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn reporter(
    state_pub: Publisher<ControllerState>, diag_pub: Publisher<DiagnosticArray>, p: ControllerParams, n1: usize,
    stop: Arc<AtomicBool>, stats: Arc<Stats>, snap: Arc<Mailbox<Snapshot>>, live: Arc<crate::live::LiveBox>,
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
            let (phase_code, phase_name) = phase_of(&s);
            let msg = ControllerState {
                header: msgs::Header { stamp: msgs::Time::from_secs(s.stamp), frame_id: "world".into() },
                phase: phase_code,
                phase_name,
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
                kv("rt.scheduling", stats.scheduling.get().cloned().unwrap_or_default()),
                kv("phase_lock.locked", stats.phase_locked.load(Ordering::Relaxed).to_string()),
                kv("phase_lock.error_us", format!("{:.1}", stats.phase_error_ns.load(Ordering::Relaxed) as f64 * 1e-3)),
                kv("rejected_inputs", stats.counters.total().to_string()),
                kv("params.live_applied", live.applied.load(Ordering::Relaxed).to_string()),
                kv("params.live_refused", live.refused.load(Ordering::Relaxed).to_string()),
                kv("rss_mb", format!("{rss:.1}")),
                kv("cpu_time_s", format!("{cpu:.2}")),
            ];
            for r in Reject::ALL {
                values.push(kv(&format!("rejected.{}", r.name()), stats.counters.get(r).to_string()));
            }
            let (_, s) = snap.get();
            let (level, message) = match s.safety.map(|x| x.state) {
                None | Some(safety::State::Inactive) => (1u8, "waiting for joint_states and wrench".to_string()),
                Some(safety::State::Running) => (0u8, "running".to_string()),
                Some(safety::State::Armed) => (1u8, "armed: holding, waiting for a re-arm request (service ~/rearm or topic hybrid_smc/rearm)".to_string()),
                Some(safety::State::ContactLost) => (1u8, "contact lost: holding without force action".to_string()),
                Some(safety::State::Faulted(f)) => {
                    let r = match f {
                        safety::Fault::JointStatesStale | safety::Fault::WrenchStale => p.reaction.as_str(),
                        _ => "hold",
                    };
                    (2u8, format!("faulted: {} (reaction {r}); re-arm (service ~/rearm or topic hybrid_smc/rearm) with fresh data", f.name()))
                }
                Some(safety::State::Stopped) => (1u8, "stopped".to_string()),
            };
            if let Some(st) = s.safety {
                values.push(kv("safety.state", st.state.name().to_string()));
                values.push(kv("safety.fault", st.state.fault().map(|f| f.name()).unwrap_or("").to_string()));
                values.push(kv("safety.last_rearm_refusal", st.last_refusal.map(|r| r.name()).unwrap_or("").to_string()));
                values.push(kv("safety.contact_established", st.contact_established.to_string()));
                values.push(kv("safety.joint_age_ms", if st.joint_age_ns == i64::MAX { "inf".into() } else { format!("{:.1}", st.joint_age_ns as f64 * 1e-6) }));
                values.push(kv("safety.wrench_age_ms", if st.wrench_age_ns == i64::MAX { "inf".into() } else { format!("{:.1}", st.wrench_age_ns as f64 * 1e-6) }));
                let rx = stats.stamps.snapshot();
                for ((name, v), (_, r)) in st.counters.iter().zip(rx.iter()) {
                    values.push(kv(&format!("safety.{name}"), (v + r).to_string()));
                }
            }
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
    fn rt_priority_auto_is_fifo_50_on_the_timer_only() {
        assert_eq!(effective_rt_priority(-1, "timer"), 50);
        assert_eq!(effective_rt_priority(-1, "measurement"), 0);
        assert_eq!(effective_rt_priority(70, "measurement"), 70);
        assert_eq!(effective_rt_priority(0, "timer"), 0);
    }

    #[test]
    fn rearm_answers_name_the_reason_and_joint() {
        let names: Vec<String> = ["a", "b"].iter().map(|s| s.to_string()).collect();
        let refused = RearmOutcome {
            state: safety::State::Faulted(safety::Fault::VelocityLimit { joint: 1 }),
            refusal: Some(safety::RearmRefusal::VelocityLimit { joint: 1 }),
            ..Default::default()
        };
        let (ok, m) = refused.response(&names);
        assert!(!ok);
        assert!(m.starts_with("refused: joint_velocity_limit (joint 'b')"), "{m}");
        assert!(m.contains("faulted:joint_velocity_limit"), "{m}");
        let (ok, m) = RearmOutcome { accepted: true, state: safety::State::Running, ..Default::default() }.response(&names);
        assert!(ok && m.starts_with("re-armed"), "{m}");
        let (ok, m) = RearmOutcome { accepted: true, already_running: true, state: safety::State::Running, refusal: None }.response(&names);
        assert!(ok && m.starts_with("already running"), "{m}");
    }

    #[test]
    fn table_defaults_are_valid() {
        let p = ControllerParams::defaults();
        assert_eq!(p.rate_hz, 1000.0);
        assert_eq!(p.trigger, "timer");
    }
}
