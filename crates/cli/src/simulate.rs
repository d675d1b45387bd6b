//! `hybrid-smc simulate`: the closed loop in one process (no DDS), with the deployed
//! tick.
//!
//! The plant is the simulator node's (`node::sim_node::build_plant`: the constrained
//! DAE with a plant that differs from the controller's nominal model — mass scale,
//! friction, sensor noise); the controller is the controller node's tick
//! (`control::Pipeline`: λ from the wrench, safety supervisor, law, limits, ramp
//! backstop, first start) at a fixed period T with a zero-order hold: at t_k it reads
//! the sensors (λ produced by the torque held over the previous period), computes τ_k,
//! and the simulator advances T with τ_k held (sim dt finer, default 0.1 ms). So the
//! numbers it reports are the deployed controller's ([`session`]).
//!
//! Writes DIR/summary.json, DIR/trace.csv (every control period) and PNG figures.
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};

use arm::Model;
use hybrid::{Law, Mode};

pub mod metrics;
mod plot;
mod png;
pub mod scenario;
pub mod session;

use metrics::{Row, RunInfo};
use scenario::Scenario;
use session::Session;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario YAML (e.g. config/scenarios/paper.yaml).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
    /// Position law (controller parameter `law`): second-order, second-order-observer,
    /// first-order, super-twisting. Default: the scenario's.
    #[arg(long, value_parser = |s: &str| s.parse::<Law>())]
    pub controller: Option<Law>,
    /// Controller parameter `mode`: known-j or uncertain-j. Default: the scenario's.
    #[arg(long, value_parser = |s: &str| s.parse::<Mode>())]
    pub mode: Option<Mode>,
    /// Control period T in milliseconds (controller parameter `rate_hz` = 1000/T).
    #[arg(long)]
    pub period_ms: Option<f64>,
    /// λd in newtons (controller parameter `setpoint.force`).
    #[arg(long)]
    pub force: Option<f64>,
    /// Plant mass (and inertia) scale relative to the controller's nominal model (sim
    /// parameters `plant.mass_scale`, `plant.inertia_scale`).
    #[arg(long)]
    pub plant_mass_scale: Option<f64>,
    /// Simulated duration (s).
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// Sensor-noise seed (sim parameter `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Multiply every sensor-noise standard deviation by this (0 = ideal sensors).
    #[arg(long)]
    pub noise_scale: Option<f64>,
    /// Any controller parameter, `name:=value` (repeatable), as `-p` of the controller node.
    #[arg(short = 'c', long = "controller-param", value_name = "NAME:=VALUE")]
    pub controller_param: Vec<String>,
    /// Any simulator parameter, `name:=value` (repeatable), as `-p` of the sim node.
    #[arg(short = 's', long = "sim-param", value_name = "NAME:=VALUE")]
    pub sim_param: Vec<String>,
    /// Skip the PNG figures.
    #[arg(long)]
    pub no_figures: bool,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: Args) -> ExitCode {
    match run_inner(&a) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => {
            eprintln!("hybrid-smc simulate: did not converge (see {}/summary.json)", a.out.display());
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("hybrid-smc simulate: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// The scenario with the command line's overrides applied (each a parameter of one of
/// the two nodes).
pub fn scenario_with(a: &Args) -> Result<Scenario> {
    let mut sc = Scenario::load(&a.scenario)?;
    let pos = |x: f64, what: &str| -> Result<f64> {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            bail!("{what} must be > 0")
        }
    };
    if let Some(l) = a.controller {
        sc.set(false, "law", l.name(), "--controller")?;
    }
    if let Some(m) = a.mode {
        sc.set(false, "mode", m.name(), "--mode")?;
    }
    if let Some(t) = a.period_ms {
        sc.set(false, "rate_hz", &format!("{:?}", 1e3 / pos(t, "--period-ms")?), "--period-ms")?;
    }
    if let Some(f) = a.force {
        if !(f.is_finite() && f >= 0.0) {
            bail!("--force must be >= 0");
        }
        sc.set(false, "setpoint.force", &format!("{f:?}"), "--force")?;
    }
    if let Some(s) = a.plant_mass_scale {
        let s = pos(s, "--plant-mass-scale")?;
        sc.set(true, "plant.mass_scale", &format!("{s:?}"), "--plant-mass-scale")?;
        sc.set(true, "plant.inertia_scale", &format!("{s:?}"), "--plant-mass-scale")?;
    }
    if let Some(d) = a.duration_s {
        sc.duration_s = pos(d, "--duration-s")?;
    }
    if let Some(s) = a.seed {
        sc.set(true, "seed", &s.to_string(), "--seed")?;
    }
    if let Some(k) = a.noise_scale {
        if !(k.is_finite() && k >= 0.0) {
            bail!("--noise-scale must be >= 0");
        }
        for name in ["sensors.q_noise_std", "sensors.v_noise_std", "sensors.force_noise_std"] {
            let cur = match sc.sim.get(name) {
                Some(params::Value::Double(x)) => *x,
                _ => 0.0,
            };
            sc.set(true, name, &format!("{:?}", cur * k), "--noise-scale")?;
        }
    }
    for (sim, list, flag) in [(false, &a.controller_param, "-c"), (true, &a.sim_param, "-s")] {
        for kv in list {
            let Some((k, v)) = kv.split_once(":=") else { bail!("{flag} expects name:=value, got '{kv}'") };
            sc.set(sim, k, v, flag)?;
        }
    }
    Ok(sc)
}

fn run_inner(a: &Args) -> Result<bool> {
    let wall = Instant::now();
    let sc = scenario_with(a)?;
    let mut s = Session::new(&sc)?;
    let p = s.cfg.params.clone();
    let (period, n) = (s.period, s.plant.model.nv());
    let model = s.plant.model.clone();
    let q1_idx: Vec<usize> = (0..n).filter(|&j| j != s.pipe.model().q2).collect();
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    if !a.quiet {
        eprintln!(
            "simulate: {} | law {} | mode {} | T = {} ms | sim dt = {:.4} ms | λd = {} N | plant mass ×{} | {} s",
            a.scenario.display(), p.law, p.mode, period * 1e3, s.plant.simu.config().dt * 1e3, p.sp_force, s.plant.p.mass_scale, sc.duration_s
        );
        let rep = s.pipe.law().gain_report();
        eprintln!("gains: {} ({})", rep.title, if rep.certified() { "certified" } else { "not certified" });
    }

    // ---- loop
    let steps = (sc.duration_s / period).round() as usize;
    let mut rows: Vec<Row> = Vec::with_capacity(steps + 1);
    let t_offset = s.plant.simu.time();
    let mut rejections = 0u64;
    let mut not_running = 0u64;
    let mut next_report = 0.1;
    let mut prev_tau = s.tau.clone();
    for k in 0..=steps {
        let t = t_offset + k as f64 * period;
        let tick = s.tick();
        s.pipe.events().drain(|e| {
            if let control::Event::LawRefused(_) = e {
                rejections += 1;
            }
        });
        if tick.out.decision.state != safety::State::Running {
            not_running += 1;
        }
        let d = *s.pipe.law().diagnostics();
        let (qt, vt) = (s.plant.simu.q(), s.plant.simu.v());
        let s1: Vec<f64> = q1_idx.iter().enumerate().map(|(i, &j)| (vt[j] - d.q1d_dot[i]) + p.c[i.min(p.c.len() - 1)] * (qt[j] - d.q1d[i])).collect();
        let (res_p, _) = s.plant.simu.residuals();
        let tau_dot: Vec<f64> = s.tau.iter().zip(&prev_tau).map(|(a, b)| (a - b) / period).collect();
        prev_tau.copy_from_slice(&s.tau);
        let row = Row {
            t,
            s1,
            s1_meas: d.s1[..n - 1].to_vec(),
            lambda: s.plant.simu.lambda(),
            lambda_meas: s.pipe.lambda(),
            lambda_d: d.lambda_d,
            q: qt.to_vec(),
            qd: vt.to_vec(),
            q1d: d.q1d[..n - 1].to_vec(),
            tau: s.tau.clone(),
            tau_dot,
            sliding: d.phase == hybrid::Phase::Sliding,
            residual: if s.plant.simu.in_contact() { res_p } else { 0.0 },
            tool: s.plant.simu.tool_position(),
        };
        let bad = !row.tau.iter().all(|x| x.is_finite());
        if !a.quiet && t >= next_report * sc.duration_s - 1e-12 {
            let s1max = row.s1.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            eprintln!(
                "  t = {:6.3} s  ({:3.0} %)  max|s1| = {:.2e}  λ = {:7.3} N  λd = {:6.2} N  {}",
                t, 100.0 * t / sc.duration_s, s1max, row.lambda, row.lambda_d, tick.out.decision.state.name()
            );
            next_report += 0.1;
        }
        rows.push(row);
        if bad || k == steps {
            break;
        }
        if let Err(e) = s.advance() {
            eprintln!("simulator stopped at t = {t:.4} s: {e}");
            break;
        }
    }

    let summary = metrics::summarize(
        &rows,
        RunInfo {
            controller: p.law.name().to_string(),
            mode: p.mode.name().to_string(),
            period_s: period,
            duration_s: sc.duration_s,
            lambda_d_n: p.sp_force,
            plant_mass_scale: s.plant.p.mass_scale,
            seed: s.plant.p.seed as u64,
            contact_threshold_n: p.contact_threshold,
            rejections,
            periods_not_running: not_running,
            wall_time_s: wall.elapsed().as_secs_f64(),
        },
    );
    let mut js = serde_json::to_value(&summary)?;
    if let Some(o) = js.as_object_mut() {
        let rep = s.pipe.law().gain_report();
        o.insert("gain_report".into(), serde_json::json!({ "title": rep.title, "certified": rep.certified(), "text": format!("{rep}") }));
        o.insert("scenario".into(), serde_json::json!(a.scenario.display().to_string()));
        o.insert("safety_counters".into(), serde_json::json!(s.pipe.supervisor().counters().iter().filter(|(_, v)| *v > 0).collect::<std::collections::BTreeMap<_, _>>()));
    }
    std::fs::write(a.out.join("summary.json"), serde_json::to_string_pretty(&js)?)?;
    write_trace(&a.out.join("trace.csv"), &rows, &model)?;
    if !a.no_figures {
        figures(&a.out, &rows, &model, &q1_idx).context("writing figures")?;
    }
    if !a.quiet {
        eprintln!(
            "done in {:.2} s: converged = {}, s1 settle = {:?} s, force settle = {:?} s, TV(τ) after settling = {:?} N·m/s per s",
            wall.elapsed().as_secs_f64(), summary.converged, summary.s1_settle_time_s, summary.force_settle_time_s, summary.tau_total_variation_per_s
        );
        eprintln!("wrote {}/summary.json, trace.csv{}", a.out.display(), if a.no_figures { "" } else { ", *.png" });
    }
    Ok(summary.converged)
}

fn write_trace(path: &Path, rows: &[Row], model: &Model) -> Result<()> {
    let f = std::fs::File::create(path)?;
    let mut w = std::io::BufWriter::new(f);
    let names = model.joint_names();
    let n1 = rows.first().map(|r| r.s1.len()).unwrap_or(0);
    let mut h = String::from("t");
    for i in 0..n1 {
        h += &format!(",s1_{i}");
    }
    for i in 0..n1 {
        h += &format!(",s1_meas_{i}");
    }
    h += ",s2,lambda,lambda_meas,lambda_d";
    for j in names {
        h += &format!(",q_{j}");
    }
    for j in names {
        h += &format!(",v_{j}");
    }
    for i in 0..n1 {
        h += &format!(",q1d_{i}");
    }
    for j in names {
        h += &format!(",tau_{j}");
    }
    for j in names {
        h += &format!(",taudot_{j}");
    }
    h += ",sliding,residual_m,tool_x,tool_y,tool_z";
    writeln!(w, "{h}")?;
    for r in rows {
        let mut line = format!("{:.6}", r.t);
        for x in r.s1.iter().chain(&r.s1_meas) {
            line += &format!(",{x:.6e}");
        }
        line += &format!(",{:.6e},{:.6e},{:.6e},{:.6e}", r.lambda - r.lambda_d, r.lambda, r.lambda_meas, r.lambda_d);
        for x in r.q.iter().chain(&r.qd).chain(&r.q1d).chain(&r.tau).chain(&r.tau_dot) {
            line += &format!(",{x:.8e}");
        }
        line += &format!(",{},{:.3e},{:.6},{:.6},{:.6}", r.sliding as u8, r.residual, r.tool[0], r.tool[1], r.tool[2]);
        writeln!(w, "{line}")?;
    }
    w.flush()?;
    Ok(())
}

fn figures(out: &Path, rows: &[Row], model: &Model, q1_idx: &[usize]) -> Result<()> {
    use plot::{plot_panels, Panel};
    let t: Vec<f64> = rows.iter().map(|r| r.t).collect();
    let names = model.joint_names();
    let n = names.len();
    let n1 = q1_idx.len();
    let col = |f: &dyn Fn(&Row) -> f64| -> Vec<f64> { rows.iter().map(f).collect() };
    let s1: Vec<Vec<f64>> = (0..n1).map(|i| col(&|r| r.s1[i])).collect();
    let s1_log: Vec<Vec<f64>> = (0..n1).map(|i| col(&|r| r.s1[i].abs().max(1e-9).log10())).collect();
    let s2 = col(&|r| r.lambda - r.lambda_d);
    let lam = col(&|r| r.lambda);
    let lam_meas = col(&|r| r.lambda_meas);
    let lam_d = col(&|r| r.lambda_d);
    let q: Vec<Vec<f64>> = (0..n).map(|j| col(&|r| r.q[j])).collect();
    let tau: Vec<Vec<f64>> = (0..n).map(|j| col(&|r| r.tau[j])).collect();
    let taud: Vec<Vec<f64>> = (0..n).map(|j| col(&|r| r.tau_dot[j])).collect();
    let s1_name = |i: usize| format!("s1[{}] ({})", i, names[q1_idx[i]]);
    plot_panels(
        &out.join("fig04_05_s1.png"),
        &t,
        &[
            Panel { title: "s1 components (paper Fig. 4-5)".into(), ylabel: "s1 [rad/s]", series: (0..n1).map(|i| (s1_name(i), s1[i].as_slice())).collect(), hlines: vec![] },
            Panel { title: "log10 |s1| (settling threshold 1e-2)".into(), ylabel: "log10|s1|", series: (0..n1).map(|i| (s1_name(i), s1_log[i].as_slice())).collect(), hlines: vec![(-2.0, "1e-2".into())] },
        ],
    )?;
    plot_panels(
        &out.join("fig06_07_force.png"),
        &t,
        &[
            Panel { title: "s2 = λ − λd (paper Fig. 6)".into(), ylabel: "s2 [N]", series: vec![("s2".into(), s2.as_slice())], hlines: vec![(0.0, "0".into())] },
            Panel {
                title: "Lagrange multiplier λ = normal force (paper Fig. 7)".into(),
                ylabel: "λ [N]",
                series: vec![("λ (true)".into(), lam.as_slice()), ("λ measured".into(), lam_meas.as_slice()), ("λd".into(), lam_d.as_slice())],
                hlines: vec![],
            },
        ],
    )?;
    plot_panels(
        &out.join("fig08_09_joints.png"),
        &t,
        &[Panel { title: "joint coordinates (paper Fig. 8-9)".into(), ylabel: "q [rad]", series: (0..n).map(|j| (names[j].clone(), q[j].as_slice())).collect(), hlines: vec![] }],
    )?;
    plot_panels(
        &out.join("fig10_11_tau.png"),
        &t,
        &[Panel { title: "continuous control torques τ (paper Fig. 10-11)".into(), ylabel: "τ [N·m]", series: (0..n).map(|j| (names[j].clone(), tau[j].as_slice())).collect(), hlines: vec![] }],
    )?;
    plot_panels(
        &out.join("fig12_13_tau_dot.png"),
        &t,
        &(0..n)
            .map(|j| Panel { title: format!("τ' = v, switching (paper Fig. 12-13): {}", names[j]), ylabel: "τ' [N·m/s]", series: vec![(names[j].clone(), taud[j].as_slice())], hlines: vec![] })
            .collect::<Vec<_>>(),
    )?;
    Ok(())
}
