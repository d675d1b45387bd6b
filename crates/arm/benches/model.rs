//! Model evaluation on the reference arm (shared/reference/dyn/arm4.urdf, falling back to
//! config/arm4dof.urdf — same kinematics and inertia): `compute_all_terms` (tool pose,
//! Jacobian, drift, M, bias, g — the per-step call), `rnea`, `crba`, the plane terms and
//! the reduced quantities. With `--features bench-dynibo` also dynibo 0.5.3's equivalents
//! on the same URDF, in the same run.
//!
//! The 7-DOF Panda with its hand (config/robots/panda/panda.urdf, fingers locked and lumped):
//! `compute_all_terms`, `rnea`, `crba`, and the per-step model work of the controller with a
//! plane, a sphere (m = 1) and a groove (m = 2): surface terms + reduced quantities, and
//! the Coriolis matrix + Cλ. Compare with Pinocchio's `computeAllTerms` on the same URDF
//! in the same run (docs/BENCHMARKS.md).
//!
//! cargo bench -p arm --bench model [--features bench-dynibo] [-- panda]
use std::hint::black_box;

use arm::*;
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;

fn urdf_path() -> String {
    let r = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/reference/dyn/arm4.urdf");
    if std::path::Path::new(r).exists() {
        r.to_string()
    } else {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf").to_string()
    }
}

const Q: [f64; 4] = [0.3, -0.5, 0.9, 0.4];
const V: [f64; 4] = [0.4, -0.3, 0.8, 1.0];
const A: [f64; 4] = [1.0, -2.0, 0.5, 0.1];

fn bench_arm(c: &mut Criterion) {
    let path = urdf_path();
    let model = Model::from_urdf_file(&path, "tool0").unwrap();
    let mut d = Data::new(&model);
    let mut g = c.benchmark_group("arm");
    g.bench_function("compute_all_terms", |b| {
        b.iter(|| {
            compute_all_terms(&model, &mut d, black_box(&Q), black_box(&V));
            black_box(d.bias[0] + d.tool_drift[0] + d.mass_matrix[(3, 3)]);
        })
    });
    g.bench_function("rnea", |b| b.iter(|| black_box(rnea(&model, &mut d, black_box(&Q), black_box(&V), black_box(&A))[0])));
    g.bench_function("crba", |b| b.iter(|| black_box(crba(&model, &mut d, black_box(&Q))[(0, 0)])));
    g.bench_function("nonlinear_effects", |b| {
        b.iter(|| black_box(nonlinear_effects(&model, &mut d, black_box(&Q), black_box(&V))[0]))
    });
    g.bench_function("compute_tool_jacobian", |b| {
        b.iter(|| {
            compute_tool_jacobian(&model, &mut d, black_box(&Q));
            black_box(d.tool_jacobian[(0, 0)]);
        })
    });
    let plane = Plane::new(Vector3::z(), 0.05).unwrap();
    let part = Partition::new(&model, "shoulder").unwrap();
    let mut t = PlaneTerms::new(&model);
    let mut r = Reduced::new(&model, 1);
    g.bench_function("all_terms+plane+reduced", |b| {
        b.iter(|| {
            compute_all_terms(&model, &mut d, black_box(&Q), black_box(&V));
            plane.terms(&d, &mut t);
            compute_reduced(&model, &d, &t, &part, &V, &mut r);
            black_box(r.c_lambda_qd1[0] + r.z[(0, 0)]);
        })
    });
    g.bench_function("coriolis_matrix+c_lambda", |b| {
        b.iter(|| {
            compute_coriolis_matrix(&model, &mut d, black_box(&Q), black_box(&V));
            compute_c_lambda(&d, &plane, &part, &mut r);
            black_box(r.c_lambda[(0, 0)]);
        })
    });
    g.finish();
}

