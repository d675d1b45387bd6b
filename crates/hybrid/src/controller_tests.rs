//! Unit tests of [`crate::Controller`] (its own file: the step is long enough).
use super::*;
use crate::config::{ObserverConfig, SuperTwistingConfig};

/// Test values for the 4-DOF arm of config/arm4dof.urdf (the deployed defaults are the
/// parameter table's, crate `control`; these are chosen for the assertions below).
pub(crate) fn arm4(mode: Mode, law: Law) -> ControllerConfig {
    ControllerConfig {
        joint_names: ["base_yaw", "shoulder", "elbow", "wrist_pitch"].iter().map(|s| s.to_string()).collect(),
        q2_joint: "shoulder".into(),
        mode,
        law,
        period_s: 1e-3,
        c: vec![8.0; 3],
        wm: vec![60.0, 30.0, 5.0],
        alpha: vec![1.5; 3],
        beta: vec![0.5; 3],
        noise_guard: vec![0.0; 3],
        k2: 30.0,
        sign_j2: -1.0,
        tau_max: vec![80.0, 120.0, 60.0, 15.0],
        tau_rate_max: vec![1e4; 4],
        start: Start::GravityHold,
        observer: Some(ObserverConfig { p: vec![1.0, 1.0, 0.0], gamma: vec![5.0, 5.0, 0.5], cz: vec![10.0; 3] }),
        first_order_gain: vec![5.0, 5.0, 0.5],
        first_order_boundary_layer: 0.0,
        super_twisting: Some(SuperTwistingConfig { k1: vec![3.0, 3.0, 0.3], k2: vec![20.0, 20.0, 2.0] }),
        bounds: None,
        contact_threshold_n: 0.5,
        sliding_threshold: 1e-2,
    }
}

fn model() -> Model {
    Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf"), "tool0").unwrap()
}
fn plane() -> Plane {
    Plane::new(nalgebra::Vector3::z(), 0.05).unwrap()
}
const Q: [f64; 4] = [0.1, -0.525, 1.653, -0.128];

fn meas<'a>(t: f64, q: &'a [f64], v: &'a [f64], lambda: f64) -> Measurement<'a> {
    Measurement { t, q, v, lambda, effort: None }
}

/// ALGORITHM.md §5: v2 = +K2·sign(λ − λd) (known J), +K2·sign(J2)·sign(λ − λd)
/// (uncertain J); and the physical effect: too much force → the shoulder torque moves
/// so as to press less (a positive shoulder torque lowers the arm: presses more).
#[test]
fn force_loop_sign_and_bumpless_start() {
    for mode in [Mode::UncertainJ, Mode::KnownJ] {
        let m = model();
        let mut d = Data::new(&m);
        let g = compute_gravity(&m, &mut d, &Q).clone();
        let mut c = Controller::new(arm4(mode, Law::SecondOrder), Some(&m), plane()).unwrap();
        let v = [0.0; 4];
        c.kinematics(&m, &mut d, &Q);
        c.start(Some((&m, &mut d)), &meas(0.0, &Q, &v, 0.0)).unwrap();
        // bumpless: start torque = g(q0)
        for i in 0..4 {
            assert!((c.diagnostics().tau[i] - g[i]).abs() < 1e-12);
        }
        let sp = Setpoint::joint(10.0, &[Q[0], Q[2], Q[3]], 0.0);
        let mut tau = [0.0; 4];
        c.kinematics(&m, &mut d, &Q);
        c.step(Some((&m, &mut d)), &meas(1e-3, &Q, &v, 20.0), &sp, &mut tau).unwrap();
        let dg = &c.diagnostics();
        assert!(dg.s2 > 0.0);
        match mode {
            Mode::UncertainJ => assert_eq!(dg.v2, 30.0 * -1.0),
            Mode::KnownJ => assert_eq!(dg.v2, 30.0),
        }
        // continuity: |Δτ| ≤ T·(largest gain) per joint (uncertain J exactly; known J
        // through the bounded H⁺, Jᵀ entries)
        for i in 0..4 {
            assert!((tau[i] - g[i]).abs() <= 1e-3 * 90.0 * 1.5, "joint {i}: {} vs {}", tau[i], g[i]);
        }
        // shoulder presses less: its torque decreased
        assert!(tau[1] < g[1], "{mode:?}: {} !< {}", tau[1], g[1]);
    }
}

