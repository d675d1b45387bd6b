//! Oracle for the Hold reaction: closed loop with the constrained-arm simulator (crate
//! `sim`) in free space, the plant 20 % heavier than the nominal model the hold uses.
//! The default gains (Kp = 2·effort, Kd = Kp/10) must stop an arm that was moving and
//! keep it within the steady-state error Δg/Kp predicted from the mass error.
mod common;
use common::*;
use safety::*;

fn run(mass_scale: f64, v0: [f64; 4]) -> (Vec<f64>, Vec<f64>, f64, Vec<f64>) {
    let m = model();
    let plane = arm::Plane::new(nalgebra_z(), -10.0).unwrap(); // far below: free flight
    let mut sc = sim::SimConfig { dt: 1e-4, ..Default::default() };
    sc.contact = sim::ContactModel::Unilateral { landing_tolerance_m: 1.0e-6 };
    sc.plant.mass_scale = mass_scale;
    let mut s = sim::Simulator::new(&m, plane, sc).unwrap();
    s.reset(&Q0, &v0).unwrap();
    let mut c = cfg();
    c.auto_arm = false; // Armed = Hold at the first sample
    c.watchdog.check_wrench = false;
    c.contact.enabled = false;
    let mut sup = Supervisor::new(&c, &m).unwrap();
    let mut data = arm::Data::new(&m);
    let mut meas = sim::Measurement::new(4);
    let mut now = 0i64;
    let mut max_tau: f64 = 0.0;
    for _ in 0..3000 {
        now += MS;
        s.measure(&mut meas);
        let input = Input { now_ns: now, joints: Some(Joints { q: &meas.q, v: &meas.v, arrival_ns: now }), wrench: None };
        let cmd = *sup.step(&m, &mut data, &input, |_, _| false);
        // Armed holds; a velocity-limit trip while braking latches a fault that holds too
        assert!(matches!(sup.state(), State::Armed | State::Faulted(Fault::VelocityLimit { .. })), "{:?}", sup.state());
        assert_eq!(cmd.source, Source::Hold);
        if std::env::var("HOLD_TRACE").is_ok() && now % (20 * MS) == 0 {
            eprintln!("{} q {:?} v {:?} tau {:?}", now / MS, meas.q, meas.v, cmd.tau());
        }
        for (t, l) in cmd.tau().iter().zip(sup.tau_max()) {
            assert!(t.is_finite() && t.abs() <= *l);
            max_tau = max_tau.max(t.abs());
        }
        s.advance(cmd.tau(), 1e-3).unwrap();
    }
    (s.q().to_vec(), s.v().to_vec(), max_tau, sup.q_hold().to_vec())
}

fn nalgebra_z() -> nalgebra::Vector3<f64> {
    nalgebra::Vector3::new(0.0, 0.0, 1.0)
}

#[test]
fn hold_on_nominal_model_holds_the_exact_plant() {
    let (q, v, _, qh) = run(1.0, [0.0; 4]);
    for i in 0..4 {
        assert!((q[i] - qh[i]).abs() < 1e-6, "joint {i}: {} vs {}", q[i], qh[i]);
        assert!(v[i].abs() < 1e-6);
    }
}

#[test]
fn hold_stops_a_moving_heavier_plant_within_the_predicted_offset() {
    let (q, v, _, qh) = run(1.2, [0.3, -0.3, 0.4, -0.5]);
    // steady-state offset ≈ 0.2·g(q)/Kp per joint
    let g = gravity(&qh);
    let sup = Supervisor::new(&cfg(), &model()).unwrap();
    let kp = sup.hold_gains().0.to_vec();
    for i in 0..4 {
        let predicted = 0.2 * g[i].abs() / kp[i];
        // the arm starts moving, so q_hold is the first sample; allow the coupling of joints
        assert!((q[i] - qh[i]).abs() < 3.0 * predicted + 0.02, "joint {i}: |{} − {}| vs predicted {}", q[i], qh[i], predicted);
        assert!(v[i].abs() < 1e-3, "joint {i} still moving: {}", v[i]);
    }
}
