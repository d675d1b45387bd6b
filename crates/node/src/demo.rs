//! `hybrid-smc demo`: the simulator and the controller as two child processes over DDS,
//! the paper scenario with a setpoint change half-way, a live one-line progress and a
//! final summary. Exit 0 only if both halves converged.
//!
//! Must run inside `netns-run` on these machines (launch-scripts/demo.sh does it).
//!
//! ```text
//! hybrid-smc demo [--lockstep] [--scenario FILE] [--duration S] [--rate HZ] [--quiet]
//!                 [--force1 N] [--force2 N] [--pos1 X,Y] [--pos2 X,Y] [--json FILE]
//!                 [-c controller_param:=value]... [-s sim_param:=value]...
//! ```
//! The scenario file (YAML, optional) may hold `controller:` (a `hybrid::ControllerConfig`
//! mapped onto the controller parameters), `sim:`/`q0:` (simulator parameters) and
//! `demo:` (`duration`, `force1`, `force2`, `pos1`, `pos2`, tolerances).
use std::io::Write;
use std::process::{Child, Command, ExitCode, Stdio};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use ros2_client::{NodeOptions, Publisher, Subscription};

use crate::dds;
use crate::msgs::{self, ControllerState};
use crate::params::RosArgs;
use crate::qos;

#[derive(Debug, Clone)]
pub struct DemoArgs {
    pub lockstep: bool,
    pub scenario: Option<String>,
    pub duration: f64,
    pub rate: f64,
    pub quiet: bool,
    pub force1: f64,
    pub force2: f64,
    pub pos1: Option<[f64; 2]>,
    pub pos2: Option<[f64; 2]>,
    pub force_tol: f64,
    pub pos_tol: f64,
    pub json: Option<String>,
    pub pitch: Option<f64>,
    pub extra_controller: Vec<String>,
    pub extra_sim: Vec<String>,
}

impl Default for DemoArgs {
    fn default() -> Self {
        DemoArgs {
            lockstep: false,
            scenario: None,
            duration: 10.0,
            rate: 1000.0,
            quiet: false,
            force1: 10.0,
            force2: 15.0,
            pos1: None,
            pos2: None,
            force_tol: 1.0,
            pos_tol: 0.005,
            json: None,
            pitch: None,
            extra_controller: vec![],
            extra_sim: vec![],
        }
    }
}

const USAGE: &str = "usage: hybrid-smc demo [--lockstep] [--scenario FILE] [--duration S] [--rate HZ] [--quiet] [--force1 N] [--force2 N] [--pos1 X,Y] [--pos2 X,Y] [--force-tol N] [--pos-tol M] [--json FILE] [-c|--controller-param name:=value]... [-s|--sim-param name:=value]...";

fn parse(args: &[String]) -> Result<DemoArgs, String> {
    let mut d = DemoArgs::default();
    let mut i = 0;
    let val = |i: usize| args.get(i + 1).cloned().ok_or_else(|| format!("{} needs a value", args[i]));
    let num = |s: String, what: &str| s.parse::<f64>().map_err(|_| format!("{what}: '{s}' is not a number"));
    let pt = |s: String, what: &str| -> Result<[f64; 2], String> {
        let v: Vec<f64> = s.split(',').map(|x| x.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|_| format!("{what}: expected X,Y"))?;
        if v.len() != 2 {
            return Err(format!("{what}: expected X,Y"));
        }
        Ok([v[0], v[1]])
    };
    while i < args.len() {
        let a = args[i].as_str();
        match a {
            "--lockstep" => d.lockstep = true,
            "--realtime" => d.lockstep = false,
            "--quiet" => d.quiet = true,
            "--scenario" => { d.scenario = Some(val(i)?); i += 1; }
            "--duration" => { d.duration = num(val(i)?, a)?; i += 1; }
            "--rate" => { d.rate = num(val(i)?, a)?; i += 1; }
            "--force1" => { d.force1 = num(val(i)?, a)?; i += 1; }
            "--force2" => { d.force2 = num(val(i)?, a)?; i += 1; }
            "--force-tol" => { d.force_tol = num(val(i)?, a)?; i += 1; }
            "--pos-tol" => { d.pos_tol = num(val(i)?, a)?; i += 1; }
            "--pos1" => { d.pos1 = Some(pt(val(i)?, a)?); i += 1; }
            "--pos2" => { d.pos2 = Some(pt(val(i)?, a)?); i += 1; }
            "--json" => { d.json = Some(val(i)?); i += 1; }
            "-c" | "--controller-param" => { d.extra_controller.push("-p".into()); d.extra_controller.push(val(i)?); i += 1; }
            "-s" | "--sim-param" => { d.extra_sim.push("-p".into()); d.extra_sim.push(val(i)?); i += 1; }
            "-h" | "--help" => return Err(USAGE.to_string()),
            _ => return Err(format!("unknown argument '{a}'\n{USAGE}")),
        }
        i += 1;
    }
    if !(d.duration > 0.0 && d.duration.is_finite()) {
        return Err("--duration must be > 0".into());
    }
    Ok(d)
}

