//! `hybrid-smc sim`: the ROS 2 node `constrained_arm_sim`.
//!
//! Integrates the constrained arm (crate `sim`) and publishes, per control period, in
//! this order: `/wrench` (geometry_msgs/WrenchStamped, sensor frame
//! `sensor_frame_id`: the force the surface applies to the tool, see
//! `sim::Measurement::force`), `/joint_states` (sensor_msgs/JointState, URDF names,
//! position/velocity/effort = applied torque) and `/clock` (rosgraph_msgs/Clock, sim
//! time). All stamps are sim time (s since reset).
//!
//! Subscribes `/effort_controller/commands` (std_msgs/Float64MultiArray): **one torque
//! per joint in URDF model order** (the order of `/joint_states.name`), N·m, held
//! (zero-order hold) until the next command. Wrong length or non-finite commands are
//! rejected and counted; the previous torque stays applied.
//!
//! Modes (`mode`):
//! - `realtime`: advances `1/rate_hz` of sim time per wall-clock period (absolute
//!   deadlines) with the newest command;
//! - `lockstep`: advances `control_period` exactly once per received command, then
//!   publishes — deterministic on a loaded machine (if no command arrives within
//!   `lockstep_timeout` the last state is published again);
//! - `fast`: as realtime without sleeping.
//!
//! Service `~/reset` (std_srvs/srv/Trigger, both the rmw_fastrtps and the rmw_cyclonedds
//! request layout: `crate::trigger_service`): back to `q0`, time 0.
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use nalgebra::Vector3;
use ros2_client::{Publisher, Subscription};
use rustdds::mio1::{Events, Interest, Poll, Token};

use crate::dds;
use crate::msgs::{self, FixedVec, MAX_JOINTS};
use crate::params::{self, Check, RosArgs, Values};
use ::params::{param_table, Len};
use crate::qos;
use crate::rt::{self, Ticker};
use crate::trigger_service::TriggerServer;

pub const NODE_NAME: &str = "constrained_arm_sim";

::params::named_enum! {
    /// How sim time advances.
    pub enum SimMode {
        /// 1/rate_hz per wall-clock period (absolute deadlines).
        #[default]
        Realtime = "realtime",
        /// control_period once per received command.
        Lockstep = "lockstep",
        /// As realtime without sleeping.
        Fast = "fast",
    }
}

::params::named_enum! {
    /// The contact model of the plane.
    pub enum Contact {
        /// Rigid, λ of either sign (the paper's eq. 14).
        #[default]
        Bilateral = "bilateral",
        /// Rigid, lift-off and landing.
        Unilateral = "unilateral",
    }
}

::params::named_enum! {
    /// The integrator.
    pub enum IntegratorKind {
        #[default]
        Rk4 = "rk4",
    }
}

