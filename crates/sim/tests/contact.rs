//! Unilateral lift-off / re-landing and the compliant contact's static penetration.
mod common;

use common::*;
use sim::{ContactModel, Integrator, PlantConfig, SimConfig, Simulator};

fn unilateral(dt: f64, integrator: Integrator) -> Simulator {
    sim_with(SimConfig {
        dt,
        integrator,
        contact: ContactModel::Unilateral { landing_tolerance_m: 1e-10 },
        plant: PlantConfig { viscous: vec![1.0], ..PlantConfig::default() },
        ..SimConfig::default()
    })
}

struct Script {
    lift_t: f64,
    land_t: f64,
    min_lambda: f64,
    min_phi: f64,
    max_height: f64,
    impulse: f64,
    final_lambda: f64,
}

/// Press 10 N for 0.2 s, pull up (−5 N equivalent) for 0.03 s, press 10 N again for 1 s.
fn script(s: &mut Simulator) -> Script {
    let m = shipped_arm();
    let press = pressing_torque(&m, &Q0, 10.0);
    let pull = pressing_torque(&m, &Q0, -5.0);
    let (mut min_lambda, mut min_phi, mut max_height) = (f64::INFINITY, f64::INFINITY, 0.0f64);
    let mut run = |s: &mut Simulator, tau: &[f64], secs: f64| {
        let steps = (secs / s.config().dt).round() as usize;
        for _ in 0..steps {
            s.step(tau).unwrap();
            min_lambda = min_lambda.min(s.lambda());
            min_phi = min_phi.min(s.phi());
            max_height = max_height.max(s.phi());
            assert_eq!(s.in_contact(), s.lambda() > 0.0 || s.phi().abs() < 1e-9);
        }
    };
    run(s, &press, 0.2);
    assert_eq!(s.contact_events().lift_offs, 0, "no lift-off while pressing");
    assert!(s.in_contact() && (s.lambda() - 10.0).abs() < 0.5, "λ ≈ 10 N while pressing: {}", s.lambda());
    run(s, &pull, 0.03);
    assert!(!s.in_contact(), "pulled up: in flight");
    run(s, &press, 1.0);
    let ev = s.contact_events();
    assert!(ev.lift_offs >= 1 && ev.landings >= 1, "{ev:?}");
    Script {
        lift_t: ev.last_lift_off_t,
        land_t: ev.last_landing_t,
        min_lambda,
        min_phi,
        max_height,
        impulse: s.last_impulse(),
        final_lambda: s.lambda(),
    }
    .tap(s)
}

trait Tap {
    fn tap(self, s: &Simulator) -> Self;
}
impl Tap for Script {
    fn tap(self, s: &Simulator) -> Self {
        assert!(s.in_contact(), "landed and pressing again at the end");
        self
    }
}

#[test]
fn unilateral_lifts_off_and_relands() {
    let mut s = unilateral(1e-4, Integrator::Rk4);
    let r = script(&mut s);
    println!(
        "lift-off at {:.6} s, landing at {:.7} s, max height {:.3} mm, impulse {:.4} N·s, min λ {:.3e} N, min Φ {:.2e} m, final λ {:.3} N",
        r.lift_t, r.land_t, r.max_height * 1e3, r.impulse, r.min_lambda, r.min_phi, r.final_lambda
    );
    assert!((r.lift_t - 0.2).abs() < 1e-9, "lift-off when the pull starts");
    assert!(r.land_t > 0.23, "lands after the push starts");
    assert!(r.min_lambda >= 0.0, "λ ≥ 0 always");
    assert!(r.min_phi >= -1e-10, "never below the plane beyond the tolerance");
    assert!(r.max_height > 1e-4, "really left the plane");
    assert!(r.impulse > 0.0, "plastic impact removes approach velocity");
    assert!(r.final_lambda > 5.0, "pressing again");

    // The landing instant is located inside the step: a 10× coarser step finds the
    // same instant (not quantised to dt).
    let mut c = unilateral(1e-3, Integrator::Rk4);
    let rc = script(&mut c);
    let mut a = unilateral(1e-3, Integrator::Rk45 { rtol: 1e-10, atol: 1e-12 });
    let ra = script(&mut a);
    println!("landing at dt 1e-3: RK4 {:.7} s, RK45 {:.7} s", rc.land_t, ra.land_t);
    assert!((rc.land_t - r.land_t).abs() < 2e-6, "{} vs {}", rc.land_t, r.land_t);
    assert!((ra.land_t - r.land_t).abs() < 2e-6, "{} vs {}", ra.land_t, r.land_t);
    let frac = (rc.land_t / 1e-3).fract();
    assert!(frac > 1e-6 && frac < 1.0 - 1e-6, "not on a step boundary");
}

