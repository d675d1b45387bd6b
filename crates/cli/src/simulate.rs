//! `hybrid-smc simulate`: the closed loop in one process (no DDS).
//!
//! The simulator (crate `sim`) runs the constrained DAE with a plant that differs from the
//! controller's nominal model (mass scale, friction, sensor noise); the controller (crate
//! `hybrid`) runs at a fixed period T with a zero-order hold: at t_k it reads the sensors
//! (λ produced by the torque held over the previous period), computes τ_k, and the
//! simulator advances T with τ_k held (sim dt finer, default 0.1 ms).
//!
//! Writes DIR/summary.json, DIR/trace.csv (every control period) and PNG figures.
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use nalgebra::Vector3;

use arm::{Model, Plane};
use hybrid::{Controller, Law, Measurement, Mode};

mod metrics;
mod plot;
mod png;
mod scenario;

use metrics::{Row, RunInfo};
use scenario::Scenario;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario YAML (e.g. config/scenarios/paper.yaml).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
    /// Position law: second-order (Algorithm 1 on s1), second-order-observer, first-order,
    /// super-twisting. Default: the scenario's.
    #[arg(long)]
    pub controller: Option<String>,
    /// known-j or uncertain-j. Default: the scenario's.
    #[arg(long)]
    pub mode: Option<String>,
    /// Control period T in milliseconds.
    #[arg(long)]
    pub period_ms: Option<f64>,
    /// λd in newtons.
    #[arg(long)]
    pub force: Option<f64>,
    /// Plant mass (and inertia) scale relative to the controller's nominal model.
    #[arg(long)]
    pub plant_mass_scale: Option<f64>,
    /// Simulated duration (s).
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// Sensor-noise seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Multiply every sensor-noise standard deviation by this (0 = ideal sensors).
    #[arg(long)]
    pub noise_scale: Option<f64>,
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

fn parse_law(s: &str, cur: Law) -> Result<Law> {
    Ok(match s {
        "second-order" => Law::SecondOrder,
        "second-order-observer" | "observer" => Law::SecondOrderObserver,
        "first-order" => match cur {
            Law::FirstOrder { boundary_layer } => Law::FirstOrder { boundary_layer },
            _ => Law::FirstOrder { boundary_layer: 0.0 },
        },
        "super-twisting" => Law::SuperTwisting,
        _ => bail!("--controller must be second-order, second-order-observer, first-order or super-twisting (got `{s}`)"),
    })
}