param_table! {
    /// Parameters of `constrained_arm_sim` (see `config/sim.yaml`), also the `sim:`
    /// section of a `hybrid-smc simulate` scenario.
    pub struct SimParams; pub const SIM_PARAMS;
    mode: SimMode = "mode", Str, "realtime", Check::OneOf(SimMode::NAMES), Len::Any, "", false, "realtime | lockstep (one control period per received command) | fast";
    rate_hz: f64 = "rate_hz", Double, "1000.0", Check::closed(1.0, 20000.0), Len::Any, "Hz", false, "Publish rate in realtime/fast mode; sim time advances 1/rate_hz per sample";
    control_period: f64 = "control_period", Double, "0.001", Check::open_closed(0.0, 1.0), Len::Any, "s", false, "Sim time advanced per command in lockstep mode";
    lockstep_pace_hz: f64 = "lockstep_pace_hz", Double, "0.0", Check::closed(0.0, 100000.0), Len::Any, "Hz", false, "Lockstep: at most this many steps per wall-clock second (absolute deadlines; 0 = as fast as the controller answers). For round-trip benchmarks at a given rate";
    lockstep_timeout: f64 = "lockstep_timeout", Double, "0.05", Check::open_closed(0.0, 10.0), Len::Any, "s", false, "Lockstep: republish the state if no command arrives within this (wall clock)";
    wait_for_command: bool = "wait_for_command", Bool, "true", Check::Any, Len::Any, "", false, "Hold time at 0 (publishing) until the first command arrives";
    command_timeout: f64 = "command_timeout", Double, "0.1", Check::closed(0.0, 10.0), Len::Any, "s", false, "Drive-side command watchdog (realtime mode), as the drives of torque-controlled arms have: no new command for this long (wall clock; default 2 × the controller's watchdog.max_age) → gravity-compensated joint hold at the q of the timeout (simulated model, PD gains derived like the controller's hold reaction, arm::hold) until the next command; 0 = off: the last command stays applied indefinitely, like a bare ros2_control forward effort controller (docs/SAFETY.md)";
    urdf: String = "urdf", Str, "config/arm4dof.urdf", Check::NonEmpty, Len::Any, "", false, "URDF of the arm";
    tool_frame: String = "tool_frame", Str, "tool0", Check::NonEmpty, Len::Any, "", false, "URDF frame of the tool tip";
    plane_normal: Vec<f64> = "plane.normal", DoubleArray, "[0.0, 0.0, 1.0]", Check::closed(-1.0, 1.0), Len::Exactly(3), "", false, "Plane unit normal (world), from the surface toward the arm";
    plane_offset: f64 = "plane.offset", Double, "0.05", Check::closed(-10.0, 10.0), Len::Any, "m", false, "Plane offset d: Φ = n·p_tool − d";
    q0: Vec<f64> = "q0", DoubleArray, "[0.0, -0.5, 1.6, -0.1]", Check::closed(-7.0, 7.0), Len::Joints, "rad", false, "Initial joint positions (URDF order); one joint is adjusted to put the tool on the plane";
    initial_tool: Vec<f64> = "initial_tool", DoubleArray, "[0.55, 0.0, 1.0]", Check::closed(-10.0, 10.0), Len::ExactlyOrEmpty(3), "m, m, rad", false, "Initial tool pose on the plane [x, y, pitch], solved by IK (arm::ik) from q0 as seed; empty = q0 as given";
    preload: f64 = "preload", Double, "0.0", Check::closed(0.0, 1e4), Len::Any, "N", false, "Before the first command the arm is held by g(q0) − Jᵀn·preload of the nominal model for one control_period (pressing with `preload` N, sim::holding_torque); 0 = zero torque, no holding phase. The holding torque is published as effort (for start:=measured_effort)";
    gravity: Vec<f64> = "gravity", DoubleArray, "[0.0, 0.0, -9.81]", Check::closed(-100.0, 100.0), Len::Exactly(3), "m/s²", false, "Gravity (world)";
    dt: f64 = "dt", Double, "0.0001", Check::open_closed(0.0, 0.01), Len::Any, "s", false, "Integration step";
    integrator: IntegratorKind = "integrator", Str, "rk4", Check::OneOf(IntegratorKind::NAMES), Len::Any, "", false, "Integrator";
    contact: Contact = "contact", Str, "bilateral", Check::OneOf(Contact::NAMES), Len::Any, "", false, "Contact model";
    seed: i64 = "seed", Int, "0", Check::closed(0.0, 1e15), Len::Any, "", false, "Sensor-noise seed";
    mass_scale: f64 = "plant.mass_scale", Double, "1.0", Check::open_closed(0.0, 10.0), Len::Any, "", false, "Plant mass scale vs the URDF (model uncertainty)";
    inertia_scale: f64 = "plant.inertia_scale", Double, "1.0", Check::open_closed(0.0, 10.0), Len::Any, "", false, "Plant inertia scale vs the URDF";
    viscous: Vec<f64> = "plant.viscous", DoubleArray, "[]", Check::closed(0.0, 1e3), Len::JointsOrEmpty, "N·m·s/rad", false, "Viscous joint friction per joint; empty = none";
    coulomb: Vec<f64> = "plant.coulomb", DoubleArray, "[]", Check::closed(0.0, 1e3), Len::JointsOrEmpty, "N·m", false, "Coulomb joint friction per joint; empty = none";
    coulomb_smoothing: f64 = "plant.coulomb_smoothing", Double, "0.05", Check::open_closed(0.0, 100.0), Len::Any, "rad/s", false, "tanh smoothing velocity of Coulomb friction";
    landing_tol: f64 = "landing_tolerance", Double, "0.000001", Check::open_closed(0.0, 0.1), Len::Any, "m", false, "Unilateral contact: landing tolerance on Φ";
    q_noise: f64 = "sensors.q_noise_std", Double, "0.0", Check::closed(0.0, 1.0), Len::Any, "rad", false, "Joint position noise std";
    v_noise: f64 = "sensors.v_noise_std", Double, "0.0", Check::closed(0.0, 10.0), Len::Any, "rad/s", false, "Joint velocity noise std";
    f_noise: f64 = "sensors.force_noise_std", Double, "0.0", Check::closed(0.0, 100.0), Len::Any, "N", false, "Force noise std";
    delay: f64 = "sensors.delay_s", Double, "0.0", Check::closed(0.0, 1.0), Len::Any, "s", false, "Measurement delay";
    sensor_rpy: Vec<f64> = "sensors.sensor_rpy", DoubleArray, "[0.0, 0.0, 0.0]", Check::closed(-7.0, 7.0), Len::Exactly(3), "rad", false, "tool_R_sensor, URDF roll-pitch-yaw";
    sensor_frame_id: String = "sensor_frame_id", Str, "ft_sensor", Check::NonEmpty, Len::Any, "", false, "header.frame_id of /wrench";
    publish_clock: bool = "publish_clock", Bool, "true", Check::Any, Len::Any, "", false, "Publish /clock (sim time)";
}