#[test]
fn unilateral_lift_off_mid_step() {
    // Pressing lightly (0.3 N) while a yaw torque spins the arm up: the centrifugal load
    // lowers λ continuously, and it crosses zero during a step (after ≈ 0.3 s).
    let m = shipped_arm();
    let mut tau = pressing_torque(&m, &Q0, 0.3);
    tau[0] += 2.0;
    let mk = |dt: f64| {
        sim_with(SimConfig {
            dt,
            contact: ContactModel::Unilateral { landing_tolerance_m: 1e-10 },
            plant: PlantConfig { viscous: vec![0.1], ..PlantConfig::default() },
            ..SimConfig::default()
        })
    };
    let mut s = mk(1e-3);
    let mut min_lambda = f64::INFINITY;
    while s.contact_events().lift_offs == 0 && s.time() < 2.0 {
        s.step(&tau).unwrap();
        min_lambda = min_lambda.min(s.lambda());
    }
    // a few more steps in flight: no chattering back into contact
    for _ in 0..20 {
        s.step(&tau).unwrap();
        min_lambda = min_lambda.min(s.lambda());
    }
    let ev = s.contact_events();
    println!("mid-step lift-off at {:.7} s ({ev:?})", ev.last_lift_off_t);
    assert_eq!(ev.lift_offs, 1, "one clean lift-off, no chattering");
    assert_eq!(ev.landings, 0);
    assert!(!s.in_contact() && s.phi() > 0.0);
    assert!(ev.last_lift_off_t > 0.05, "after sliding a while");
    let frac = (ev.last_lift_off_t / 1e-3).fract();
    assert!(frac > 1e-6 && frac < 1.0 - 1e-6, "lift-off located inside the step");
    assert!(min_lambda >= 0.0);
    // cross-check the instant with a 10× finer step
    let mut f = mk(1e-4);
    while f.contact_events().lift_offs == 0 && f.time() < 2.0 {
        f.step(&tau).unwrap();
    }
    println!("fine step: {:.7} s", f.contact_events().last_lift_off_t);
    assert!((f.contact_events().last_lift_off_t - ev.last_lift_off_t).abs() < 1e-6);
}

#[test]
fn bilateral_pulls_where_unilateral_lets_go() {
    let m = shipped_arm();
    let pull = pressing_torque(&m, &Q0, -5.0);
    let mut b = sim_with(SimConfig::default());
    b.step(&pull).unwrap();
    assert!((b.lambda() + 5.0).abs() < 1e-3, "bilateral holds with λ ≈ −5 N: {}", b.lambda());
    let mut u = unilateral(1e-4, Integrator::Rk4);
    u.step(&pull).unwrap();
    assert_eq!(u.lambda(), 0.0);
    assert!(!u.in_contact());
}

#[test]
fn compliant_static_penetration() {
    let (k, w) = (1e5, 10.0);
    let cfg = SimConfig {
        contact: ContactModel::Compliant { stiffness: k, damping: 400.0 },
        plant: PlantConfig { viscous: vec![2.0], ..PlantConfig::default() },
        ..SimConfig::default()
    };
    let mut s = Simulator::new(&shipped_arm(), table(), cfg).unwrap();
    s.reset(&Q0, &[0.0; 4]).unwrap();
    let tau = pressing_torque(&shipped_arm(), &Q0, w);
    s.advance(&tau, 3.0).unwrap();
    let pen = -s.phi();
    println!("compliant k = {k:.0e} N/m, W = {w} N: penetration {:.4e} m (W/k = {:.4e}), λ = {:.4} N, |q'| max {:.1e}",
             pen, w / k, s.lambda(), s.v().iter().fold(0.0f64, |m, x| m.max(x.abs())));
    assert!(s.in_contact());
    assert!((pen - w / k).abs() < 0.02 * w / k, "penetration {pen} vs W/k {}", w / k);
    assert!((s.lambda() - w).abs() < 0.2, "λ {}", s.lambda());
    assert!((s.lambda() - k * pen).abs() < 1e-3 * w, "at rest λ = k·penetration");
    // stiffer spring: proportionally less penetration
    let cfg2 = SimConfig { contact: ContactModel::Compliant { stiffness: 4.0 * k, damping: 800.0 }, ..s.config().clone() };
    let mut s2 = Simulator::new(&shipped_arm(), table(), cfg2).unwrap();
    s2.reset(&Q0, &[0.0; 4]).unwrap();
    s2.advance(&tau, 3.0).unwrap();
    let ratio = pen / -s2.phi();
    assert!((ratio - 4.0).abs() < 0.1, "penetration ratio {ratio}");
}
