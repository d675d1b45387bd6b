//! Cost of one supervisor period: nominal (law torque passes through the clamps) and
//! Hold (gravity of the nominal model + PD). Compare as ratios within one run.
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use safety::*;

fn model() -> arm::Model {
    arm::Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf"), "tool0").unwrap()
}

fn bench(c: &mut Criterion) {
    let m = model();
    let q = [0.1, 0.3, 0.5, 0.4];
    let v = [0.01, -0.02, 0.0, 0.03];
    let law = [1.0, 2.0, 0.5, 0.1];
    for (name, auto_arm) in [("step_nominal_law", true), ("step_hold_gravity_pd", false)] {
        let defaults = params::Values::defaults(control::TABLE).unwrap();
        let mut cfg = control::Config::from_values(&defaults, &m).unwrap().safety;
        cfg.auto_arm = auto_arm;
        let mut sup = Supervisor::new(&cfg, &m).unwrap();
        let mut data = arm::Data::new(&m);
        let mut now = 0i64;
        c.bench_function(name, |b| {
            b.iter(|| {
                now += 1_000_000;
                let input = Input {
                    now_ns: now,
                    joints: Some(Joints { q: &q, v: &v, arrival_ns: now }),
                    wrench: Some(Wrench { lambda: 10.0, arrival_ns: now }),
                };
                let cmd = sup.step(&m, &mut data, black_box(&input), |_, out| {
                    out.copy_from_slice(&law);
                    true
                });
                black_box(cmd.tau[0])
            })
        });
    }
    let mut g = arm::Data::new(&m);
    c.bench_function("reference_compute_gravity", |b| b.iter(|| black_box(arm::compute_gravity(&m, &mut g, black_box(&q))[0])));
}

criterion_group!(benches, bench);
criterion_main!(benches);