/// The command line of `hybrid-smc sim` (clap); the ROS arguments follow `--ros-args`.
#[derive(clap::Parser, Debug, Clone, Default)]
#[command(name = "hybrid-smc sim", about = "ROS 2 node constrained_arm_sim: the constrained arm", after_help = "Parameters: --print-params")]
pub struct SimArgs {
    /// Print the parameter table (markdown) and exit.
    #[arg(long)]
    pub print_params: bool,
    /// Print every parameter with its default as a ROS 2 parameter file and exit.
    #[arg(long)]
    pub print_params_yaml: bool,
    /// ROS arguments: --ros-args -p name:=value --params-file FILE -r __ns:=/ns -r __node:=name -r from:=to
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, value_name = "--ros-args ...")]
    pub ros_args: Vec<String>,
}

/// The command line (as after `hybrid-smc sim`) resolved: ROS arguments, and every
/// parameter's value (declared on the node, so the parameter services list and describe
/// them). Err = (message, exit code; 0 for `--print-*` and `--help`).
pub fn configure(args: &[String]) -> Result<(RosArgs, Values), (String, u8)> {
    use clap::Parser;
    let a = SimArgs::try_parse_from(std::iter::once("sim".to_string()).chain(args.iter().cloned())).map_err(|e| (e.to_string(), if e.use_stderr() { 2 } else { 0 }))?;
    configure_args(&a)
}

/// [`configure`] of parsed arguments.
pub fn configure_args(a: &SimArgs) -> Result<(RosArgs, Values), (String, u8)> {
    if a.print_params {
        return Err((params::markdown(SIM_PARAMS), 0));
    }
    if a.print_params_yaml {
        return Err((params::yaml_file(NODE_NAME, SIM_PARAMS), 0));
    }
    let ra = RosArgs::parse(&a.ros_args).map_err(|e| (format!("{e} (hybrid-smc sim --help)"), 2))?;
    if let Some(o) = ra.other.first() {
        return Err((format!("unknown argument '{o}' (hybrid-smc sim --help)"), 2));
    }
    let fqn = crate::controller::fqn(&ra, NODE_NAME);
    let vals = params::resolve(SIM_PARAMS, &ra, &fqn).map_err(|e| (e.to_string(), 2))?;
    Ok((ra, vals))
}

/// The simulated plant as configured: the nominal model (URDF with gravity), the
/// simulator reset to the start pose, and the torque that holds it there.
pub struct Plant {
    pub p: SimParams,
    pub model: arm::Model,
    pub plane: arm::Plane,
    pub simu: sim::Simulator,
    pub q0: Vec<f64>,
    /// g(q0) − Jᵀ·preload (`sim::holding_torque`): applied for one control period before
    /// the first command when `preload` > 0, and published as the effort.
    pub hold_tau: Vec<f64>,
}

