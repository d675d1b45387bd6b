//! Property test (issue 5): the controller step fed arbitrary floats — NaN, ±Inf, huge,
//! subnormal, in any field of the measurement and the setpoint — never panics and never
//! writes a non-finite or out-of-limit torque. A rejected step leaves `tau_out` as it was.
mod common;
use arm::{Data, Model, Plane};
use hybrid::{Controller, ControllerConfig, Law, Measurement, Mode, Setpoint};
use proptest::prelude::*;

const TAU_MAX: [f64; 4] = [80.0, 120.0, 60.0, 15.0];

fn cfg(mode: Mode, law: Law) -> ControllerConfig {
    common::deployed(mode, law)
}

/// Any f64, weighted toward the values that break numerics.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -2.0..2.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => Just(f64::MIN_POSITIVE / 2.0),
        1 => any::<f64>(),
    ]
}

fn model_and_plane() -> (Model, Plane) {
    (common::model(), common::plane())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, .. ProptestConfig::default() })]
    #[test]
    fn arbitrary_floats_never_give_bad_torque(
        known_j in any::<bool>(),
        law_ix in 0usize..4,
        steps in proptest::collection::vec(
            (proptest::collection::vec(wild(), 4), proptest::collection::vec(wild(), 4), wild(), wild(),
             proptest::collection::vec(wild(), 3), wild(), 0usize..4),
            1..40),
    ) {
        let (model, plane) = model_and_plane();
        let mode = if known_j { Mode::KnownJ } else { Mode::UncertainJ };
        let law = [Law::SecondOrder, Law::SecondOrderObserver, Law::FirstOrder, Law::SuperTwisting][law_ix];
        let mut ctl = Controller::new(cfg(mode, law), Some(&model), plane).unwrap();
        let mut data = Data::new(&model);
        let q0 = [0.0, -0.525, 1.653, -0.128];
        ctl.kinematics(&model, &mut data, &q0);
        ctl.start(Some((&model, &mut data)), &Measurement { t: 0.0, q: &q0, v: &[0.0; 4], lambda: 0.0, effort: None }).unwrap();
        let mut tau = [0.0f64; 4];
        let mut t = 0.0;
        for (k, (q, v, lambda, dt_or_t, q1d, lambda_d, target)) in steps.iter().enumerate() {
            // time: mostly advancing by one period, sometimes an arbitrary float
            t = if k % 5 == 4 { *dt_or_t } else { t + 1e-3 };
            let sp = match target {
                0 => Setpoint::joint(*lambda_d, q1d, 0.3),
                1 => Setpoint { lambda_d: *lambda_d, target: hybrid::Target::Tool { x: q1d[0], y: q1d[1], pitch: q1d[2] }, ramp_time: 0.3 },
                2 => Setpoint { lambda_d: *lambda_d, target: hybrid::Target::Tool { x: 0.53, y: 0.03, pitch: 1.0 }, ramp_time: *dt_or_t },
                _ => Setpoint::joint(10.0, &[0.05, 1.7, -0.15], 0.3),
            };
            let m = Measurement { t, q, v, lambda: *lambda, effort: None };
            let before = tau;
            ctl.kinematics(&model, &mut data, q);
            match ctl.step(Some((&model, &mut data)), &m, &sp, &mut tau) {
                Ok(()) => {
                    for (i, x) in tau.iter().enumerate() {
                        prop_assert!(x.is_finite(), "step {k}: tau[{i}] = {x}");
                        prop_assert!(x.abs() <= TAU_MAX[i] + 1e-9, "step {k}: tau[{i}] = {x} over {}", TAU_MAX[i]);
                    }
                }
                Err(_) => prop_assert_eq!(before, tau, "a rejected step must leave tau_out untouched"),
            }
            let d = ctl.diagnostics();
            prop_assert!(d.tau.iter().all(|x| x.is_finite()), "diagnostic torque non-finite at step {}", k);
        }
    }
}
