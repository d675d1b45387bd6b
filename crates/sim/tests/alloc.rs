//! `step()` and `measure()` allocate nothing: a counting global allocator around them,
//! for every contact model (RK4 and RK45), including unilateral lift-off and landing
//! events and a refused torque.
mod common;


use common::*;
use sim::{ContactModel, Integrator, Measurement, PlantConfig, SensorConfig, SimConfig};

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

use alloc_count::count as allocations;

#[test]
fn step_and_measure_allocate_nothing() {
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1, "the counter works");
    let arm = shipped_arm();
    let press = pressing_torque(&arm, &Q0, 10.0);
    let pull = pressing_torque(&arm, &Q0, -5.0);
    let sensors = SensorConfig { q_noise_std: 1e-4, v_noise_std: 1e-3, force_noise_std: 0.1, torque_noise_std: 0.01, force_bias: [0.1, 0.0, 0.2], delay_s: 1e-3, sensor_frame_rotation_rpy: [0.1, 0.2, 0.3] };
    for integrator in [Integrator::Rk4, Integrator::Rk45 { rtol: 1e-9, atol: 1e-11 }] {
        for contact in [
            ContactModel::Bilateral,
            ContactModel::Unilateral { landing_tolerance_m: 1e-10 },
            ContactModel::Compliant { stiffness: 1e5, damping: 300.0 },
        ] {
            let cfg = SimConfig {
                integrator: integrator.clone(),
                contact: contact.clone(),
                plant: PlantConfig { viscous: vec![1.0], coulomb: vec![0.05], payload_mass: 0.2, ..PlantConfig::default() },
                sensors: sensors.clone(),
                ..SimConfig::default()
            };
            let mut s = sim_with(cfg);
            let mut m = Measurement::new(4);
            let n = allocations(|| {
                for (tau, k) in [(&press, 500), (&pull, 300), (&press, 800)] {
                    for _ in 0..k {
                        s.step(tau).unwrap();
                        s.measure(&mut m);
                    }
                }
                let _ = s.step(&[f64::NAN, 0.0, 0.0, 0.0]);
                let _ = s.step(&[0.0; 3]);
                s.advance(&press, 0.01).unwrap();
                std::hint::black_box((s.lambda(), s.residuals(), s.q(), &m));
            });
            let ev = s.contact_events();
            println!("{integrator:?} {contact:?}: {n} allocations, events {ev:?}");
            assert_eq!(n, 0, "{integrator:?} {contact:?}");
            if matches!(contact, ContactModel::Unilateral { .. }) {
                assert!(ev.lift_offs >= 1 && ev.landings >= 1, "events exercised: {ev:?}");
            }
        }
    }
}