/// The plant from the sim parameters (the node's and `hybrid-smc simulate`'s): checks
/// the values against the URDF, solves the start pose (`arm::ik` from q0 for
/// `initial_tool`), builds and resets the simulator. Depends on `arm` and `sim` only.
pub fn build_plant(values: &Values) -> Result<Plant, String> {
    let p = SimParams::from_values(values).map_err(|e| e.to_string())?;
    let model = crate::controller::load_model(&p.urdf, &p.tool_frame)?;
    let n = model.nv();
    if n > MAX_JOINTS {
        return Err(format!("parameter 'urdf': {n} joints > {MAX_JOINTS}"));
    }
    values.check_lengths(n).map_err(|e| e.to_string())?;
    let model = model.with_gravity(Vector3::new(p.gravity[0], p.gravity[1], p.gravity[2]));
    let plane = arm::Plane::new(Vector3::new(p.plane_normal[0], p.plane_normal[1], p.plane_normal[2]), p.plane_offset)
        .map_err(|e| format!("parameter 'plane.normal': {e}"))?;
    let mut cfg = sim::SimConfig { dt: p.dt, seed: p.seed as u64, ..Default::default() };
    cfg.contact = match p.contact {
        Contact::Unilateral => sim::ContactModel::Unilateral { landing_tolerance_m: p.landing_tol },
        Contact::Bilateral => sim::ContactModel::Bilateral,
    };
    cfg.plant.mass_scale = p.mass_scale;
    cfg.plant.inertia_scale = p.inertia_scale;
    if !p.viscous.is_empty() {
        cfg.plant.viscous = p.viscous.clone();
    }
    if !p.coulomb.is_empty() {
        cfg.plant.coulomb = p.coulomb.clone();
    }
    cfg.plant.coulomb_smoothing = p.coulomb_smoothing;
    cfg.sensors.q_noise_std = p.q_noise;
    cfg.sensors.v_noise_std = p.v_noise;
    cfg.sensors.force_noise_std = p.f_noise;
    cfg.sensors.delay_s = p.delay;
    cfg.sensors.sensor_frame_rotation_rpy = [p.sensor_rpy[0], p.sensor_rpy[1], p.sensor_rpy[2]];
    let mut q0 = p.q0.clone();
    let mut data = arm::Data::new(&model);
    if p.initial_tool.len() == 3 {
        let t = [p.initial_tool[0], p.initial_tool[1], p.initial_tool[2]];
        arm::ik::solve(&model, &mut data, &plane, t, &mut q0).map_err(|e| format!("parameter 'initial_tool' {t:?}: inverse kinematics failed: {e}"))?;
    }
    let mut simu = sim::Simulator::new(&model, plane, cfg).map_err(|e| format!("simulator: {e}"))?;
    simu.reset(&q0, &vec![0.0; n]).map_err(|e| format!("parameter 'q0': {e}"))?;
    let mut hold_tau = vec![0.0; n];
    if p.preload > 0.0 {
        sim::holding_torque(&model, &mut data, &plane, &q0, p.preload, &mut hold_tau);
    }
    Ok(Plant { p, model, plane, simu, q0, hold_tau })
}

pub fn sim_main(args: SimArgs) -> ExitCode {
    rt::set_default_thread_stack();
    crate::init_logging();
    let (ra, vals) = match configure_args(&args) {
        Ok(x) => x,
        Err((msg, code)) => {
            if code == 0 {
                use std::io::Write;
                let _ = writeln!(std::io::stdout(), "{msg}");
            } else {
                eprintln!("hybrid-smc sim: {msg}");
            }
            return ExitCode::from(code);
        }
    };
    let plant = match build_plant(&vals) {
        Ok(x) => x,
        Err(m) => {
            eprintln!("hybrid-smc sim: {m}");
            return ExitCode::from(2);
        }
    };
    match run(ra, vals, plant) {
        Ok(()) => ExitCode::SUCCESS,
        Err(m) => {
            eprintln!("hybrid-smc sim: {m}");
            ExitCode::from(1)
        }
    }
}

type Cmd = FixedVec<MAX_JOINTS>;

/// Command intake of the main (stepping) thread: commands are taken straight from the
/// reader at the step (realtime, fast) or waited for with a mio poll on the reader
/// (lock-step) — no receive thread, so one thread wake-up fewer per command and one
/// hop fewer in the lock-step round trip. Wrong length or non-finite commands are
/// counted and dropped (the previous torque stays applied).
struct CmdIn {
    sub: Subscription<msgs::Float64MultiArray>,
    n: usize,
    seq: u64,
    last: Cmd,
    rejected: u64,
    /// The controller's write call → RustDDS's receive here, and receive → taken
    /// (CLOCK_REALTIME stamps of this machine), for the round-trip breakdown.
    transit: rt::Hist,
    handoff: rt::Hist,
}

