//! The parameters of the controller (node `hybrid_smc_controller`, and `hybrid-smc
//! simulate`'s scenario `controller:` section): one row each — name, type, default,
//! allowed range, array length, unit, run-time rule, description. The typed
//! [`Params`], the validation ([`crate::Config::from_values`]), the ROS parameter
//! descriptors and the README tables all come from this table; nothing else holds a
//! default or a range of these parameters.
//!
//! Why the gains' defaults (the paper's §5 experiment on config/arm4dof.urdf; the paper
//! gives no numbers, these were tuned in `hybrid-smc simulate` with a plant 1.2×
//! heavier than the model, joint friction and sensor noise):
//! - `gains.wm = [60, 30, 5]` N·m/s: per component, because the light distal joint's
//!   M*⁻¹ entry is about two orders larger; base yaw needs WM·d above the reference jerk
//!   plus c·(reference acceleration) during a 0.3 s ramp (WM = 20 limit-cycled there).
//!   Σ α·WM + K2 bounds the steady-state total variation of τ (≈ 150 N·m/s per s).
//! - `gains.k2 = 30` N·m/s on the shoulder: |λ'| ≈ K2/|J2| ≈ 57 N/s.
//! - `q2_joint = shoulder`: J2 = ∂z_tool/∂q_shoulder = −(horizontal shoulder→tool
//!   distance) ≈ −0.5 m over the whole task, far from 0 and of constant sign
//!   (`gains.sign_j2 = −1`).
//! - `gains.observer.p = [1, 1, 0]` makes the heavy channels' (P + B11)·diag(WM)
//!   diagonally dominant (ALGORITHM.md §5); measured slower and ≈ 10× less accurate
//!   than the direct law at T = 1 ms, hence not the default law.
//! - `limits.tau_rate_max` (1e4 N·m/s when empty): the 2-SMC law never approaches it
//!   (|τ'| ≤ α·WM ≤ 90 N·m/s), high so that the first-order baseline is not silently
//!   smoothed by it.
use params::{param_table, Check, Len};

use hybrid::{Law, Mode, Start};
use safety::{ContactResume, RampPolicy, Reaction, ShutdownCommand};

/// The controller node's name (ROS).
pub const NODE_NAME: &str = "hybrid_smc_controller";

params::named_enum! {
    /// What starts a control period.
    pub enum Trigger {
        /// A fixed rate against absolute deadlines.
        #[default]
        Timer = "timer",
        /// One step per received joint state (lock-step with the simulator).
        Measurement = "measurement",
    }
}

params::named_enum! {
    /// The frame the measured force arrives in.
    pub enum WrenchFrame {
        /// The F/T sensor's: rotated to world axes with FK(q) · tool_R_sensor.
        #[default]
        Sensor = "sensor",
        /// Already world axes.
        World = "world",
    }
}

