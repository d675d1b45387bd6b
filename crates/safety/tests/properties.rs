//! Property tests: arbitrary floats (NaN, ±Inf, huge, subnormal) into every input of
//! the supervisor — q, q', λ, the law's torque, arrival and now times, re-arm requests —
//! and every command is finite, within |τ| ≤ τ_max, and (after the first) within the
//! torque-rate step of the previous one. Also the validators never panic.
mod common;

use common::*;
use proptest::prelude::*;
use safety::*;

fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -3.0f64..3.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MAX),
        1 => Just(-1e300),
        1 => Just(5e-324),
        2 => proptest::num::f64::ANY,
    ]
}

#[derive(Debug, Clone)]
struct Period {
    q: [f64; 4],
    v: [f64; 4],
    lambda: f64,
    law: Option<[f64; 4]>,
    joints: bool,
    wrench: bool,
    dt_ns: i64,
    rearm: bool,
    len: usize,
}

fn period() -> impl Strategy<Value = Period> {
    (
        proptest::array::uniform4(wild()),
        proptest::array::uniform4(wild()),
        wild(),
        proptest::option::of(proptest::array::uniform4(wild())),
        any::<bool>(),
        any::<bool>(),
        prop_oneof![8 => Just(1_000_000i64), 1 => any::<i64>(), 1 => 0i64..20_000_000],
        proptest::bool::weighted(0.1),
        prop_oneof![9 => Just(4usize), 1 => 0usize..9],
    )
        .prop_map(|(q, v, lambda, law, joints, wrench, dt_ns, rearm, len)| Period { q, v, lambda, law, joints, wrench, dt_ns, rearm, len })
}

fn reaction() -> impl Strategy<Value = Reaction> {
    prop_oneof![Just(Reaction::Hold), Just(Reaction::FreezeLastTorque), Just(Reaction::ZeroTorque)]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn commands_are_finite_and_within_limits(periods in proptest::collection::vec(period(), 1..80), r in reaction(), start in any::<i64>()) {
        let mut c = cfg();
        c.watchdog.reaction = r;
        c.contact.loss_time_s = 0.002;
        c.contact.regain_time_s = 0.001;
        let m = model();
        let mut sup = Supervisor::new(&c, &m).unwrap();
        let mut data = arm::Data::new(&m);
        let tmax: Vec<f64> = sup.tau_max().to_vec();
        let step: Vec<f64> = sup.rate_step().to_vec();
        let mut now = start;
        let mut prev: Option<[f64; 4]> = None;
        for p in &periods {
            now = now.wrapping_add(p.dt_ns);
            if p.rearm { sup.request_rearm(); }
            let (q, v) = (&p.q[..p.len.min(4)], &p.v[..p.len.min(4)]);
            let input = Input {
                now_ns: now,
                joints: if p.joints { Some(Joints { q, v, arrival_ns: now }) } else { None },
                wrench: if p.wrench { Some(Wrench { lambda: p.lambda, arrival_ns: now }) } else { None },
            };
            let law = p.law;
            let cmd = *sup.step(&m, &mut data, &input, |_, out| match law { Some(t) => { out.copy_from_slice(&t); true } None => false });
            prop_assert_eq!(cmd.n, 4);
            if cmd.publish {
                for i in 0..4 {
                    let t = cmd.tau[i];
                    prop_assert!(t.is_finite(), "non-finite torque {:?}", cmd);
                    prop_assert!(t.abs() <= tmax[i], "joint {} torque {} > {}", i, t, tmax[i]);
                    if let Some(pv) = prev {
                        prop_assert!((t - pv[i]).abs() <= step[i] * (1.0 + 1e-12), "rate: {} -> {}", pv[i], t);
                    }
                }
                prev = Some([cmd.tau[0], cmd.tau[1], cmd.tau[2], cmd.tau[3]]);
            }
            for x in &cmd.tau[4..] { prop_assert_eq!(*x, 0.0); }
        }
        let s = *sup.shutdown(&m, &mut data);
        for i in 0..4 {
            prop_assert!(s.tau[i].is_finite() && s.tau[i].abs() <= tmax[i]);
        }
    }

    #[test]
    fn validators_never_panic(a in wild(), b in wild(), cur in wild(), ramp in wild(), now in wild(), st in proptest::collection::vec(wild(), 0..40)) {
        let l = cfg().setpoints;
        if l.check_force(cur, a, ramp).is_ok() {
            prop_assert!(a.is_finite() && a >= l.force_min && a <= l.force_max);
            prop_assert!(ramp.is_finite());
        }
        if l.check_position([cur, cur], [a, b], ramp).is_ok() {
            prop_assert!(a.is_finite() && b.is_finite());
            prop_assert!(a >= l.workspace[0] && a <= l.workspace[1] && b >= l.workspace[2] && b <= l.workspace[3]);
        }
        let mut g = StampGuard::new(cfg().stamps);
        for s in st {
            if g.check(s, Some(now)).is_ok() {
                prop_assert!(s.is_finite());
                prop_assert_eq!(g.last(), s);
            }
        }
    }
}
