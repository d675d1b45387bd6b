//! One step of each law, 3 channels. `cargo bench -p smc --bench smc`
use criterion::{criterion_group, criterion_main, Criterion};
use smc::{
    FirstOrderParams, LawConfig, MultiLaw, ObserverParams, SuboptimalParams, SuperTwistingParams,
};
use std::hint::black_box;

fn bench_law(c: &mut Criterion, name: &str, cfg: LawConfig) {
    let mut law = MultiLaw::new(&[cfg; 3]).unwrap();
    let mut out = [0.0; 3];
    // precomputed inputs (a converging, oscillating signal) so that only the step is timed
    let table: Vec<[f64; 3]> = (0..4096)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let e = (-t).exp();
            [e * (7.0 * t).sin() * 1e-2, e * (9.1 * t).cos() * 1e-2, e * (4.9 * t).sin() * 1e-3]
        })
        .collect();
    let mut k = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = (k + 1) & 4095;
            let r = law.step(black_box(&table[k]), black_box(1e-3), &mut out);
            black_box((out, r))
        })
    });
}

fn benches(c: &mut Criterion) {
    let alg = SuboptimalParams::new(20.0, 2.0, 0.5);
    let mut one = smc::Suboptimal::new(alg).unwrap();
    let mut k = 0usize;
    c.bench_function("step1/suboptimal-direct", |b| {
        b.iter(|| {
            k = (k + 1) & 1023;
            black_box(one.step(black_box((k as f64 * 0.37).fract() - 0.5)))
        })
    });
    bench_law(c, "step3/second-order", LawConfig::SecondOrder(alg));
    bench_law(
        c,
        "step3/observer",
        LawConfig::Observer(ObserverParams { alg, p: 5.0, gamma: 2.0, cz: 10.0 }),
    );
    bench_law(c, "step3/first-order", LawConfig::FirstOrder(FirstOrderParams { k: 5.0, phi: 0.0 }));
    bench_law(
        c,
        "step3/first-order-boundary",
        LawConfig::FirstOrder(FirstOrderParams { k: 5.0, phi: 1e-3 }),
    );
    bench_law(c, "step3/super-twisting", LawConfig::SuperTwisting(SuperTwistingParams::new(3.0, 10.0)));
}

criterion_group!(smc_benches, benches);
criterion_main!(smc_benches);
