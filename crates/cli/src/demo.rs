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
//! `hybrid-smc demo`: the simulator and the controller as two child processes over DDS,
//! a scenario (default config/scenarios/paper.yaml) with a setpoint change half-way, a
//! live one-line progress and a final summary. Exit 0 only if both halves converged.
//!
//! The scenario's `controller:` and `sim:` sections are the two nodes' parameters
//! (`scenario.rs`): they are passed to the children as they are, `-p name:=value`, so
//! the demo runs what `hybrid-smc simulate` runs, over DDS. Convergence: the README's
//! definition (`control::convergence`).
//!
//! Must run inside `netns-run` on these machines (launch-scripts/demo.sh does it).
use std::io::Write;
use std::path::PathBuf;
use std::process::{Child, Command, ExitCode, Stdio};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use ros2_client::{NodeOptions, Publisher, Subscription};

use control::convergence;
use node::dds;
use node::msgs::{self, ControllerState};
use node::params::RosArgs;
use node::qos;

use crate::simulate::scenario::Scenario;

/// Arguments of `hybrid-smc demo`.
#[derive(clap::Args, Debug, Clone)]
pub struct DemoArgs {
    /// Lock-step: the simulator advances one control period per command (deterministic).
    #[arg(long)]
    pub lockstep: bool,
    /// Scenario YAML (default config/scenarios/paper.yaml).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Sim time in total (s); default twice the scenario's duration_s.
    #[arg(long)]
    pub duration: Option<f64>,
    /// No progress line.
    #[arg(long)]
    pub quiet: bool,
    /// λd of part 2 (N).
    #[arg(long, default_value_t = 15.0)]
    pub force2: f64,
    /// Tool target of part 1 X,Y (m); default: the scenario's setpoint.initial_tool, or
    /// 3 cm from the start position.
    #[arg(long, value_parser = parse_xy, allow_hyphen_values = true)]
    pub pos1: Option<[f64; 2]>,
    /// Tool target of part 2 X,Y (m); default 5 cm from part 1's.
    #[arg(long, value_parser = parse_xy, allow_hyphen_values = true)]
    pub pos2: Option<[f64; 2]>,
    /// Force settle tolerance (N); default the README's band max(5 % λd, 0.5 N).
    #[arg(long)]
    pub force_tol: Option<f64>,
    /// Position settle tolerance (m).
    #[arg(long, default_value_t = 0.005)]
    pub pos_tol: f64,
    /// Write the summary as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// A controller parameter `name:=value` (repeatable).
    #[arg(short = 'c', long = "controller-param", value_name = "NAME:=VALUE")]
    pub controller_param: Vec<String>,
    /// A simulator parameter `name:=value` (repeatable).
    #[arg(short = 's', long = "sim-param", value_name = "NAME:=VALUE")]
    pub sim_param: Vec<String>,
}

fn parse_xy(s: &str) -> Result<[f64; 2], String> {
    let v: Vec<f64> = s.split(',').map(|x| x.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|_| "expected X,Y".to_string())?;
    match v[..] {
        [x, y] => Ok([x, y]),
        _ => Err("expected X,Y".into()),
    }
}

/// What one demo run does, resolved from the scenario and the flags.
struct Plan {
    lockstep: bool,
    quiet: bool,
    scenario: PathBuf,
    duration: f64,
    rate: f64,
    force1: f64,
    force2: f64,
    pos1: Option<[f64; 2]>,
    pos2: Option<[f64; 2]>,
    /// The first target is the controller's own (setpoint.initial_tool): none is sent.
    initial_target: bool,
    force_tol: Option<f64>,
    pos_tol: f64,
    json: Option<PathBuf>,
    ctl_args: Vec<String>,
    sim_args: Vec<String>,
}

fn plan(d: &DemoArgs) -> Result<Plan, String> {
    let path = d.scenario.clone().unwrap_or_else(|| PathBuf::from("config/scenarios/paper.yaml"));
    let mut sc = Scenario::load(&path).map_err(|e| format!("{e:#}"))?;
    for (sim, list) in [(false, &d.controller_param), (true, &d.sim_param)] {
        for kv in list {
            let (k, v) = kv.split_once(":=").ok_or_else(|| format!("expected name:=value, got '{kv}'"))?;
            sc.set(sim, k, v, if sim { "-s" } else { "-c" }).map_err(|e| format!("{e:#}"))?;
        }
    }
    let p = control::Params::from_values(&sc.controller).map_err(|e| e.to_string())?;
    let duration = d.duration.unwrap_or(2.0 * sc.duration_s);
    if !(duration > 0.0 && duration.is_finite()) {
        return Err("--duration must be > 0".into());
    }
    let initial = (p.initial_tool.len() == 3).then(|| [p.initial_tool[0], p.initial_tool[1]]);
    let to_args = |ov: &[(String, String)]| ov.iter().flat_map(|(k, v)| ["-p".to_string(), format!("{k}:={v}")]).collect::<Vec<_>>();
    Ok(Plan {
        lockstep: d.lockstep,
        quiet: d.quiet,
        scenario: path,
        duration,
        rate: p.rate_hz,
        force1: p.sp_force,
        force2: d.force2,
        pos1: d.pos1.or(initial),
        pos2: d.pos2,
        initial_target: d.pos1.is_none() && initial.is_some(),
        force_tol: d.force_tol,
        pos_tol: d.pos_tol,
        json: d.json.clone(),
        ctl_args: to_args(&sc.controller_overrides),
        sim_args: to_args(&sc.sim_overrides),
    })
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

pub fn demo_main(d: DemoArgs) -> ExitCode {
    node::init_logging();
    let p = match plan(&d) {
        Ok(p) => p,
        Err(m) => {
            eprintln!("hybrid-smc demo: {m}");
            return ExitCode::from(2);
        }
    };
    match run(&p) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(m) => {
            eprintln!("hybrid-smc demo: {m}");
            ExitCode::from(1)
        }
    }
}