impl CmdIn {
    /// Takes every waiting command; the newest valid one becomes current.
    fn drain(&mut self) {
        for _ in 0..64 {
            let m = match self.sub.take() {
                Ok(Some((m, info))) => {
                    if let (Some(src), Some(rx)) = (info.source_timestamp(), info.received_timestamp()) {
                        let (src, rx) = (src.to_nanos(), rx.to_nanos());
                        self.transit.record(rx - src);
                        self.handoff.record(rt::realtime_ns() - rx);
                    }
                    m
                }
                Ok(None) => break,
                Err(_) => continue, // undecodable sample: RustDDS moves past it
            };
            if m.data.len() != self.n || !m.data.iter().all(|x| x.is_finite()) {
                self.rejected += 1;
                if self.rejected.is_power_of_two() {
                    tracing::warn!(count = self.rejected, "command rejected: {} values (expected {}), all finite: {}", m.data.len(), self.n, m.data.iter().all(|x| x.is_finite()));
                }
                continue;
            }
            self.last = Cmd::from_slice(&m.data);
            self.seq += 1;
        }
    }
    /// `(sequence, newest command)`; sequence 0 = none yet.
    fn get(&mut self) -> (u64, Cmd) {
        self.drain();
        (self.seq, self.last)
    }
    /// Waits until a command newer than `seen` is in or `timeout` passes.
    fn wait_newer(&mut self, poll: &mut Poll, events: &mut Events, seen: u64, timeout: Duration) -> (u64, Cmd) {
        let start = rt::now_ns();
        let timeout_ns = timeout.as_nanos() as i64;
        loop {
            self.drain();
            let waited = rt::now_ns() - start;
            if self.seq != seen || waited >= timeout_ns {
                return (self.seq, self.last);
            }
            let _ = poll.poll(events, Some(Duration::from_nanos((timeout_ns - waited) as u64)));
        }
    }
}

struct Pubs {
    js: Publisher<msgs::JointState>,
    wr: Publisher<msgs::WrenchStamped>,
    clock: Publisher<msgs::Clock>,
}