fn bench_panda(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/robots/panda/panda.urdf");
    let model = Model::from_urdf_file_with(path, &ModelOptions::new("panda_hand_tcp").lock("panda_finger_joint1", 0.02)).unwrap();
    assert_eq!(model.nv(), 7);
    // Eight states cycled (like the Pinocchio anchor's 64), inside the joint limits.
    let states: Vec<([f64; 7], [f64; 7], [f64; 7])> = (0..8)
        .map(|k| {
            let mut q = [0.0; 7];
            let mut v = [0.0; 7];
            let mut a = [0.0; 7];
            for i in 0..7 {
                let l = model.joint_limits()[i];
                let t = 0.5 + 0.4 * ((k * 7 + i) as f64 * 1.37).sin();
                q[i] = l.lower + t * (l.upper - l.lower);
                v[i] = 2.0 * ((k * 3 + i) as f64 * 0.91).cos();
                a[i] = 5.0 * ((k * 5 + i) as f64 * 0.53).sin();
            }
            (q, v, a)
        })
        .collect();
    let mut d = Data::new(&model);
    let mut g = c.benchmark_group("panda");
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) & 7;
        &states[k]
    };
    g.bench_function("compute_all_terms", |b| {
        b.iter(|| {
            let (q, v, _) = next();
            compute_all_terms(&model, &mut d, black_box(q), black_box(v));
            black_box(d.bias[0] + d.tool_drift[0] + d.mass_matrix[(6, 6)]);
        })
    });
    g.bench_function("rnea", |b| {
        b.iter(|| {
            let (q, v, a) = next();
            black_box(rnea(&model, &mut d, black_box(q), black_box(v), black_box(a))[0])
        })
    });
    g.bench_function("crba", |b| {
        b.iter(|| {
            let (q, _, _) = next();
            black_box(crba(&model, &mut d, black_box(q))[(0, 1)])
        })
    });
    let cases = [
        ("plane", Constraint::parse("plane:0,0,1,0.1").unwrap(), vec!["panda_joint2"]),
        ("sphere", Constraint::parse("sphere:0.5,0,0,0.3").unwrap(), vec!["panda_joint2"]),
        ("groove", Constraint::parse("sphere:0.5,0,0,0.3;plane:0,0,1,0.1").unwrap(), vec!["panda_joint2", "panda_joint4"]),
    ];
    for (name, con, q2) in &cases {
        let part = Partition::with_joints(&model, q2).unwrap();
        let mut t = ConstraintTerms::new(&model, con);
        let mut r = Reduced::new(&model, con.m());
        g.bench_function(format!("all_terms+{name}+reduced"), |b| {
            b.iter(|| {
                let (q, v, _) = next();
                compute_all_terms(&model, &mut d, black_box(q), black_box(v));
                con.terms(&d, &mut t);
                compute_reduced_terms(&model, &d, &t, &part, v, &mut r);
                black_box(r.c_lambda_qd1[0] + r.z[(0, 0)]);
            })
        });
        if *name == "groove" {
            g.bench_function(format!("coriolis_matrix+c_lambda ({name})"), |b| {
                b.iter(|| {
                    let (q, v, _) = next();
                    compute_coriolis_matrix(&model, &mut d, black_box(q), black_box(v));
                    compute_c_lambda_terms(&d, &t, &part, &mut r);
                    black_box(r.c_lambda[(0, 0)]);
                })
            });
        }
    }
    g.finish();
}

#[cfg(feature = "bench-dynibo")]
fn bench_dynibo(c: &mut Criterion) {
    let path = urdf_path();
    let mut robot = dynibo::Robot::from_urdf(&path).unwrap();
    let tool = robot.link_id("tool0").unwrap();
    let n = robot.generalized_count();
    assert_eq!(n, 4);
    // Same numbers as ours (dynibo hard-codes g = 9.80665 m/s²).
    let model = Model::from_urdf_file(&path, "tool0").unwrap().with_gravity(Vector3::new(0.0, 0.0, -9.80665));
    let mut d = Data::new(&model);
    compute_all_terms(&model, &mut d, &Q, &V);
    let mut m = vec![0.0; n * n];
    let mut tau = vec![0.0; n];
    let mut grav = vec![0.0; n];
    let mut jac = vec![0.0; 6 * n];
    let mut jdot = vec![0.0; 6 * n];
    let zero = [0.0; 4];
    robot.mass_matrix(&Q, &mut m).unwrap();
    robot.inverse_dynamics(&Q, &V, &zero, &[], &mut tau).unwrap();
    robot.jacobian(&Q, tool, &mut jac).unwrap();
    for i in 0..n {
        for j in 0..n {
            assert!((m[i + n * j] - d.mass_matrix[(i, j)]).abs() < 1e-12, "dynibo M differs");
        }
        assert!((tau[i] - d.bias[i]).abs() < 1e-12, "dynibo nle differs: {} vs {}", tau[i], d.bias[i]);
        // dynibo columns: angular then linear.
        for k in 0..3 {
            assert!((jac[6 * i + 3 + k] - d.tool_jacobian[(k, i)]).abs() < 1e-12, "dynibo J differs");
        }
    }
    let mut g = c.benchmark_group("dynibo");
    g.bench_function("all_terms (M + nle + g + J + Jdot·v)", |b| {
        b.iter(|| {
            robot.mass_matrix(black_box(&Q), &mut m).unwrap();
            robot.inverse_dynamics(black_box(&Q), black_box(&V), &zero, &[], &mut tau).unwrap();
            robot.gravity(black_box(&Q), &[], &mut grav).unwrap();
            robot.jacobian(black_box(&Q), tool, &mut jac).unwrap();
            robot.jacobian_derivative(black_box(&Q), black_box(&V), tool, &mut jdot).unwrap();
            let mut drift = [0.0; 6];
            for j in 0..n {
                for k in 0..6 {
                    drift[k] += jdot[6 * j + k] * V[j];
                }
            }
            black_box((m[0], tau[0], grav[1], jac[3], drift));
        })
    });
    g.bench_function("rnea", |b| {
        b.iter(|| {
            robot.inverse_dynamics(black_box(&Q), black_box(&V), black_box(&A), &[], &mut tau).unwrap();
            black_box(tau[0]);
        })
    });
    g.bench_function("crba", |b| {
        b.iter(|| {
            robot.mass_matrix(black_box(&Q), &mut m).unwrap();
            black_box(m[0]);
        })
    });
    g.bench_function("jacobian", |b| {
        b.iter(|| {
            robot.jacobian(black_box(&Q), tool, &mut jac).unwrap();
            black_box(jac[0]);
        })
    });
    g.finish();
}

#[cfg(not(feature = "bench-dynibo"))]
fn bench_dynibo(_: &mut Criterion) {}

criterion_group!(benches, bench_arm, bench_panda, bench_dynibo);
criterion_main!(benches);