/// Scenario file → (controller -p overrides, sim -p overrides), and demo fields applied to `d`.
fn scenario_params(d: &mut DemoArgs) -> Result<(Vec<String>, Vec<String>), String> {
    let Some(path) = d.scenario.clone() else { return Ok((vec![], vec![])) };
    let text = std::fs::read_to_string(&path).map_err(|e| format!("scenario {path}: {e}"))?;
    let y: serde_yaml::Value = serde_yaml::from_str(&text).map_err(|e| format!("scenario {path}: {e}"))?;
    let mut c = vec![];
    let mut s = vec![];
    let lit = |v: &serde_yaml::Value| -> String {
        match v {
            serde_yaml::Value::Sequence(xs) => format!("[{}]", xs.iter().map(|x| serde_yaml::to_string(x).unwrap_or_default().trim().to_string()).collect::<Vec<_>>().join(", ")),
            other => serde_yaml::to_string(other).unwrap_or_default().trim().to_string(),
        }
    };
    let p = |out: &mut Vec<String>, name: &str, v: Option<&serde_yaml::Value>| {
        if let Some(v) = v {
            if !v.is_null() {
                out.push("-p".into());
                out.push(format!("{name}:={}", lit(v)));
            }
        }
    };
    // the `hybrid-smc simulate` scenario format (crates/cli/src/simulate/scenario.rs)
    let dir = std::path::Path::new(&path).parent().map(|p| p.to_path_buf()).unwrap_or_default();
    if let Some(u) = y.get("urdf").and_then(|v| v.as_str()) {
        let up = if std::path::Path::new(u).is_absolute() { std::path::PathBuf::from(u) } else { dir.join(u) };
        for out in [&mut c, &mut s] {
            out.push("-p".into());
            out.push(format!("urdf:={}", up.display()));
        }
    }
    if let Some(t) = y.get("tool_frame") {
        p(&mut c, "tool_frame", Some(t));
        p(&mut s, "tool_frame", Some(t));
    }
    p(&mut c, "gravity", y.get("gravity"));
    p(&mut s, "gravity", y.get("gravity"));
    if let Some(ctl) = y.get("controller") {
        for (k, name) in [
            ("mode", "mode"), ("start", "start"), ("q2_joint", "q2_joint"), ("c", "gains.c"), ("wm", "gains.wm"),
            ("alpha", "gains.alpha"), ("beta", "gains.beta"), ("noise_guard", "gains.noise_guard"), ("k2", "gains.k2"),
            ("sign_j2", "gains.sign_j2"), ("tau_max", "limits.tau_max"), ("tau_rate_max", "limits.tau_rate_max"),
            ("contact_threshold_n", "contact_threshold"), ("sliding_threshold", "sliding_threshold"),
            ("first_order_gain", "gains.first_order_gain"),
        ] {
            p(&mut c, name, ctl.get(k));
        }
        if let Some(l) = ctl.get("law").and_then(|l| l.as_str()) {
            c.push("-p".into());
            c.push(format!("law:={l}"));
        }
        if let Some(t) = ctl.get("period_s").and_then(|v| v.as_f64()) {
            d.rate = 1.0 / t;
        }
    }
    if let Some(simc) = y.get("sim") {
        p(&mut s, "dt", simc.get("dt"));
        p(&mut s, "seed", simc.get("seed"));
        if let Some(ct) = simc.get("contact") {
            p(&mut s, "contact", ct.get("type"));
            p(&mut s, "landing_tolerance", ct.get("landing_tolerance_m"));
        }
        if let Some(pl) = simc.get("plant") {
            for k in ["mass_scale", "inertia_scale", "viscous", "coulomb", "coulomb_smoothing"] {
                p(&mut s, &format!("plant.{k}"), pl.get(k));
            }
        }
        if let Some(se) = simc.get("sensors") {
            for k in ["q_noise_std", "v_noise_std", "force_noise_std", "delay_s"] {
                p(&mut s, &format!("sensors.{k}"), se.get(k));
            }
            p(&mut s, "sensors.sensor_rpy", se.get("sensor_frame_rotation_rpy"));
            p(&mut c, "wrench.sensor_rpy", se.get("sensor_frame_rotation_rpy"));
        }
    }
    if let Some(pl) = y.get("plane") {
        for out in [&mut c, &mut s] {
            p(out, "plane.normal", pl.get("normal"));
            p(out, "plane.offset", pl.get("offset"));
        }
    }
    if let Some(init) = y.get("initial") {
        p(&mut s, "preload", init.get("preload_n"));
        if let Some(q) = init.get("q") {
            p(&mut s, "q0", Some(q));
        } else if let Some(t) = init.get("tool") {
            p(&mut s, "q0", init.get("seed"));
            let v = serde_yaml::Value::Sequence(vec![t.get("x").cloned().unwrap_or_default(), t.get("y").cloned().unwrap_or_default(), t.get("pitch").cloned().unwrap_or_default()]);
            p(&mut s, "initial_tool", Some(&v));
        }
    }
    if let Some(x) = y.get("duration_s").and_then(|v| v.as_f64()) {
        d.duration = 2.0 * x; // part 1: the scenario; part 2: the same length after the change
    }
    if let Some(sp) = y.get("setpoint") {
        if let Some(f) = sp.get("lambda_d").and_then(|v| v.as_f64()) {
            d.force1 = f;
        }
        if let Some(r) = sp.get("ramp_time") {
            p(&mut c, "setpoint.ramp_time", Some(r));
        }
        if let Some(t) = sp.get("target").and_then(|t| t.get("tool")) {
            if let (Some(x), Some(yy), Some(pt)) = (t.get("x").and_then(|v| v.as_f64()), t.get("y").and_then(|v| v.as_f64()), t.get("pitch").and_then(|v| v.as_f64())) {
                d.pos1 = Some([x, yy]);
                d.pitch = Some(pt);
                c.push("-p".into());
                c.push(format!("setpoint.initial_tool:=[{x}, {yy}, {pt}]"));
                c.push("-p".into());
                c.push("setpoint.keep_pitch:=false".into());
                c.push("-p".into());
                c.push(format!("setpoint.pitch:={pt}"));
            }
        }
    }
    Ok((c, s))
}

