//! Simulator benchmarks: RK4 step cost at 0.1 ms, and accuracy vs cost.
//!
//! `cargo bench -p sim --bench sim`
use std::hint::black_box;
use std::time::Instant;

use arm::{Model, Plane};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use sim::{ContactModel, Integrator, PlantConfig, SimConfig, Simulator};

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf");
const Q0: [f64; 4] = [-1.5, 0.0, 0.3, 1.0080460316398414];
/// meta.tau_constant of shared/reference/dyn/mujoco_plane_trajectory.json
const TAU: [f64; 4] = [0.3, -9.908467545662793, -1.0295275456627924, 0.25799274446699777];

fn model() -> Model {
    Model::from_urdf_file(URDF, "tool0").unwrap()
}
fn plane() -> Plane {
    Plane::new(Vector3::new(0.0, 0.0, 1.0), 0.05).unwrap()
}
fn cfg(dt: f64, integrator: Integrator, contact: ContactModel) -> SimConfig {
    SimConfig { dt, integrator, contact, plant: PlantConfig { viscous: vec![1.0], ..PlantConfig::default() }, ..SimConfig::default() }
}
fn sim(c: SimConfig) -> Simulator {
    let mut s = Simulator::new(&model(), plane(), c).unwrap();
    s.reset(&Q0, &[0.0; 4]).unwrap();
    s
}

fn bench_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("step_0.1ms");
    for (name, contact) in [
        ("rk4_bilateral", ContactModel::Bilateral),
        ("rk4_unilateral", ContactModel::Unilateral { landing_tolerance_m: 1e-9 }),
        ("rk4_compliant", ContactModel::Compliant { stiffness: 1e5, damping: 300.0 }),
    ] {
        let mut s = sim(cfg(1e-4, Integrator::Rk4, contact));
        g.bench_function(name, |b| {
            b.iter(|| {
                if s.time() > 5.0 {
                    s.reset(&Q0, &[0.0; 4]).unwrap();
                }
                s.step(black_box(&TAU)).unwrap()
            })
        });
    }
    // one model evaluation, for the ratio (RK4 needs 4 per step)
    let mdl = model();
    let mut d = arm::Data::new(&mdl);
    let v = [0.1, -0.2, 0.3, 0.1];
    g.bench_function("arm_compute_all_terms", |b| b.iter(|| arm::compute_all_terms(&mdl, &mut d, black_box(&Q0), black_box(&v))));
    let mut s = sim(cfg(1e-4, Integrator::Rk4, ContactModel::Bilateral));
    let mut m = sim::Measurement::new(4);
    g.bench_function("measure", |b| b.iter(|| s.measure(black_box(&mut m))));
    g.finish();
}

fn max_err(traj: &[[f64; 4]], reference: &[[f64; 4]]) -> f64 {
    traj.iter().zip(reference).flat_map(|(a, b)| (0..4).map(move |i| (a[i] - b[i]).abs())).fold(0.0, f64::max)
}

/// q sampled every 10 ms over `t_end`.
fn trajectory(c: SimConfig, t_end: f64) -> Option<Vec<[f64; 4]>> {
    let mut s = sim(c);
    let mut out = Vec::new();
    let n = (t_end / 0.01).round() as usize;
    for _ in 0..n {
        s.advance(&TAU, 0.01).ok()?;
        let q = s.q();
        if !q.iter().all(|x| x.is_finite() && x.abs() < 1e3) {
            return None;
        }
        out.push([q[0], q[1], q[2], q[3]]);
    }
    Some(out)
}

fn sim_seconds_per_wall_second(c: SimConfig, t_end: f64) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let mut s = sim(c.clone());
        let t0 = Instant::now();
        s.advance(&TAU, t_end).unwrap();
        best = best.min(t0.elapsed().as_secs_f64());
        black_box(s.q());
    }
    t_end / best
}

/// Accuracy vs cost: the largest step that keeps the 2 s trajectory (sampled every 10 ms)
/// within 1e-6 rad of a much finer reference (RK45, rtol 1e-13), and simulated seconds
/// per wall second there. Printed (not a criterion measurement).
fn accuracy_vs_cost(_c: &mut Criterion) {
    let t_end = 2.0;
    let reference = trajectory(cfg(1e-3, Integrator::Rk45 { rtol: 1e-13, atol: 1e-15 }, ContactModel::Bilateral), t_end).unwrap();
    let check = trajectory(cfg(1e-5, Integrator::Rk4, ContactModel::Bilateral), t_end).unwrap();
    println!("\naccuracy vs cost (2 s, MuJoCo reference scenario, bilateral):");
    println!("  reference RK45 rtol 1e-13 vs RK4 dt 1e-5: {:.1e} rad", max_err(&check, &reference));
    // RK4: dt that divides 10 ms
    let mut best_rk4 = None;
    for &dt in &[1e-2, 5e-3, 2.5e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 2e-4, 1e-4] {
        let e = match trajectory(cfg(dt, Integrator::Rk4, ContactModel::Bilateral), t_end) {
            Some(t) => max_err(&t, &reference),
            None => f64::INFINITY, // diverged (explicit RK4 beyond its stability limit)
        };
        println!("  RK4  dt {dt:8.1e} s: max |q − q_ref| = {e:.2e} rad");
        if e <= 1e-6 && best_rk4.is_none() {
            best_rk4 = Some(dt);
        }
    }
    if let Some(dt) = best_rk4 {
        let r = sim_seconds_per_wall_second(cfg(dt, Integrator::Rk4, ContactModel::Bilateral), 10.0);
        println!("  RK4  largest dt within 1e-6 rad: {dt:.1e} s -> {r:.0} simulated s per wall s");
    }
    // RK45 at a 1 ms and a 10 ms output period (the torque is held over it): the
    // loosest tolerance within 1e-6 rad
    for dt in [1e-3, 1e-2] {
        let mut best = None;
        for &tol in &[1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8] {
            let c = cfg(dt, Integrator::Rk45 { rtol: tol, atol: tol }, ContactModel::Bilateral);
            let e = trajectory(c, t_end).map_or(f64::INFINITY, |t| max_err(&t, &reference));
            println!("  RK45 dt {dt:.0e}, rtol=atol {tol:.0e}: max |q − q_ref| = {e:.2e} rad");
            if e <= 1e-6 {
                best = Some(tol);
                break;
            }
        }
        if let Some(tol) = best {
            let r = sim_seconds_per_wall_second(cfg(dt, Integrator::Rk45 { rtol: tol, atol: tol }, ContactModel::Bilateral), 10.0);
            println!("  RK45 dt {dt:.0e}, loosest rtol=atol within 1e-6 rad: {tol:.0e} -> {r:.0} simulated s per wall s");
        }
    }
    // RK4 at 0.1 ms for the record
    let r = sim_seconds_per_wall_second(cfg(1e-4, Integrator::Rk4, ContactModel::Bilateral), 10.0);
    println!("  RK4  dt 1e-4 (10 s run): {r:.1} simulated s per wall s = {:.0} steps/s", r / 1e-4);
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(3));
    targets = bench_step, accuracy_vs_cost
}
criterion_main!(benches);
