//! One controller step, uncertain-J (no model) and known-J (FK + Jacobian + H⁺), on the
//! paper's 4-DOF arm. `cargo bench -p hybrid --bench step`.
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

#[path = "../tests/common/mod.rs"]
mod common;
use arm::{Data, Plane};
use hybrid::{Controller, ControllerConfig, Law, Measurement, Mode, Setpoint};

/// The deployed configuration (the parameter table's defaults).
pub fn cfg(mode: Mode) -> ControllerConfig {
    common::deployed(mode, Law::SecondOrder)
}

fn bench(c: &mut Criterion) {
    let plane = Plane::new(nalgebra::Vector3::z(), 0.05).unwrap();
    let q = [0.0, -0.525, 1.653, -0.128];
    let v = [0.01, -0.02, 0.03, -0.01];
    let sp = Setpoint::joint(10.0, &[0.05, 1.7, -0.15], 0.3);
    for (name, mode) in [("step_uncertain_j", Mode::UncertainJ), ("step_known_j", Mode::KnownJ)] {
        let model = common::model();
        let mut data = Data::new(&model);
        let mut ctl = Controller::new(cfg(mode), Some(&model), plane).unwrap();
        ctl.kinematics(&model, &mut data, &q);
        ctl.start(Some((&model, &mut data)), &Measurement { t: 0.0, q: &q, v: &v, lambda: 0.0, effort: None }).unwrap();
        let mut tau = [0.0; 4];
        let mut t = 0.0;
        c.bench_function(name, |b| {
            b.iter(|| {
                t += 1e-3;
                let m = Measurement { t, q: black_box(&q), v: black_box(&v), lambda: black_box(9.9), effort: None };
                // known J: FK + Jacobian (read by the step) as before; uncertain J: the step alone
                if mode == Mode::KnownJ {
                    ctl.kinematics(&model, &mut data, black_box(&q));
                }
                ctl.step(Some((&model, &mut data)), &m, black_box(&sp), &mut tau).unwrap();
                black_box(tau[0])
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