fn run_inner(a: &Args) -> Result<bool> {
    let wall = Instant::now();
    let (mut sc, urdf) = Scenario::load(&a.scenario)?;
    // ---- overrides
    if let Some(c) = &a.controller {
        sc.controller.law = parse_law(c, sc.controller.law)?;
    }
    if let Some(m) = &a.mode {
        sc.controller.mode = match m.as_str() {
            "known-j" => Mode::KnownJ,
            "uncertain-j" => Mode::UncertainJ,
            _ => bail!("--mode must be known-j or uncertain-j"),
        };
    }
    if let Some(t) = a.period_ms {
        if !(t.is_finite() && t > 0.0) {
            bail!("--period-ms must be > 0");
        }
        sc.controller.period_s = t * 1e-3;
    }
    if let Some(f) = a.force {
        if !(f.is_finite() && f >= 0.0) {
            bail!("--force must be >= 0");
        }
        sc.setpoint.lambda_d = f;
    }
    if let Some(s) = a.plant_mass_scale {
        if !(s.is_finite() && s > 0.0) {
            bail!("--plant-mass-scale must be > 0");
        }
        sc.sim.plant.mass_scale = s;
        sc.sim.plant.inertia_scale = s;
    }
    if let Some(d) = a.duration_s {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration-s must be > 0");
        }
        sc.duration_s = d;
    }
    if let Some(s) = a.seed {
        sc.sim.seed = s;
    }
    if let Some(k) = a.noise_scale {
        let s = &mut sc.sim.sensors;
        s.q_noise_std *= k;
        s.v_noise_std *= k;
        s.force_noise_std *= k;
        s.torque_noise_std *= k;
    }
    let period = sc.controller.period_s;
    // the simulator step must divide the control period
    let sub = (period / sc.sim.dt - 1e-9).ceil().max(1.0);
    sc.sim.dt = period / sub;
    let sub = sub as u64;

    // ---- model, plane, simulator
    let g = Vector3::new(sc.gravity[0], sc.gravity[1], sc.gravity[2]);
    let model = Model::from_urdf_file(&urdf, &sc.tool_frame)
        .with_context(|| format!("loading URDF {}", urdf.display()))?
        .with_gravity(g);
    let plane = Plane::new(Vector3::new(sc.plane.normal[0], sc.plane.normal[1], sc.plane.normal[2]), sc.plane.offset)
        .map_err(|e| anyhow!("plane: {e}"))?;
    let n = model.nv();
    let q0 = initial_q(&sc, &model, &plane)?;
    let mut simu = sim::Simulator::new(&model, plane, sc.sim.clone()).map_err(|e| anyhow!("simulator: {e}"))?;
    simu.reset(&q0, &vec![0.0; n]).map_err(|e| anyhow!("simulator reset: {e}"))?;

    let cfg = sc.controller.clone();
    let q2 = cfg.q2_index().ok_or_else(|| anyhow!("controller.q2_joint not in joint_names"))?;
    let q1_idx: Vec<usize> = (0..n).filter(|&j| j != q2).collect();
    let c = cfg.c.clone();
    let law_name = cfg.law.name().to_string();
    let mode_name = match cfg.mode {
        Mode::KnownJ => "known-j",
        Mode::UncertainJ => "uncertain-j",
    };
    let mut ctrl = Controller::new(cfg.clone(), Some(model.clone()), plane).map_err(|e| anyhow!("controller: {e}"))?;
    let sp = sc.setpoint.to_setpoint()?;

    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    if !a.quiet {
        eprintln!(
            "simulate: {} | law {law_name} | mode {mode_name} | T = {} ms | sim dt = {:.4} ms | λd = {} N | plant mass ×{} | {} s",
            a.scenario.display(),
            period * 1e3,
            sc.sim.dt * 1e3,
            sc.setpoint.lambda_d,
            sc.sim.plant.mass_scale,
            sc.duration_s
        );
        let rep = ctrl.gain_report();
        eprintln!("gains: {} ({})", rep.title, if rep.certified() { "certified" } else { "not certified" });
    }

    // ---- loop
    let steps = (sc.duration_s / period).round() as usize;
    let mut meas = sim::Measurement::new(n);
    let mut tau = vec![0.0; n];
    let mut rows: Vec<Row> = Vec::with_capacity(steps + 1);
    let nrm = plane.normal;
    let lambda_of = |m: &sim::Measurement| -> f64 {
        let r = &m.frame_rotation;
        let f = &m.force;
        let w = [
            r[0][0] * f[0] + r[0][1] * f[1] + r[0][2] * f[2],
            r[1][0] * f[0] + r[1][1] * f[1] + r[1][2] * f[2],
            r[2][0] * f[0] + r[2][1] * f[1] + r[2][2] * f[2],
        ];
        nrm.x * w[0] + nrm.y * w[1] + nrm.z * w[2]
    };
    // optional holding phase (one period) with the nominal gravity + preload torque
    let mut effort = vec![0.0; n];
    {
        let mut data = arm::Data::new(&model);
        arm::compute_gravity(&model, &mut data, &q0);
        effort.copy_from_slice(data.gravity_torque.as_slice());
        if sc.initial.preload_n > 0.0 {
            arm::compute_tool_jacobian(&model, &mut data, &q0);
            let j = &data.tool_jacobian;
            for (c, e) in effort.iter_mut().enumerate() {
                *e -= (nrm.x * j[(0, c)] + nrm.y * j[(1, c)] + nrm.z * j[(2, c)]) * sc.initial.preload_n;
            }
        }
    }
    let t_offset = if sc.initial.preload_n > 0.0 {
        simu.advance(&effort, sub as f64 * sc.sim.dt).map_err(|e| anyhow!("holding phase: {e}"))?;
        period
    } else {
        0.0
    };
    simu.measure(&mut meas);
    let m0 = Measurement { t: meas.t, q: &meas.q, v: &meas.v, lambda: lambda_of(&meas), effort: Some(&effort) };
    ctrl.start(&m0).map_err(|e| anyhow!("controller start: {e}"))?;
    tau.copy_from_slice(&ctrl.diagnostics().tau[..n]);
    let mut rejections = 0u64;
    let mut next_report = 0.1;
    for k in 0..=steps {
        let t = t_offset + k as f64 * period;
        simu.measure(&mut meas);
        let lam_meas = lambda_of(&meas);
        let hm = Measurement { t: meas.t, q: &meas.q, v: &meas.v, lambda: lam_meas, effort: None };
        if ctrl.step(&hm, &sp, &mut tau).is_err() {
            rejections += 1; // hold the previous torque
        }
        let d = ctrl.diagnostics();
        let (qt, vt) = (simu.q(), simu.v());
        let mut s1 = Vec::with_capacity(n - 1);
        for (i, &j) in q1_idx.iter().enumerate() {
            s1.push((vt[j] - d.q1d_dot[i]) + c[i] * (qt[j] - d.q1d[i]));
        }
        let (res_p, _) = simu.residuals();
        let row = Row {
            t,
            s1,
            s1_meas: d.s1[..n - 1].to_vec(),
            lambda: simu.lambda(),
            lambda_meas: lam_meas,
            lambda_d: d.lambda_d,
            q: qt.to_vec(),
            qd: vt.to_vec(),
            q1d: d.q1d[..n - 1].to_vec(),
            tau: tau.clone(),
            tau_dot: d.tau_dot[..n].to_vec(),
            sliding: d.phase == hybrid::Phase::Sliding,
            residual: if simu.in_contact() { res_p } else { 0.0 },
            tool: simu.tool_position(),
        };
        let bad = !row.tau.iter().all(|x| x.is_finite());
        if !a.quiet && t >= next_report * sc.duration_s - 1e-12 {
            let s1max = row.s1.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            eprintln!(
                "  t = {:6.3} s  ({:3.0} %)  max|s1| = {:.2e}  λ = {:7.3} N  λd = {:6.2} N",
                t,
                100.0 * t / sc.duration_s,
                s1max,
                row.lambda,
                row.lambda_d
            );
            next_report += 0.1;
        }
        rows.push(row);
        if bad {
            break;
        }
        if k == steps {
            break;
        }
        if let Err(e) = simu.advance(&tau, sub as f64 * sc.sim.dt) {
            eprintln!("simulator stopped at t = {t:.4} s: {e}");
            break;
        }
    }

    let summary = metrics::summarize(
        &rows,
        RunInfo {
            controller: law_name.clone(),
            mode: mode_name.into(),
            period_s: period,
            duration_s: sc.duration_s,
            lambda_d_n: sc.setpoint.lambda_d,
            plant_mass_scale: sc.sim.plant.mass_scale,
            seed: sc.sim.seed,
            contact_threshold_n: cfg.contact_threshold_n,
            rejections,
            wall_time_s: wall.elapsed().as_secs_f64(),
        },
    );
    let mut js = serde_json::to_value(&summary)?;
    if let Some(o) = js.as_object_mut() {
        let rep = ctrl.gain_report();
        o.insert(
            "gain_report".into(),
            serde_json::json!({ "title": rep.title, "certified": rep.certified(), "text": format!("{rep}") }),
        );
        o.insert("scenario".into(), serde_json::json!(a.scenario.display().to_string()));
    }
    std::fs::write(a.out.join("summary.json"), serde_json::to_string_pretty(&js)?)?;
    write_trace(&a.out.join("trace.csv"), &rows, &model)?;
    if !a.no_figures {
        figures(&a.out, &rows, &model, &q1_idx).context("writing figures")?;
    }
    if !a.quiet {
        eprintln!(
            "done in {:.2} s: converged = {}, s1 settle = {:?} s, force settle = {:?} s, TV(τ) after settling = {:?} N·m/s per s",
            wall.elapsed().as_secs_f64(),
            summary.converged,
            summary.s1_settle_time_s,
            summary.force_settle_time_s,
            summary.tau_total_variation_per_s
        );
        eprintln!("wrote {}/summary.json, trace.csv{}", a.out.display(), if a.no_figures { "" } else { ", *.png" });
    }
    Ok(summary.converged)
}

fn initial_q(sc: &Scenario, model: &Model, plane: &Plane) -> Result<Vec<f64>> {
    let n = model.nv();
    if let Some(q) = &sc.initial.q {
        if q.len() != n {
            bail!("initial.q has {} entries, the model has {n} joints", q.len());
        }
        return Ok(q.clone());
    }
    let Some(t) = sc.initial.tool else { bail!("initial needs `q` or `tool`") };
    let mut q = sc.initial.seed.clone().unwrap_or_else(|| vec![0.0; n]);
    if q.len() != n {
        bail!("initial.seed has {} entries, the model has {n} joints", q.len());
    }
    let mut data = arm::Data::new(model);
    hybrid::ik::solve(model, &mut data, plane, [t.x, t.y, t.pitch], &mut q).map_err(|e| anyhow!("initial IK: {e}"))?;
    Ok(q)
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