fn run(d: &Plan) -> Result<bool, String> {
    if std::env::var("NETNS_RUN_INSIDE").is_err() {
        tracing::warn!("not inside netns-run: DDS traffic is not isolated (use launch-scripts/demo.sh)");
    }
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let mode = if d.lockstep { "lockstep" } else { "realtime" };
    let mut sim_cmd = vec!["sim".to_string(), "--ros-args".into(), "-p".into(), format!("mode:={mode}"), "-p".into(), format!("control_period:={}", 1.0 / d.rate), "-p".into(), format!("rate_hz:={}", d.rate)];
    sim_cmd.extend(d.sim_args.iter().cloned());
    let trigger = if d.lockstep { "measurement" } else { "timer" };
    let mut ctl_cmd = vec!["controller".to_string(), "--ros-args".into(), "-p".into(), format!("trigger:={trigger}")];
    if d.lockstep {
        // every step on /hybrid_smc/state: settle times at the control-period resolution
        ctl_cmd.push("-p".into());
        ctl_cmd.push(format!("state_rate_hz:={}", d.rate.min(1000.0)));
    }
    ctl_cmd.extend(d.ctl_args.iter().cloned());
    // validate both configurations before starting anything (exit 2, nothing half started)
    node::sim_node::configure(&sim_cmd[1..]).map_err(|(m, _)| format!("sim parameters: {m}"))?;
    node::controller::configure(&ctl_cmd[1..]).map_err(|(m, _)| format!("controller parameters: {m}"))?;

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
        d.rate, d.scenario.display(), d.duration, d.duration / 2.0);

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
    if !d.initial_target {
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
            let fe = m.force - f;
            let pe = ((m.tool_position.x - p[0]).powi(2) + (m.tool_position.y - p[1]).powi(2)).sqrt();
            if t >= half && second_sent {
                err2.push((t, fe));
                perr2.push((t, pe));
            } else if t < half {
                err1.push((t, fe));
                perr1.push((t, pe));
            }
            lambda_max = lambda_max.max(m.force);
            if t > 0.5 {
                lambda_min_after = lambda_min_after.min(m.force);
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
                t, last.force, last.force_setpoint, last.tool_position.x, last.tool_position.y, smax, last.phase_name, last.overruns, last.rejected_inputs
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
    // the README's band unless a tolerance was given
    let (tol1, tol2) = match d.force_tol {
        Some(t) => (t, t),
        None => (convergence::force_band(d.force1), convergence::force_band(d.force2)),
    };
    let fs1 = convergence::settle_time(&err1, tol1);
    let ps1 = convergence::settle_time(&perr1, d.pos_tol);
    let fs2 = convergence::settle_time(&err2, tol2).map(|x| x - half);
    let ps2 = convergence::settle_time(&perr2, d.pos_tol).map(|x| x - half);
    let fin = |v: &[(f64, f64)]| v.last().map(|x| x.1.abs()).unwrap_or(f64::NAN);
    let converged = fs1.is_some() && ps1.is_some() && fs2.is_some() && ps2.is_some();
    let o = |x: Option<f64>| x.map(|v| format!("{v:.3} s")).unwrap_or_else(|| "not settled".into());
    println!("demo summary ({mode}, {} Hz, {:.1} s sim time in {:.1} s wall):", d.rate, d.duration, wall0.elapsed().as_secs_f64());
    println!("  part 1: λd = {:.2} N, target ({:+.4}, {:+.4}) m: force settled {} (tol {:.2} N), position settled {} (tol {} m), final |λ−λd| = {:.3} N, |p−pd| = {:.2e} m",
        d.force1, pos1[0], pos1[1], o(fs1), tol1, o(ps1), d.pos_tol, fin(&err1), fin(&perr1));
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
    use clap::Parser;

    #[derive(Parser)]
    struct T {
        #[command(flatten)]
        d: DemoArgs,
    }

    #[test]
    fn args() {
        let t = T::try_parse_from(["demo", "--lockstep", "--pos1", "0.5,0.1", "-c", "gains.k2:=20"]).unwrap();
        assert!(t.d.lockstep);
        assert_eq!(t.d.pos1, Some([0.5, 0.1]));
        assert!(T::try_parse_from(["demo", "--bogus"]).is_err());
        assert!(T::try_parse_from(["demo", "--pos1", "0.5"]).is_err());
    }
}