struct Children(Vec<Child>);
impl Drop for Children {
    fn drop(&mut self) {
        for c in &mut self.0 {
            // SAFETY: kill(2) on our own child's pid.
            unsafe { libc::kill(c.id() as libc::pid_t, libc::SIGINT) };
        }
        let t0 = Instant::now();
        for c in &mut self.0 {
            loop {
                match c.try_wait() {
                    Ok(Some(_)) => break,
                    _ if t0.elapsed() > Duration::from_secs(3) => {
                        let _ = c.kill();
                        let _ = c.wait();
                        break;
                    }
                    _ => std::thread::sleep(Duration::from_millis(20)),
                }
            }
        }
    }
}

/// Settle time: the first time after which |err| stays ≤ tol until the end of the window.
fn settle(samples: &[(f64, f64)], tol: f64) -> Option<f64> {
    let last_bad = samples.iter().rposition(|(_, e)| !(e.abs() <= tol));
    match last_bad {
        None => samples.first().map(|s| s.0),
        Some(i) if i + 1 < samples.len() => Some(samples[i + 1].0),
        _ => None,
    }
}

pub fn demo_main(args: Vec<String>) -> ExitCode {
    crate::init_logging();
    let mut d = match parse(&args) {
        Ok(d) => d,
        Err(m) => {
            eprintln!("hybrid-smc demo: {m}");
            return ExitCode::from(2);
        }
    };
    if d.scenario.is_none() {
        for c in ["config/scenarios/paper.yaml"] {
            if std::path::Path::new(c).exists() {
                d.scenario = Some(c.to_string());
            }
        }
    }
    let (mut cargs, mut sargs) = match scenario_params(&mut d) {
        Ok(x) => x,
        Err(m) => {
            eprintln!("hybrid-smc demo: {m}");
            return ExitCode::from(2);
        }
    };
    match run(&d, &mut cargs, &mut sargs) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(m) => {
            eprintln!("hybrid-smc demo: {m}");
            ExitCode::from(1)
        }
    }
}

