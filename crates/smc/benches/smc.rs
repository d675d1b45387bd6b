//! One step of each law, 3 channels. `cargo bench -p smc --bench smc`
use criterion::{criterion_group, criterion_main, Criterion};
use smc::{
    FirstOrderParams, LawConfig, MultiLaw, ObserverParams, SuboptimalParams, SuperTwistingParams,
};
use std::hint::black_box;

fn bench_law(c: &mut Criterion, name: &str, cfg: LawConfig) {
    let mut law = MultiLaw::new(&[cfg; 3]).unwrap();
    let mut out = [0.0; 3];
    let mut k = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let t = k as f64 * 1e-3;
            let s = [t.sin() * 1e-2, (1.3 * t).cos() * 1e-2, (0.7 * t).sin() * 1e-3];
            let r = law.step(black_box(&s), black_box(1e-3), &mut out);
            black_box((out, r))
        })
    });
}

fn benches(c: &mut Criterion) {
    let alg = SuboptimalParams::new(20.0, 2.0, 0.5);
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
