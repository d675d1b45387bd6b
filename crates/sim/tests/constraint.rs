//! Rigid constraint held, energy conserved, determinism, refused inputs.
mod common;

use common::*;
use sim::{ContactModel, Integrator, PlantConfig, SimConfig, SimError, Simulator};

fn tau_sweep() -> Vec<f64> {
    // pressing with 10 N at Q0 plus a sweep (as the MuJoCo reference): the tip slides
    let mut t = pressing_torque(&shipped_arm(), &Q0, 10.0);
    for (ti, e) in t.iter_mut().zip([0.3, 0.4, -0.2, 0.05]) {
        *ti += e;
    }
    t
}

/// Max residuals over `secs` s of constant torque, with joint damping 1 N·m·s/rad.
fn residuals_over(secs: f64, project: bool, alpha: f64, beta: f64) -> (f64, f64, f64) {
    let cfg = SimConfig {
        project,
        baumgarte_alpha: alpha,
        baumgarte_beta: beta,
        plant: PlantConfig { viscous: vec![1.0], ..PlantConfig::default() },
        ..SimConfig::default()
    };
    let mut s = sim_with(cfg);
    let tau = tau_sweep();
    let (mut phi, mut jv, mut lam_min) = (0.0f64, 0.0f64, f64::INFINITY);
    let steps = (secs / s.config().dt).round() as usize;
    for _ in 0..steps {
        s.step(&tau).unwrap();
        let (p, v) = s.residuals();
        phi = phi.max(p);
        jv = jv.max(v);
        lam_min = lam_min.min(s.lambda());
    }
    (phi, jv, lam_min)
}

#[test]
fn bilateral_constraint_held_60s() {
    let (p1, v1, l1) = residuals_over(60.0, true, 20.0, 20.0);
    println!("60 s, Baumgarte 20/20, projection on : max |Φ| = {p1:.2e} m, max |Jq'| = {v1:.2e} m/s, min λ = {l1:.3} N");
    let (p2, v2, _) = residuals_over(60.0, false, 20.0, 20.0);
    println!("60 s, Baumgarte 20/20, projection off: max |Φ| = {p2:.2e} m, max |Jq'| = {v2:.2e} m/s");
    assert!(p1 <= 1e-9 && v1 <= 1e-9);
    assert!(p2 <= 1e-9 && v2 <= 1e-9);
    assert!(l1 > 0.0, "the arm keeps pressing");
}

#[test]
fn projection_alone_holds_its_tolerance_60s() {
    let (p3, v3, _) = residuals_over(60.0, false, 0.0, 0.0);
    println!("60 s, no Baumgarte,    projection off: max |Φ| = {p3:.2e} m, max |Jq'| = {v3:.2e} m/s");
    let (p4, v4, _) = residuals_over(60.0, true, 0.0, 0.0);
    println!("60 s, no Baumgarte,    projection on : max |Φ| = {p4:.2e} m, max |Jq'| = {v4:.2e} m/s");
    // projection alone (no Baumgarte) holds the tolerance it is given (1e-12)
    assert!(p4 <= 1e-12 && v4 <= 1e-12);
    assert!(p3 > p4, "without either, Φ drifts further");
}