/// Anti-windup: a channel saturated in the direction of saturation stops integrating
/// and leaves the limit on the first reversed step.
#[test]
fn anti_windup_stops_at_the_limit_and_recovers_at_once() {
    let mut cfg = arm4(Mode::UncertainJ, Law::SecondOrder);
    cfg.start = Start::MeasuredEffort;
    cfg.tau_max = vec![80.0, 1.0, 60.0, 15.0];
    let mut c = Controller::new(cfg, None, plane()).unwrap();
    let v = [0.0; 4];
    let e = [0.0; 4];
    c.start(None, &Measurement { effort: Some(&e), ..meas(0.0, &Q, &v, 0.0) }).unwrap();
    let sp = Setpoint::joint(10.0, &[Q[0], Q[2], Q[3]], 0.0);
    let mut tau = [0.0; 4];
    // λ ≪ λd: v2 = K2·(−1)·(−1) = +30 → τ_shoulder rises to +1 and stops there
    for k in 1..200 {
        c.step(None, &meas(k as f64 * 1e-3, &Q, &v, 0.0), &sp, &mut tau).unwrap();
        assert!(tau[1] <= 1.0);
    }
    assert_eq!(tau[1], 1.0);
    assert!(c.diagnostics().saturated[1]);
    assert_eq!(c.diagnostics().tau2, 1.0);
    // reverse: leaves the limit on the first step
    c.step(None, &meas(0.2, &Q, &v, 50.0), &sp, &mut tau).unwrap();
    assert!((tau[1] - (1.0 - 30.0e-3)).abs() < 1e-12);
}

#[test]
fn uncertain_j_runs_without_a_model_and_refuses_ik_setpoints() {
    let mut cfg = arm4(Mode::UncertainJ, Law::SecondOrder);
    cfg.start = Start::MeasuredEffort;
    let mut c = Controller::new(cfg.clone(), None, plane()).unwrap();
    let v = [0.0; 4];
    let e = [1.0, 2.0, 3.0, 4.0];
    assert_eq!(c.start(None, &meas(0.0, &Q, &v, 0.0)), Err(StepError::MissingEffort));
    c.start(None, &Measurement { effort: Some(&e), ..meas(0.0, &Q, &v, 0.0) }).unwrap();
    let mut tau = [0.0; 4];
    c.step(None, &meas(1e-3, &Q, &v, 0.0), &Setpoint::joint(5.0, &[0.0, 1.6, 0.0], 0.5), &mut tau).unwrap();
    let tool = Setpoint { lambda_d: 5.0, target: crate::Target::Tool { x: 0.5, y: 0.0, pitch: 1.0 }, ramp_time: 0.5 };
    assert_eq!(c.step(None, &meas(2e-3, &Q, &v, 0.0), &tool, &mut tau), Err(StepError::Setpoint(PlanError::NeedsModel)));
    // known J needs the model; gravity hold needs it at start
    assert!(Controller::new(arm4(Mode::KnownJ, Law::SecondOrder), None, plane()).is_err());
    let mut c = Controller::new(arm4(Mode::UncertainJ, Law::SecondOrder), None, plane()).unwrap();
    assert_eq!(c.start(None, &meas(0.0, &Q, &v, 0.0)), Err(StepError::NeedsModel));
    // time going backwards is refused
    let mut c = Controller::new(cfg, None, plane()).unwrap();
    c.start(None, &Measurement { effort: Some(&e), ..meas(1.0, &Q, &v, 0.0) }).unwrap();
    assert_eq!(c.step(None, &meas(0.5, &Q, &v, 0.0), &Setpoint::joint(5.0, &[0.0; 3], 0.0), &mut tau), Err(StepError::BadTime));
    assert_eq!(c.diagnostics().rejected, 1);
}

