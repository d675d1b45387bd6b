//! The control step allocates nothing — also on its rejection paths (counting allocator).
mod common;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

/// The counter counts (so that "0 allocations" below cannot pass vacuously).
#[test]
fn counting_allocator_counts() {
    let (n, b) = alloc_count::allocations(|| Box::new([0u8; 64]));
    assert!(n >= 1, "the counting allocator saw {n} allocations for a Box");
    drop(b);
}

use arm::Data;
use hybrid::{Controller, ControllerConfig, Law, Measurement, Mode, Setpoint, StepError};


fn cfg(mode: Mode, law: Law) -> ControllerConfig {
    common::deployed(mode, law)
}

#[test]
fn step_allocates_nothing() {
    let model = common::model();
    let plane = common::plane();
    let mut data = Data::new(&model);
    let q = [0.0, -0.525, 1.653, -0.128];
    let v = [0.01, -0.02, 0.03, -0.01];
    let laws = [Law::SecondOrder, Law::SecondOrderObserver, Law::FirstOrder, Law::SuperTwisting];
    for mode in [Mode::UncertainJ, Mode::KnownJ] {
        for law in laws {
            let mut ctl = Controller::new(cfg(mode, law), Some(&model), plane).unwrap();
            let sp = Setpoint::joint(10.0, &[0.05, 1.7, -0.15], 0.3);
            let sp2 = Setpoint { lambda_d: 5.0, target: hybrid::Target::Tool { x: 0.53, y: 0.03, pitch: 1.0 }, ramp_time: 0.3 };
            let bad_sp = Setpoint::joint(f64::NAN, &[0.0; 3], 0.3);
            let mut tau = [0.0; 4];
            let mut short = [0.0; 3];
            let nan_q = [f64::NAN, 0.0, 0.0, 0.0];
            let m0 = Measurement { t: 0.0, q: &q, v: &v, lambda: 0.0, effort: None };
            // rejection before start
            let (allocs, ()) = alloc_count::allocations(|| {
                assert_eq!(ctl.step(None, &m0, &sp, &mut tau), Err(StepError::NotStarted));
                ctl.kinematics(&model, &mut data, &q);
                ctl.start(Some((&model, &mut data)), &m0).unwrap();
                for k in 1..200 {
                    let t = k as f64 * 1e-3;
                    let m = Measurement { t, q: &q, v: &v, lambda: 9.0, effort: None };
                    let s = if k < 100 { &sp } else { &sp2 }; // setpoint change: IK in place
                    ctl.kinematics(&model, &mut data, &q);
                    ctl.step(Some((&model, &mut data)), &m, s, &mut tau).unwrap();
                    // rejection paths: tau_out untouched
                    let keep = tau;
                    assert!(ctl.step(Some((&model, &mut data)), &Measurement { q: &nan_q, ..m }, s, &mut tau).is_err());
                    assert!(ctl.step(Some((&model, &mut data)), &Measurement { q: &q[..3], ..m }, s, &mut tau).is_err());
                    assert!(ctl.step(Some((&model, &mut data)), &Measurement { lambda: f64::INFINITY, ..m }, s, &mut tau).is_err());
                    assert!(ctl.step(Some((&model, &mut data)), &m, s, &mut short).is_err());
                    assert!(ctl.step(Some((&model, &mut data)), &m, &bad_sp, &mut tau).is_err());
                    assert_eq!(tau, keep);
                    let _ = ctl.diagnostics();
                }
            });
            assert_eq!(allocs, 0, "{mode:?} {law:?}: {allocs} allocations in step/start");
            assert!(ctl.diagnostics().rejected >= 5 * 199);
            assert!(tau.iter().all(|x| x.is_finite()));
        }
    }
}
