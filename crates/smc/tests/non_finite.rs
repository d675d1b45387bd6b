//! Non-finite inputs never produce non-finite outputs nor corrupt the integrators, for
//! every law, whatever the sequence of samples and periods (property test).

use proptest::prelude::*;
use smc::{
    FirstOrderParams, LawConfig, MultiLaw, ObserverParams, SuboptimalParams, SuperTwistingParams,
};

fn sample() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -1e3..1e3_f64,
        2 => -1e-9..1e-9_f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => prop::num::f64::ANY,
    ]
}

fn period() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => Just(1e-3),
        1 => Just(f64::NAN),
        1 => Just(0.0),
        1 => Just(-1e-3),
        1 => Just(f64::INFINITY),
        1 => 1e-6..10.0_f64,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    #[test]
    fn outputs_and_states_stay_finite(
        xs in prop::collection::vec((sample(), sample(), period()), 1..300)
    ) {
        let alg = SuboptimalParams::new(20.0, 2.0, 0.6).with_guard(1e-6);
        let cfgs = [
            LawConfig::SecondOrder(alg),
            LawConfig::Observer(ObserverParams { alg, p: 5.0, gamma: 2.0, cz: 10.0 }),
            LawConfig::FirstOrder(FirstOrderParams { k: 5.0, phi: 0.0 }),
            LawConfig::FirstOrder(FirstOrderParams { k: 5.0, phi: 1e-3 }),
            LawConfig::SuperTwisting(SuperTwistingParams::new(3.0, 10.0)),
        ];
        let mut a = MultiLaw::new(&cfgs).unwrap();
        let mut b = MultiLaw::new(&cfgs).unwrap();
        let mut out = [0.0; 5];
        for (x, y, dt) in xs {
            let s = [x, y, x, y, x];
            let r = a.step(&s, dt, &mut out);
            for (i, o) in out.iter().enumerate() {
                prop_assert!(o.is_finite(), "channel {i} output {o} for s={} dt={dt}", s[i]);
                if !s[i].is_finite() {
                    prop_assert!(r.non_finite_mask & (1 << i) != 0);
                }
            }
            b.step(&[y, x, y, x, y], dt, &mut out);
            prop_assert!(out.iter().all(|o| o.is_finite()));
            for ml in [&a, &b] {
                for c in ml.channels() {
                    match c {
                        smc::Channel::Observer(o) => prop_assert!(o.z().is_finite() && o.zd().is_finite()),
                        smc::Channel::SuperTwisting(st) => prop_assert!(st.integral().is_finite()),
                        smc::Channel::SecondOrder(s) => prop_assert!(s.z1m().is_finite()),
                        smc::Channel::FirstOrder(_) => {}
                    }
                }
            }
        }
    }
}