#[test]
fn energy_conserved_without_torque_and_friction() {
    for (name, integ) in [("rk4", Integrator::Rk4), ("rk45", Integrator::Rk45 { rtol: 1e-10, atol: 1e-12 })] {
        let cfg = SimConfig { integrator: integ, plant: PlantConfig { viscous: vec![0.0], coulomb: vec![0.0], ..PlantConfig::default() }, ..SimConfig::default() };
        let mut s = Simulator::new(&shipped_arm(), table(), cfg).unwrap();
        s.reset(&Q0, &[0.5, -0.3, 0.4, 0.2]).unwrap();
        let e0 = s.energy();
        let (mut de, mut v_span) = (0.0f64, 0.0f64);
        let tau = [0.0; 4];
        for k in 0..100_000 {
            s.step(&tau).unwrap();
            if k % 100 == 99 {
                let e = s.energy();
                de = de.max((e - e0).abs());
                v_span = v_span.max(s.v().iter().fold(0.0f64, |m, x| m.max(x.abs())));
            }
        }
        // E0 is the initial kinetic energy (the potential is measured from the
        // configuration at reset, V(q0) = 0), far smaller than the energy exchanged
        // between V and KE while the arm falls (q' reaches tens of rad/s): the
        // strictest scale.
        let rel = de / e0.abs();
        println!("{name}: 10 s, E0 = {e0:.6} J, max |E − E0| = {de:.3e} J, relative {rel:.2e}, max |q'| {v_span:.2} rad/s");
        assert!(rel <= 1e-6, "{name}: energy drift {rel}");
        assert!(v_span > 0.5, "the arm must actually move");
    }
}

#[test]
fn potential_energy_is_path_independent_and_matches_work() {
    // V from the simulator's quadrature against the work of gravity along a free fall:
    // dropping from rest with zero torque and no friction (compliant contact with k=0 is
    // force-free): E = KE + V must stay constant, KE grows.
    let cfg = SimConfig { contact: ContactModel::Compliant { stiffness: 0.0, damping: 0.0 }, plant: PlantConfig { viscous: vec![0.0], ..PlantConfig::default() }, ..SimConfig::default() };
    let mut s = Simulator::new(&shipped_arm(), table(), cfg).unwrap();
    s.reset(&[0.2, -0.4, 0.5, 0.3], &[0.0; 4]).unwrap();
    let e0 = s.energy();
    assert_eq!(e0, 0.0);
    s.advance(&[0.0; 4], 0.5).unwrap();
    let e1 = s.energy();
    let vmax = s.v().iter().fold(0.0f64, |m, x| m.max(x.abs()));
    println!("free fall 0.5 s: |E − E0| = {:.2e} J, max |q'| = {vmax:.2}", (e1 - e0).abs());
    assert!(vmax > 0.5);
    assert!((e1 - e0).abs() < 1e-8);
}

#[test]
fn deterministic_bit_identical() {
    let run = |seed: u64| {
        let mut cfg = SimConfig { seed, contact: ContactModel::Unilateral { landing_tolerance_m: 1e-10 }, ..SimConfig::default() };
        cfg.sensors.q_noise_std = 1e-4;
        cfg.sensors.force_noise_std = 0.1;
        cfg.plant.viscous = vec![0.5];
        cfg.plant.coulomb = vec![0.2];
        let mut s = sim_with(cfg);
        let mut m = sim::Measurement::new(4);
        let tau = tau_sweep();
        let mut trace = Vec::new();
        for _ in 0..5000 {
            s.step(&tau).unwrap();
            s.measure(&mut m);
            trace.extend_from_slice(s.q());
            trace.extend_from_slice(s.v());
            trace.push(s.lambda());
            trace.extend_from_slice(&m.q);
            trace.extend_from_slice(&m.force);
        }
        trace.into_iter().map(f64::to_bits).collect::<Vec<u64>>()
    };
    let a = run(7);
    let b = run(7);
    let c = run(8);
    assert_eq!(a, b, "same seed must give a bit-identical trajectory");
    assert_ne!(a, c, "the seed must matter (noise)");
}