fn run(d: &DemoArgs, cargs: &mut Vec<String>, sargs: &mut Vec<String>) -> Result<bool, String> {
    if std::env::var("NETNS_RUN_INSIDE").is_err() {
        tracing::warn!("not inside netns-run: DDS traffic is not isolated (use launch-scripts/demo.sh)");
    }
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let mode = if d.lockstep { "lockstep" } else { "realtime" };
    let mut sim_cmd = vec!["sim".to_string(), "--ros-args".into(), "-p".into(), format!("mode:={mode}"), "-p".into(), format!("control_period:={}", 1.0 / d.rate), "-p".into(), format!("rate_hz:={}", d.rate)];
    sim_cmd.append(sargs);
    sim_cmd.extend(d.extra_sim.iter().cloned());
    let trigger = if d.lockstep { "measurement" } else { "timer" };
    let mut ctl_cmd = vec!["controller".to_string(), "--ros-args".into(), "-p".into(), format!("trigger:={trigger}"), "-p".into(), format!("rate_hz:={}", d.rate), "-p".into(), format!("setpoint.force:={}", d.force1)];
    if d.lockstep {
        // every step on /hybrid_smc/state: settle times at the control-period resolution
        ctl_cmd.push("-p".into());
        ctl_cmd.push(format!("state_rate_hz:={}", d.rate.min(1000.0)));
    }
    ctl_cmd.append(cargs);
    ctl_cmd.extend(d.extra_controller.iter().cloned());
    // validate both configurations before starting anything (exit 2, nothing half started)
    crate::sim_node::configure(&sim_cmd[1..]).map_err(|(m, _)| format!("sim parameters: {m}"))?;
    crate::controller::configure(&ctl_cmd[1..]).map_err(|(m, _)| format!("controller parameters: {m}"))?;

    let (_ctx, mut node) = dds::open_node(&RosArgs::default(), "hybrid_smc_demo", NodeOptions::new().enable_rosout(false))?;
    let st_topic = dds::topic(&node, "/hybrid_smc/state", "hybrid_smc_msgs", "ControllerState", &qos::RELIABLE10)?;
    let state_sub: Subscription<ControllerState> = node.create_subscription(&st_topic, Some(qos::RELIABLE10)).map_err(|e| format!("{e:?}"))?;
    let sp_topic = dds::topic(&node, "/hybrid_smc/setpoint", "hybrid_smc_msgs", "HybridSetpoint", &qos::RELIABLE10)?;
    let sp_pub: Publisher<msgs::HybridSetpoint> = node.create_publisher(&sp_topic, Some(qos::RELIABLE10)).map_err(|e| format!("{e:?}"))?;
    let fs_topic = dds::topic(&node, "/hybrid_smc/force_setpoint", "std_msgs", "Float64", &qos::RELIABLE10)?;
    let fs_pub: Publisher<msgs::Float64> = node.create_publisher(&fs_topic, Some(qos::RELIABLE10)).map_err(|e| format!("{e:?}"))?;
    let stop = dds::stop_flag();
    let spin_stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let spinner = dds::spawn_spinner(&mut node, spin_stop.clone())?;

    let quiet_child = |c: &mut Command| {
        c.stdin(Stdio::null());
        if std::env::var("HYBRID_SMC_DEMO_CHILD_LOGS").is_err() {
            c.env("RUST_LOG", std::env::var("RUST_LOG").unwrap_or_else(|_| "warn,rustdds=off,ros2_client=off".into()));
        }
    };
    let mut kids = Children(vec![]);
    let mut sc = Command::new(&exe);
    sc.args(&sim_cmd);
    quiet_child(&mut sc);
    kids.0.push(sc.spawn().map_err(|e| format!("start sim: {e}"))?);
    std::thread::sleep(Duration::from_millis(500)); // staggered start (ROS2-NOTES)
    let mut cc = Command::new(&exe);
    cc.args(&ctl_cmd);
    quiet_child(&mut cc);
    kids.0.push(cc.spawn().map_err(|e| format!("start controller: {e}"))?);
    println!("demo: sim ({mode}) and controller ({trigger}, {} Hz) started; scenario {}; {} s, setpoint change at {} s",
        d.rate, d.scenario.as_deref().unwrap_or("(built-in)"), d.duration, d.duration / 2.0);

    // wait for the controller's state (it runs once both sensor streams arrive)
    let t_start = Instant::now();
    let mut first: Option<ControllerState> = None;
    while first.is_none() {
        if stop.load(Ordering::Relaxed) {
            return Err("interrupted".into());
        }
        for c in &mut kids.0 {
            if let Ok(Some(st)) = c.try_wait() {
                return Err(format!("a child exited early ({st})"));
            }
        }
        if t_start.elapsed() > Duration::from_secs(30) {
            return Err("no /hybrid_smc/state within 30 s (DDS discovery failed?)".into());
        }
        match state_sub.take() {
            Ok(Some((m, _))) if m.phase != msgs::phase::WAITING && m.steps > 0 => first = Some(m),
            _ => std::thread::sleep(Duration::from_millis(5)),
        }
    }
    let first = first.unwrap_or_default();
    let t0 = 0.0; // sim time since reset, as `hybrid-smc simulate` counts it
    let start_pos = [first.tool_position.x, first.tool_position.y];
    let pos1 = d.pos1.unwrap_or([start_pos[0] - 0.03, start_pos[1] + 0.03]);
    let pos2 = d.pos2.unwrap_or([pos1[0] + 0.05, pos1[1] - 0.05]);
    let ramp = (d.duration / 8.0).min(0.5);
    let send = |f: f64, p: [f64; 2]| {
        let m = msgs::HybridSetpoint { header: msgs::Header::default(), position: msgs::Point { x: p[0], y: p[1], z: 0.0 }, force: f, ramp_time: ramp };
        for _ in 0..3 {
            let _ = sp_pub.publish(m.clone());
            std::thread::sleep(Duration::from_millis(2));
        }
    };
    let _ = fs_pub; // kept for users copying this code: the force-only topic
    if d.pitch.is_none() {
        send(d.force1, pos1); // otherwise the controller started with the scenario's setpoint
    }
    let half = d.duration / 2.0;
    let mut second_sent = false;
    let mut err1: Vec<(f64, f64)> = vec![];
    let mut perr1: Vec<(f64, f64)> = vec![];
    let mut err2: Vec<(f64, f64)> = vec![];
    let mut perr2: Vec<(f64, f64)> = vec![];
    let mut last: ControllerState = first.clone();
    let mut last_print = Instant::now();
    let wall0 = Instant::now();
    let mut lambda_max = f64::NEG_INFINITY;
    let mut lambda_min_after = f64::INFINITY;
    loop {
        if stop.load(Ordering::Relaxed) {
            return Err("interrupted".into());
        }
        for c in &mut kids.0 {
            if let Ok(Some(st)) = c.try_wait() {
                return Err(format!("a child exited during the run ({st})"));
            }
        }
        let mut got = false;
        while let Ok(Some((m, _))) = state_sub.take() {
            got = true;
            let t = m.header.stamp.as_secs() - t0;
            let (f, p) = if t < half { (d.force1, pos1) } else { (d.force2, pos2) };
            let fe = m.lambda - f;
            let pe = ((m.tool_position.x - p[0]).powi(2) + (m.tool_position.y - p[1]).powi(2)).sqrt();
            if t >= half && second_sent {
                err2.push((t, fe));
                perr2.push((t, pe));
            } else if t < half {
                err1.push((t, fe));
                perr1.push((t, pe));
            }
            lambda_max = lambda_max.max(m.lambda);
            if t > 0.5 {
                lambda_min_after = lambda_min_after.min(m.lambda);
            }
            last = m;
        }
        let t = last.header.stamp.as_secs() - t0;
        if !second_sent && t >= half {
            send(d.force2, pos2);
            second_sent = true;
        }
        if !d.quiet && last_print.elapsed() > Duration::from_millis(200) {
            last_print = Instant::now();
            let smax = last.s1.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            print!(
                "\r t={:6.2}s  λ={:7.3} N  λd={:6.2} N  tool=({:+.4}, {:+.4}) m  max|s1|={:.2e}  {:<8} overruns={} rejected={}   ",
                t, last.lambda, last.lambda_d, last.tool_position.x, last.tool_position.y, smax, last.phase_name, last.overruns, last.rejected_inputs
            );
            let _ = std::io::stdout().flush();
        }
        if t >= d.duration {
            break;
        }
        if wall0.elapsed() > Duration::from_secs_f64(d.duration * 20.0 + 30.0) {
            return Err(format!("timed out: sim time reached only {t:.2} s"));
        }
        if !got {
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    if !d.quiet {
        println!();
    }
    let fs1 = settle(&err1, d.force_tol);
    let ps1 = settle(&perr1, d.pos_tol);
    let fs2 = settle(&err2, d.force_tol).map(|x| x - half);
    let ps2 = settle(&perr2, d.pos_tol).map(|x| x - half);
    let fin = |v: &[(f64, f64)]| v.last().map(|x| x.1.abs()).unwrap_or(f64::NAN);
    let converged = fs1.is_some() && ps1.is_some() && fs2.is_some() && ps2.is_some();
    let o = |x: Option<f64>| x.map(|v| format!("{v:.3} s")).unwrap_or_else(|| "not settled".into());
    println!("demo summary ({mode}, {} Hz, {:.1} s sim time in {:.1} s wall):", d.rate, d.duration, wall0.elapsed().as_secs_f64());
    println!("  part 1: λd = {:.2} N, target ({:+.4}, {:+.4}) m: force settled {} (tol {} N), position settled {} (tol {} m), final |λ−λd| = {:.3} N, |p−pd| = {:.2e} m",
        d.force1, pos1[0], pos1[1], o(fs1), d.force_tol, o(ps1), d.pos_tol, fin(&err1), fin(&perr1));
    println!("  part 2: λd = {:.2} N, target ({:+.4}, {:+.4}) m: force settled {} after the change, position settled {}, final |λ−λd| = {:.3} N, |p−pd| = {:.2e} m",
        d.force2, pos2[0], pos2[1], o(fs2), o(ps2), fin(&err2), fin(&perr2));
    println!("  λ max {:.2} N, λ min after 0.5 s {:.2} N; controller steps {}, overruns {}, rejected inputs {}",
        lambda_max, lambda_min_after, last.steps, last.overruns, last.rejected_inputs);
    println!("  converged: {}", if converged { "yes" } else { "NO" });
    if let Some(path) = &d.json {
        let j = serde_json::json!({
            "mode": mode, "rate_hz": d.rate, "duration_s": d.duration,
            "force1_n": d.force1, "force2_n": d.force2, "pos1": pos1, "pos2": pos2,
            "force_settle_1_s": fs1, "position_settle_1_s": ps1, "force_settle_2_s": fs2, "position_settle_2_s": ps2,
            "final_force_error_1_n": fin(&err1), "final_force_error_2_n": fin(&err2),
            "final_position_error_1_m": fin(&perr1), "final_position_error_2_m": fin(&perr2),
            "lambda_max_n": lambda_max, "lambda_min_after_0_5s_n": lambda_min_after,
            "steps": last.steps, "overruns": last.overruns, "rejected_inputs": last.rejected_inputs, "converged": converged,
            "wall_time_s": wall0.elapsed().as_secs_f64(),
        });
        let _ = std::fs::write(path, serde_json::to_string_pretty(&j).unwrap_or_default());
    }
    drop(kids);
    spin_stop.store(true, Ordering::SeqCst);
    let _ = spinner.join();
    drop(state_sub);
    drop(sp_pub);
    Ok(converged)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn settle_time() {
        let s = vec![(0.0, 5.0), (1.0, 0.5), (2.0, 2.0), (3.0, 0.1), (4.0, 0.2)];
        assert_eq!(settle(&s, 1.0), Some(3.0));
        assert_eq!(settle(&[(0.0, 5.0)], 1.0), None);
    }
    #[test]
    fn args() {
        let d = parse(&["--lockstep".into(), "--pos1".into(), "0.5,0.1".into()]).unwrap();
        assert!(d.lockstep);
        assert_eq!(d.pos1, Some([0.5, 0.1]));
        assert!(parse(&["--bogus".into()]).is_err());
    }
}
