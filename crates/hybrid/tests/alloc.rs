//! The control step allocates nothing — also on its rejection paths (counting allocator).
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(p, l, n) }
    }
}
#[global_allocator]
static A: Counting = Counting;

use arm::{Model, Plane};
use hybrid::{Controller, ControllerConfig, Law, Measurement, Mode, Setpoint, StepError};

fn cfg(mode: Mode, law: Law) -> ControllerConfig {
    ControllerConfig::paper_arm4(mode, law)
}

#[test]
fn step_allocates_nothing() {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf");
    let model = Model::from_urdf_file(p, "tool0").unwrap();
    let plane = Plane::new(nalgebra::Vector3::z(), 0.05).unwrap();
    let q = [0.0, -0.525, 1.653, -0.128];
    let v = [0.01, -0.02, 0.03, -0.01];
    let laws = [Law::SecondOrder, Law::SecondOrderObserver, Law::FirstOrder { boundary_layer: 0.0 }, Law::SuperTwisting];
    for mode in [Mode::UncertainJ, Mode::KnownJ] {
        for law in laws {
            let mut ctl = Controller::new(cfg(mode, law), Some(model.clone()), plane).unwrap();
            let sp = Setpoint::joint(10.0, &[0.05, 1.7, -0.15], 0.3);
            let sp2 = Setpoint { lambda_d: 5.0, target: hybrid::Target::Tool { x: 0.53, y: 0.03, pitch: 1.0 }, ramp_time: 0.3 };
            let bad_sp = Setpoint::joint(f64::NAN, &[0.0; 3], 0.3);
            let mut tau = [0.0; 4];
            let mut short = [0.0; 3];
            let nan_q = [f64::NAN, 0.0, 0.0, 0.0];
            let m0 = Measurement { t: 0.0, q: &q, v: &v, lambda: 0.0, effort: None };
            // rejection before start
            let before = ALLOCS.load(Ordering::SeqCst);
            assert_eq!(ctl.step(&m0, &sp, &mut tau), Err(StepError::NotStarted));
            ctl.start(&m0).unwrap();
            for k in 1..200 {
                let t = k as f64 * 1e-3;
                let m = Measurement { t, q: &q, v: &v, lambda: 9.0, effort: None };
                let s = if k < 100 { &sp } else { &sp2 }; // setpoint change: IK in place
                ctl.step(&m, s, &mut tau).unwrap();
                // rejection paths: tau_out untouched
                let keep = tau;
                assert!(ctl.step(&Measurement { q: &nan_q, ..m }, s, &mut tau).is_err());
                assert!(ctl.step(&Measurement { q: &q[..3], ..m }, s, &mut tau).is_err());
                assert!(ctl.step(&Measurement { lambda: f64::INFINITY, ..m }, s, &mut tau).is_err());
                assert!(ctl.step(&m, s, &mut short).is_err());
                assert!(ctl.step(&m, &bad_sp, &mut tau).is_err());
                assert_eq!(tau, keep);
                let _ = ctl.diagnostics();
            }
            let after = ALLOCS.load(Ordering::SeqCst);
            assert_eq!(after - before, 0, "{mode:?} {law:?}: {} allocations in step/start", after - before);
            assert!(ctl.diagnostics().rejected >= 5 * 199);
            assert!(tau.iter().all(|x| x.is_finite()));
        }
    }
}