param_table! {
    /// Parameters of `hybrid_smc_controller` (see `config/controller.yaml`).
    pub struct Params; pub const TABLE;
    rate_hz: f64 = "rate_hz", Double, "1000.0", Check::closed(10.0, 20000.0), Len::Any, "Hz", false, "Control rate; the period T = 1/rate_hz of the sliding-mode law";
    trigger: Trigger = "trigger", Str, "timer", Check::OneOf(Trigger::NAMES), Len::Any, "", false, "timer: fixed rate against absolute deadlines; measurement: one step per received joint state (lock-step with the simulator)";
    urdf: String = "urdf", Str, "config/arm4dof.urdf", Check::NonEmpty, Len::Any, "", false, "URDF of the arm (joint names, limits, nominal model)";
    tool_frame: String = "tool_frame", Str, "tool0", Check::NonEmpty, Len::Any, "", false, "URDF frame of the tool tip";
    plane_normal: Vec<f64> = "plane.normal", DoubleArray, "[0.0, 0.0, 1.0]", Check::closed(-1.0, 1.0), Len::Exactly(3), "", false, "Constraint plane unit normal (world), pointing from the surface toward the arm";
    plane_offset: f64 = "plane.offset", Double, "0.05", Check::closed(-10.0, 10.0), Len::Any, "m", false, "Plane offset d: Φ = n·p_tool − d";
    mode: Mode = "mode", Str, "uncertain_j", Check::OneOf(Mode::NAMES), Len::Any, "", false, "Hybrid law form: paper §4.1 (uncertain J) or §4 (known J)";
    law: Law = "law", Str, "second_order", Check::OneOf(Law::NAMES), Len::Any, "", false, "Position-loop law on s1";
    start: Start = "start", Str, "gravity_hold", Check::OneOf(Start::NAMES), Len::Any, "", false, "Initial torque of the integrators (bumpless start)";
    q2_joint: String = "q2_joint", Str, "shoulder", Check::Any, Len::Any, "", false, "Joint used as q2 (force channel, |J2| away from 0); empty = the last joint";
    c: Vec<f64> = "gains.c", DoubleArray, "[8.0, 8.0, 8.0]", Check::open_closed(0.0, 1e4), Len::Q1, "1/s", true, "c of s1 = e1' + c·e1, one per q1 joint";
    wm: Vec<f64> = "gains.wm", DoubleArray, "[60.0, 30.0, 5.0]", Check::open_closed(0.0, 1e6), Len::Q1, "N·m/s", true, "Algorithm 1 amplitude WM per q1 joint";
    alpha: Vec<f64> = "gains.alpha", DoubleArray, "[1.5, 1.5, 1.5]", Check::open_closed(1.0, 100.0), Len::Q1, "", true, "Algorithm 1 α > 1 per q1 joint";
    beta: Vec<f64> = "gains.beta", DoubleArray, "[0.5, 0.5, 0.5]", Check::closed_open(0.5, 1.0), Len::Q1, "", true, "Anticipation β ∈ [0.5, 1) per q1 joint";
    noise_guard: Vec<f64> = "gains.noise_guard", DoubleArray, "[]", Check::closed(0.0, 1e3), Len::Q1OrEmpty, "rad/s", false, "Singular-point detector minimum excursion per q1 joint (empty = none)";
    k2: f64 = "gains.k2", Double, "30.0", Check::open_closed(0.0, 1e6), Len::Any, "N·m/s", true, "Force-loop gain K2 (v2 = +K2·sign(J2)·sign(λ−λd))";
    sign_j2: f64 = "gains.sign_j2", Double, "-1.0", Check::Numbers(&[-1.0, 1.0]), Len::Any, "", false, "sign(J2) at the working configurations";
    observer_p: Vec<f64> = "gains.observer.p", DoubleArray, "[1.0, 1.0, 0.0]", Check::closed(0.0, 1e8), Len::Any, "", false, "Observer (law second_order_observer): diagonal of P (eq. 11), one per q1 joint";
    observer_gamma: Vec<f64> = "gains.observer.gamma", DoubleArray, "[5.0, 5.0, 0.5]", Check::closed(0.0, 1e8), Len::Any, "", false, "Observer: Γ of w = −Γ·sign(z' + c_z·z), one per q1 joint";
    observer_cz: Vec<f64> = "gains.observer.cz", DoubleArray, "[10.0, 10.0, 10.0]", Check::open_closed(0.0, 1e4), Len::Any, "1/s", false, "Observer: c_z, one per q1 joint";
    first_order_gain: Vec<f64> = "gains.first_order_gain", DoubleArray, "[5.0, 5.0, 0.5]", Check::open_closed(0.0, 1e5), Len::Any, "N·m", false, "First-order baseline amplitude K per q1 joint (law first_order)";
    first_order_boundary_layer: f64 = "gains.first_order_boundary_layer", Double, "0.0", Check::closed(0.0, 1e3), Len::Any, "rad/s", false, "First-order baseline boundary layer φ (0 = pure sign)";
    super_twisting_k1: Vec<f64> = "gains.super_twisting.k1", DoubleArray, "[3.0, 3.0, 0.3]", Check::open_closed(0.0, 1e5), Len::Any, "", false, "Super-twisting k1 per q1 joint (law super_twisting; N·m/(rad/s)^½)";
    super_twisting_k2: Vec<f64> = "gains.super_twisting.k2", DoubleArray, "[20.0, 20.0, 2.0]", Check::open_closed(0.0, 1e6), Len::Any, "N·m/s", false, "Super-twisting k2 per q1 joint";
    bounds_h: Vec<f64> = "gains.bounds.h", DoubleArray, "[]", Check::closed(0.0, 1e12), Len::Q1OrEmpty, "", false, "Declared bound |F_i| < h_i per q1 joint for the gain-condition check (eq. 4/10); empty = not declared (gains tuned, not certified)";
    bounds_d1: Vec<f64> = "gains.bounds.d1", DoubleArray, "[]", Check::open_closed(0.0, 1e12), Len::Q1OrEmpty, "", false, "Declared lower bound d1_i of B11's diagonal per q1 joint (with gains.bounds.h)";
    bounds_d2: Vec<f64> = "gains.bounds.d2", DoubleArray, "[]", Check::open_closed(0.0, 1e12), Len::Q1OrEmpty, "", false, "Declared upper bound d2_i ≥ d1_i per q1 joint (with gains.bounds.h)";
    tau_max: Vec<f64> = "limits.tau_max", DoubleArray, "[]", Check::open_closed(0.0, 1e5), Len::JointsOrEmpty, "N·m", false, "Torque limit per joint; empty = URDF effort limits";
    tau_rate_max: Vec<f64> = "limits.tau_rate_max", DoubleArray, "[]", Check::open_closed(0.0, 1e8), Len::JointsOrEmpty, "N·m/s", false, "Torque-rate limit per joint; empty = 1e4 each";
    force_min: f64 = "limits.force_min", Double, "0.0", Check::closed(0.0, 1e4), Len::Any, "N", true, "Smallest accepted force setpoint";
    force_max: f64 = "limits.force_max", Double, "60.0", Check::closed(0.0, 1e4), Len::Any, "N", true, "Largest accepted force setpoint";
    workspace: Vec<f64> = "limits.workspace", DoubleArray, "[-1.0, 1.0, -1.0, 1.0]", Check::closed(-100.0, 100.0), Len::Exactly(4), "m", true, "Accepted tool targets on the plane: [x_min, x_max, y_min, y_max]";
    ramp_min: f64 = "limits.ramp_time_min", Double, "0.0", Check::closed(0.0, 100.0), Len::Any, "s", true, "Shortest accepted ramp time";
    ramp_max: f64 = "limits.ramp_time_max", Double, "100.0", Check::closed(0.0, 1000.0), Len::Any, "s", true, "Longest accepted (or stretched) ramp time";
    force_rate_max: f64 = "limits.force_rate_max", Double, "500.0", Check::open_closed(0.0, 1e9), Len::Any, "N/s", true, "Peak rate of λd along a setpoint ramp: 1.875·|Δλd|/ramp_time ≤ this (quintic ramp)";
    speed_max: f64 = "limits.speed_max", Double, "1.0", Check::open_closed(0.0, 1e3), Len::Any, "m/s", true, "Peak speed of the tool target along a setpoint ramp (on the plane): 1.875·|Δp|/ramp_time ≤ this";
    ramp_policy: RampPolicy = "limits.ramp_policy", Str, "stretch", Check::OneOf(RampPolicy::NAMES), Len::Any, "", true, "A setpoint faster than limits.force_rate_max / limits.speed_max: stretch its ramp time to the shortest allowed one (refused only beyond limits.ramp_time_max), or refuse it (the previous setpoint stays)";
    contact_threshold: f64 = "contact_threshold", Double, "0.5", Check::closed(0.0, 1e4), Len::Any, "N", false, "λ above this counts as contact";
    sliding_threshold: f64 = "sliding_threshold", Double, "0.01", Check::open_closed(0.0, 1e3), Len::Any, "rad/s", false, "phase = sliding while max|s1| below this";
    sp_force: f64 = "setpoint.force", Double, "10.0", Check::closed(0.0, 1e4), Len::Any, "N", false, "Initial force setpoint λd";
    sp_ramp: f64 = "setpoint.ramp_time", Double, "0.3", Check::closed(0.0, 100.0), Len::Any, "s", true, "Default ramp time of a new setpoint (used when a message gives none)";
    sp_pitch: f64 = "setpoint.pitch", Double, "0.0", Check::closed(-3.2, 3.2), Len::Any, "rad", false, "Tool pitch ϑ = asin(−n·a) used for position setpoints, when setpoint.keep_pitch is false";
    initial_tool: Vec<f64> = "setpoint.initial_tool", DoubleArray, "[]", Check::closed(-10.0, 10.0), Len::ExactlyOrEmpty(3), "m, m, rad", false, "Initial position target [x, y, pitch] on the plane; empty = hold the joint configuration found at start";
    gravity: Vec<f64> = "gravity", DoubleArray, "[0.0, 0.0, -9.81]", Check::closed(-100.0, 100.0), Len::Exactly(3), "m/s²", false, "Gravity of the nominal model (world)";
    keep_pitch: bool = "setpoint.keep_pitch", Bool, "true", Check::Any, Len::Any, "", false, "Position setpoints keep the tool pitch measured at start";
    wrench_frame: WrenchFrame = "wrench.frame", Str, "sensor", Check::OneOf(WrenchFrame::NAMES), Len::Any, "", false, "Frame of /wrench: sensor (rotated with FK and wrench.sensor_rpy) or world";
    wrench_frame_id: String = "wrench.frame_id", Str, "", Check::Any, Len::Any, "", false, "Accepted header.frame_id of /wrench (empty = any)";
    sensor_rpy: Vec<f64> = "wrench.sensor_rpy", DoubleArray, "[0.0, 0.0, 0.0]", Check::closed(-7.0, 7.0), Len::Exactly(3), "rad", false, "tool_R_sensor as URDF roll-pitch-yaw";
    max_age: f64 = "watchdog.max_age", Double, "0.05", Check::open_closed(0.0, 10.0), Len::Any, "s", false, "Watchdog: joint states / wrench older than this (monotonic clock since arrival) latch the fault joint_states_stale / wrench_stale (at least one period)";
    reaction: Reaction = "watchdog.reaction", Str, "hold", Check::OneOf(Reaction::NAMES), Len::Any, "", false, "Safe reaction to stale data: hold (gravity-compensated joint hold, nominal model), freeze_last_torque, zero_torque (reached at the torque-rate limit)";
    publish_fail_time: f64 = "watchdog.publish_fail_time", Double, "0.05", Check::closed(0.0, 10.0), Len::Any, "s", false, "Every torque publish failing (the writer refused it or blocked past its 1 ms) for this long, and in at least two periods, latches the fault command_publish_failed (reaction hold; each failure is counted in safety.command_publish_failures and warned about in /diagnostics)";
    check_wrench: bool = "watchdog.check_wrench", Bool, "true", Check::Any, Len::Any, "", false, "The watchdog also watches /wrench";
    auto_arm: bool = "safety.auto_arm", Bool, "true", Check::Any, Len::Any, "", false, "Start controlling by itself on the first fresh data (else hold until activated / re-armed)";
    lifecycle_autostart: bool = "lifecycle.autostart", Bool, "true", Check::Any, Len::Any, "", false, "At start, take the ROS 2 lifecycle unconfigured → inactive → active by itself (false: wait in unconfigured for `ros2 lifecycle set … configure` / `activate`; nothing is published until active)";
    shutdown: ShutdownCommand = "safety.shutdown", Str, "gravity", Check::OneOf(ShutdownCommand::NAMES), Len::Any, "", false, "Final command on SIGINT/SIGTERM: gravity g(q) of the nominal model, zero, or the last torque";
    hold_kp: Vec<f64> = "hold.kp", DoubleArray, "[]", Check::closed(0.0, 1e6), Len::JointsOrEmpty, "N·m/rad", false, "Hold reaction stiffness per joint; empty = derived from hold.bandwidth_rad_s";
    hold_kd: Vec<f64> = "hold.kd", DoubleArray, "[]", Check::closed(0.0, 1e5), Len::JointsOrEmpty, "N·m·s/rad", false, "Hold reaction damping per joint; empty = critically damped";
    hold_bw: f64 = "hold.bandwidth_rad_s", Double, "30.0", Check::closed(0.1, 1e5), Len::Any, "rad/s", false, "ω of the derived hold gains, at most 0.2/T";
    check_joint_limits: bool = "limits.check_joint_limits", Bool, "true", Check::Any, Len::Any, "", false, "URDF joint position/velocity limits → safe stop (hold)";
    position_margin: f64 = "limits.position_margin", Double, "0.05", Check::closed(0.0, 1.0), Len::Any, "rad or m", false, "Position limit margin inside each URDF limit";
    velocity_factor: f64 = "limits.velocity_factor", Double, "1.0", Check::closed(0.01, 10.0), Len::Any, "", false, "Velocity limit = this × URDF velocity";
    law_failures: i64 = "limits.law_failures_to_fault", Int, "3", Check::closed(1.0, 1e6), Len::Any, "", false, "Consecutive periods without a usable law torque before the law_failure fault";
    contact_enabled: bool = "contact.enabled", Bool, "true", Check::Any, Len::Any, "", false, "Contact-loss detection (λ < contact_threshold for contact.loss_time_s → hold without force action)";
    contact_loss_time: f64 = "contact.loss_time_s", Double, "0.05", Check::closed(0.0, 10.0), Len::Any, "s", false, "λ below contact_threshold this long after contact was established = contact lost";
    contact_regain_time: f64 = "contact.regain_time_s", Double, "0.05", Check::closed(0.0, 10.0), Len::Any, "s", false, "λ at or above contact_threshold this long = contact (re-)established";
    contact_resume: ContactResume = "contact.resume", Str, "auto", Check::OneOf(ContactResume::NAMES), Len::Any, "", false, "After a contact loss: resume by itself when contact returns (auto) or only on a re-arm request";
    stamp_future: f64 = "stamps.max_future_s", Double, "0.5", Check::closed(0.0, 1e6), Len::Any, "s", false, "Reject a sample stamped more than this ahead of the stream's extrapolated clock";
    stamp_past: f64 = "stamps.max_past_s", Double, "1.0", Check::closed(0.0, 1e6), Len::Any, "s", false, "Reject a sample stamped more than this behind the stream's extrapolated clock";
    stamp_resync: i64 = "stamps.resync_after", Int, "20", Check::closed(0.0, 1e6), Len::Any, "", false, "After this many consecutive non-decreasing backwards stamps of a stale stream, accept the new time base (publisher restarted); 0 = never";
    state_rate: f64 = "state_rate_hz", Double, "100.0", Check::closed(0.0, 1000.0), Len::Any, "Hz", false, "Rate of /hybrid_smc/state (0 = off)";
    diag_rate: f64 = "diagnostics_rate_hz", Double, "1.0", Check::closed(0.0, 100.0), Len::Any, "Hz", false, "Rate of /diagnostics (0 = off)";
    rt_priority: i64 = "rt.priority", Int, "-1", Check::closed(-1.0, 99.0), Len::Any, "", false, "SCHED_FIFO priority of the control thread (0 = normal scheduling; -1 = auto: 50 with trigger timer, 0 with trigger measurement, whose pace is the data's). Tried at start like ros2_control's controller manager: if refused, a warning, normal scheduling, reported in /diagnostics (rt.scheduling) unless rt.priority_required";
    rt_priority_required: bool = "rt.priority_required", Bool, "false", Check::Any, Len::Any, "", false, "Exit with an error (code 1) if SCHED_FIFO is refused instead of falling back to normal scheduling; --rt-priority N sets it";
    lock_memory: bool = "rt.lock_memory", Bool, "false", Check::Any, Len::Any, "", false, "mlockall at start; fails loudly if refused";
    cpu: i64 = "rt.cpu", Int, "-1", Check::closed(-1.0, 1023.0), Len::Any, "", false, "Pin the control thread to this CPU (-1 = no pinning)";
    cpu_affinity: String = "rt.cpu_affinity", Str, "", Check::Any, Len::Any, "", false, "Pin the control thread to these CPUs, e.g. \"0,2-3\" (empty = rt.cpu); --cpu-affinity LIST; fails loudly if refused";
    phase_lock: bool = "phase_lock.enabled", Bool, "true", Check::Any, Len::Any, "", false, "trigger:=timer: slew the tick phase (at most 1 % of a period per period) so the tick falls phase_lock.lead after the expected /joint_states arrival; free-running while the stream is absent or not at the control rate (or an integer fraction of it)";
    phase_lead: f64 = "phase_lock.lead", Double, "0.0001", Check::closed(0.0, 0.1), Len::Any, "s", false, "Wanted time from the expected /joint_states arrival to the tick; at most a quarter period is used";
}