#[test]
fn bad_torque_refused_state_untouched() {
    let mut s = sim_with(SimConfig::default());
    let tau = tau_sweep();
    s.advance(&tau, 0.01).unwrap();
    let (t, q, v, l) = (s.time(), s.q().to_vec(), s.v().to_vec(), s.lambda());
    let bad: [&[f64]; 5] = [&[f64::NAN, 0.0, 0.0, 0.0], &[0.0, f64::INFINITY, 0.0, 0.0], &[0.0; 3], &[0.0; 5], &[]];
    for b in bad {
        let e = s.step(b).unwrap_err();
        assert!(matches!(e, SimError::TorqueLength { .. } | SimError::TorqueNotFinite { .. }), "{e}");
        assert!(s.advance(b, 0.01).is_err());
        assert_eq!((s.time(), s.q(), s.v(), s.lambda()), (t, &q[..], &v[..], l));
    }
    assert!(matches!(s.step(&[0.0, 0.0, f64::NAN, 0.0]), Err(SimError::TorqueNotFinite { index: 2 })));
    assert!(s.advance(&tau, f64::NAN).is_err());
    // a valid step afterwards continues from the same state
    s.step(&tau).unwrap();
    assert!(s.time() > t);
    // bad reset inputs
    assert!(matches!(s.reset(&[0.0; 3], &[0.0; 4]), Err(SimError::StateLength { .. })));
    assert!(matches!(s.reset(&Q0, &[0.0, f64::NAN, 0.0, 0.0]), Err(SimError::StateNotFinite { .. })));
}

#[test]
fn reset_projects_onto_manifold_changing_one_joint() {
    let mut s = Simulator::new(&shipped_arm(), table(), SimConfig { reset_joint: Some(3), ..SimConfig::default() }).unwrap();
    let q0 = [-1.5, 0.0, 0.3, 0.95];
    let v0 = [0.1, 0.2, -0.1, 0.3];
    s.reset(&q0, &v0).unwrap();
    let (p, jv) = s.residuals();
    assert!(p <= 1e-15 && jv <= 1e-14, "{p} {jv}");
    assert_eq!(&s.q()[..3], &q0[..3]);
    assert_eq!(&s.v()[..3], &v0[..3]);
    assert!((s.q()[3] - Q0[3]).abs() < 1e-12, "the same solution as MuJoCo's Newton on q4");
}

#[test]
fn bad_config_refused() {
    let m = shipped_arm();
    for cfg in [
        SimConfig { dt: 0.0, ..SimConfig::default() },
        SimConfig { dt: f64::NAN, ..SimConfig::default() },
        SimConfig { integrator: Integrator::Rk45 { rtol: -1.0, atol: 0.0 }, ..SimConfig::default() },
        SimConfig { contact: ContactModel::Compliant { stiffness: -1.0, damping: 0.0 }, ..SimConfig::default() },
        SimConfig { contact: ContactModel::Unilateral { landing_tolerance_m: 0.0 }, ..SimConfig::default() },
        SimConfig { plant: PlantConfig { viscous: vec![1.0, 2.0], ..PlantConfig::default() }, ..SimConfig::default() },
        SimConfig { plant: PlantConfig { mass_scale: 0.0, ..PlantConfig::default() }, ..SimConfig::default() },
        SimConfig { reset_joint: Some(4), ..SimConfig::default() },
    ] {
        assert!(matches!(Simulator::new(&m, table(), cfg), Err(SimError::Config(_))));
    }
}

#[test]
fn config_deserialises_from_yaml_like_json() {
    let cfg: SimConfig = serde_json::from_str(
        r#"{"dt": 0.001, "integrator": {"type": "rk45", "rtol": 1e-8, "atol": 1e-10},
            "contact": {"type": "unilateral", "landing_tolerance_m": 1e-9},
            "plant": {"mass_scale": 1.2, "viscous": [0.5]}, "sensors": {"delay_s": 0.002}, "seed": 3}"#,
    )
    .unwrap();
    assert_eq!(cfg.integrator, Integrator::Rk45 { rtol: 1e-8, atol: 1e-10 });
    assert_eq!(cfg.contact, ContactModel::Unilateral { landing_tolerance_m: 1e-9 });
    assert_eq!(cfg.plant.mass_scale, 1.2);
    assert_eq!(cfg.plant.inertia_scale, 1.0);
    assert_eq!(cfg.baumgarte_alpha, SimConfig::default().baumgarte_alpha);
    let d: SimConfig = serde_json::from_str("{}").unwrap();
    assert_eq!(d, SimConfig::default());
    assert!(serde_json::from_str::<SimConfig>(r#"{"dtt": 1}"#).is_err());
}