fn started() -> (Controller, Model, Data) {
    let m = model();
    let mut d = Data::new(&m);
    let mut c = Controller::new(arm4(Mode::UncertainJ, Law::SecondOrder), Some(&m), plane()).unwrap();
    let q = [0.0, -0.5, 1.6, -0.1];
    c.kinematics(&m, &mut d, &q);
    c.start(Some((&m, &mut d)), &Measurement { t: 0.0, q: &q, v: &[0.0; 4], lambda: 10.0, effort: None }).unwrap();
    (c, m, d)
}

#[test]
fn set_gains_changes_the_law_not_the_torque_state() {
    let (mut c, _m, _d) = started();
    let q = [0.0, -0.5, 1.6, -0.1];
    let v = [0.0; 4];
    let mut m = Measurement { t: 0.0, q: &q, v: &v, lambda: 10.0, effort: None };
    let sp = Setpoint::joint(10.0, &[0.0, 1.6, -0.1], 0.3);
    let mut tau = [0.0; 4];
    for k in 1..50 {
        m.t = k as f64 * 1e-3;
        c.step(None, &m, &sp, &mut tau).unwrap();
    }
    let tau_before = tau;
    let mut g = c.live_gains();
    assert_eq!(c.set_gains(&g), Ok(false), "same gains: nothing to do");
    g.k2 = 12.0;
    g.wm[1] = 20.0;
    g.c[0] = 4.0;
    assert_eq!(c.set_gains(&g), Ok(true));
    assert_eq!(c.live_gains(), g);
    assert_eq!(c.config().k2, 12.0);
    assert_eq!(c.config().wm[1], 20.0);
    // the next torque moves by at most T·max(α·WM, K2) (the integrators are kept; a
    // restart would jump to g(q), tens of N·m away)
    m.t = 0.050;
    c.step(None, &m, &sp, &mut tau).unwrap();
    let rate = (0..3).map(|i| g.alpha[i] * g.wm[i].max(60.0)).fold(g.k2.max(30.0), f64::max);
    for i in 0..4 {
        assert!((tau[i] - tau_before[i]).abs() <= rate * 1e-3 + 1e-9, "joint {i}: {} → {}", tau_before[i], tau[i]);
    }
    // outside Algorithm 1's domain or non-finite: refused, nothing changed
    let mut bad = g;
    bad.beta[2] = 1.0;
    assert_eq!(c.set_gains(&bad), Err(GainError { field: "beta", index: 2 }));
    bad = g;
    bad.alpha[0] = f64::NAN;
    assert_eq!(c.set_gains(&bad), Err(GainError { field: "alpha", index: 0 }));
    bad = g;
    bad.k2 = -1.0;
    assert_eq!(c.set_gains(&bad), Err(GainError { field: "k2", index: 0 }));
    bad = g;
    bad.n1 = 2;
    assert!(c.set_gains(&bad).is_err());
    assert_eq!(c.live_gains(), g);
}

#[test]
fn live_gains_match_a_controller_built_with_them() {
    // a controller that switched gains live behaves like one built with them, once
    // both restarted (same law state from the start)
    let (mut a, model, mut d) = started();
    let mut cfg = arm4(Mode::UncertainJ, Law::SecondOrder);
    cfg.k2 = 17.0;
    cfg.wm = vec![40.0, 25.0, 4.0];
    cfg.c = vec![6.0, 7.0, 9.0];
    let mut b = Controller::new(cfg.clone(), Some(&model), plane()).unwrap();
    a.set_gains(&LiveGains::from_config(&cfg)).unwrap();
    let q = [0.0, -0.5, 1.6, -0.1];
    let v = [0.01, 0.0, -0.02, 0.0];
    let mut m = Measurement { t: 0.0, q: &q, v: &v, lambda: 8.0, effort: None };
    a.start(Some((&model, &mut d)), &m).unwrap();
    b.start(Some((&model, &mut d)), &m).unwrap();
    let sp = Setpoint::joint(10.0, &[0.1, 1.5, -0.1], 0.3);
    let (mut ta, mut tb) = ([0.0; 4], [0.0; 4]);
    for k in 1..100 {
        m.t = k as f64 * 1e-3;
        a.step(None, &m, &sp, &mut ta).unwrap();
        b.step(None, &m, &sp, &mut tb).unwrap();
        assert_eq!(ta, tb, "step {k}");
    }
}