fn run(ra: RosArgs, vals: Values, plant: Plant) -> Result<(), String> {
    let Plant { p, model, mut simu, q0, hold_tau, .. } = plant;
    let name = ra.node_name(NODE_NAME).to_string();
    // every parameter declared (list/get/describe); changes refused: applied at start only
    let rules = params::ParamRules::new(SIM_PARAMS, &vals, None);
    let (ctx, mut node) = dds::open_node(&ra, NODE_NAME, rules.node_options())?;
    let t = |n: &str| ra.resolve_topic(&name, n);
    let cmd_topic = t("effort_controller/commands");
    dds::limit_sample_size(&cmd_topic, "effort_commands", dds::SMALL_MAX_BYTES);
    let tp = dds::topic(&node, &cmd_topic, "std_msgs", "Float64MultiArray", &qos::RELIABLE10)?;
    let cmd_sub: Subscription<msgs::Float64MultiArray> =
        node.create_subscription(&tp, Some(qos::RELIABLE10)).map_err(|e| format!("subscribe {cmd_topic}: {e:?}"))?;
    let pubs = {
        let tj = dds::topic(&node, &t("joint_states"), "sensor_msgs", "JointState", &qos::RELIABLE10)?;
        let tw = dds::topic(&node, &t("wrench"), "geometry_msgs", "WrenchStamped", &qos::RELIABLE10)?;
        let tc = dds::topic(&node, &t("/clock"), "rosgraph_msgs", "Clock", &qos::CLOCK)?;
        Pubs {
            js: node.create_publisher(&tj, Some(qos::RELIABLE10)).map_err(|e| format!("{e:?}"))?,
            wr: node.create_publisher(&tw, Some(qos::RELIABLE10)).map_err(|e| format!("{e:?}"))?,
            clock: node.create_publisher(&tc, Some(qos::CLOCK)).map_err(|e| format!("{e:?}"))?,
        }
    };
    let reset_server = TriggerServer::new(&ctx, &mut node, &t("~/reset"))?;
    let param_services = crate::param_service::ParamServices::new(&ctx, &mut node, &crate::controller::fqn(&ra, NODE_NAME), rules)?;

    let rosout = crate::rosout::start(node.logging_handle(), &crate::controller::fqn(&ra, NODE_NAME))?;
    let stop = dds::stop_flag();
    let spinner = dds::spawn_spinner(&mut node, stop.clone())?;
    // shared with the parameter services' thread (get/set through ros2-client's store)
    let node = Arc::new(node);
    let param_thread = param_services.spawn(node.clone(), stop.clone())?;
    let n = model.nv();
    let names: Vec<String> = model.joint_names().to_vec();
    let mut cmds = CmdIn { sub: cmd_sub, n, seq: 0, last: Cmd::default(), rejected: 0, transit: rt::Hist::new(), handoff: rt::Hist::new() };
    let mut poll = Poll::new().map_err(|e| format!("mio poll: {e}"))?;
    let mut events = Events::with_capacity(8);
    if p.mode == SimMode::Lockstep {
        poll.registry().register(&mut cmds.sub, Token(0), Interest::READABLE).map_err(|e| format!("mio register: {e}"))?;
    }
    let reset_req = Arc::new(AtomicBool::new(false));
    tracing::info!(node = %crate::controller::fqn(&ra, NODE_NAME), mode = %p.mode, joints = ?names, "simulator started");

    // ~/reset service: raises the flag the simulation loop acts on (commands are taken
    // by the stepping thread itself)
    let srv = {
        let rr = reset_req.clone();
        reset_server.spawn("ros-reset", stop.clone(), move || {
            rr.store(true, Ordering::SeqCst);
            (true, "reset to q0".into())
        })?
    };

    let mut meas = sim::Measurement::new(n);
    let mut tau = hold_tau.clone();
    if p.preload > 0.0 {
        // holding phase, as `hybrid-smc simulate` does it
        simu.advance(&tau, p.control_period).map_err(|e| format!("holding phase: {e}"))?;
    }
    let mut js = msgs::JointState {
        header: msgs::Header { stamp: msgs::Time::default(), frame_id: String::new() },
        name: names.clone(),
        position: vec![0.0; n],
        velocity: vec![0.0; n],
        effort: vec![0.0; n],
    };
    let publish = |simu: &mut sim::Simulator, meas: &mut sim::Measurement, tau: &[f64], js: &mut msgs::JointState| {
        simu.measure(meas);
        let stamp = msgs::Time::from_secs(meas.t);
        let _ = pubs.wr.publish(msgs::WrenchStamped {
            header: msgs::Header { stamp, frame_id: p.sensor_frame_id.clone() },
            wrench: msgs::Wrench {
                force: msgs::Vector3 { x: meas.force[0], y: meas.force[1], z: meas.force[2] },
                torque: msgs::Vector3 { x: meas.torque[0], y: meas.torque[1], z: meas.torque[2] },
            },
        });
        js.header.stamp = stamp;
        js.position.copy_from_slice(&meas.q);
        js.velocity.copy_from_slice(&meas.v);
        js.effort.copy_from_slice(tau);
        let _ = pubs.js.publish(js.clone());
        if p.publish_clock {
            let _ = pubs.clock.publish(msgs::Clock { clock: msgs::Time::from_secs(simu.time()) });
        }
    };
    let mut last_seq = 0u64;
    let mut failures = 0u64;
    let step_period = if p.mode == SimMode::Lockstep { p.control_period } else { 1.0 / p.rate_hz };
    let period_ns = (1e9 / p.rate_hz) as i64;
    let mut ticker = Ticker::new(period_ns, rt::now_ns());
    let mut pace = (p.mode == SimMode::Lockstep && p.lockstep_pace_hz > 0.0).then(|| Ticker::new((1e9 / p.lockstep_pace_hz) as i64, rt::now_ns()));
    rt::set_timer_slack_1ns();
    let mut started = !p.wait_for_command;
    publish(&mut simu, &mut meas, &tau, &mut js);
    let mut last_log = rt::now_ns();
    // drive-side command watchdog (realtime mode only)
    let cmd_timeout_ns = if p.mode == SimMode::Realtime && p.command_timeout > 0.0 { (p.command_timeout * 1e9) as i64 } else { i64::MAX };
    // the drive's hold: arm::hold, the gains derived as the controller's Hold reaction
    // derives its defaults (bandwidth 30 rad/s, at most 0.2/T)
    let hold_gains = (cmd_timeout_ns < i64::MAX).then(|| arm::HoldGains::derive(&model, 30.0f64.min(0.2 * p.rate_hz), &[], &[]));
    let mut hold_data = arm::Data::new(&model);
    let mut last_cmd_ns = rt::now_ns();
    let mut holding = false;
    let mut q_hold = vec![0.0; n];
    // lock-step round trip: joint state published -> command computed from it received
    let rtt = rt::Hist::new();
    let mut t_pub = rt::now_ns();
    while !stop.load(Ordering::Relaxed) {
        if reset_req.swap(false, Ordering::SeqCst) {
            match simu.reset(&q0, &vec![0.0; n]) {
                Ok(()) => tracing::info!("reset to q0"),
                Err(e) => tracing::error!("reset failed: {e}"),
            }
            tau.copy_from_slice(&hold_tau);
            if p.preload > 0.0 {
                let _ = simu.advance(&tau, p.control_period);
            }
            started = !p.wait_for_command;
            publish(&mut simu, &mut meas, &tau, &mut js);
        }
        let (seq, cmd) = match p.mode {
            SimMode::Lockstep => {
                let (seq, c) = cmds.wait_newer(&mut poll, &mut events, last_seq, Duration::from_secs_f64(p.lockstep_timeout));
                if seq == last_seq {
                    publish(&mut simu, &mut meas, &tau, &mut js); // lost sample or no controller yet
                    t_pub = rt::now_ns();
                    continue;
                }
                rtt.record(rt::now_ns() - t_pub);
                if let Some(t) = pace.as_mut() {
                    t.wait();
                }
                (seq, c)
            }
            SimMode::Fast => {
                std::thread::yield_now();
                cmds.get()
            }
            SimMode::Realtime => {
                ticker.wait();
                cmds.get()
            }
        };
        if seq != last_seq {
            last_seq = seq;
            tau.copy_from_slice(cmd.as_slice());
            started = true;
            last_cmd_ns = rt::now_ns();
            if holding {
                holding = false;
                tracing::info!("command watchdog: commands are back, hold released");
            }
        } else if let Some(gains) = &hold_gains {
            if started && rt::now_ns() - last_cmd_ns > cmd_timeout_ns {
                if !holding {
                    holding = true;
                    q_hold.copy_from_slice(&meas.q);
                    tracing::warn!(timeout_s = p.command_timeout, q = ?q_hold, "command watchdog: no command, holding the joints (gravity-compensated PD)");
                }
                arm::hold_torque(&model, &mut hold_data, gains, &q_hold, &meas.q, &meas.v, true, &mut tau);
            }
        }
        if started {
            if let Err(e) = simu.advance(&tau, step_period) {
                failures += 1;
                if failures.is_power_of_two() {
                    tracing::error!(count = failures, "simulation step refused: {e}");
                }
            }
        }
        publish(&mut simu, &mut meas, &tau, &mut js);
        t_pub = rt::now_ns();
        if rt::now_ns() - last_log > 5_000_000_000 {
            last_log = rt::now_ns();
            tracing::debug!(t = simu.time(), lambda = simu.lambda(), "sim");
        }
    }
    stop.store(true, Ordering::SeqCst);
    let _ = srv.join();
    let _ = param_thread.join();
    let _ = spinner.join();
    drop(rosout); // its writer before the node
    if let Ok(path) = std::env::var("HYBRID_SMC_SIM_BENCH_REPORT") {
        let r = rtt.total();
        let (ct, ch) = (cmds.transit.total(), cmds.handoff.total());
        let (rss, cpu) = rt::rss_and_cpu();
        let (fast, slow) = rustdds::fast_send_stats(); // vendor/rustdds/HYBRID_SMC_PATCH.md
        let _ = std::fs::write(path, format!(
            "{{\"lockstep_round_trip_us\": {{\"count\": {}, \"p50\": {}, \"p99\": {}, \"max\": {}}}, \"rss_mb\": {rss:.1}, \"cpu_s\": {cpu:.3}, \"sim_time_s\": {}, \"cmd_write_to_receive_us\": {{\"p50\": {}, \"p99\": {}}}, \"cmd_receive_to_take_us\": {{\"p50\": {}, \"p99\": {}}}, \"dds_fast_sends\": {fast}, \"dds_event_loop_sends\": {slow}}}\n",
            r.count, r.p50_us, r.p99_us, r.max_us, simu.time(), ct.p50_us, ct.p99_us, ch.p50_us, ch.p99_us));
    }
    Ok(())
}
