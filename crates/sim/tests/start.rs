//! `sim::holding_torque` against the DAE itself: with the plant equal to the nominal
//! model, the torque g(q0) − Jᵀ·preload keeps the arm at rest on the plane and the
//! simulator's multiplier λ (solved from the saddle-point system, not from this
//! formula) equals the preload.
use nalgebra::Vector3;

#[test]
fn holding_torque_holds_at_rest_pressing_the_preload() {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf");
    let model = arm::Model::from_urdf_file(p, "tool0").unwrap();
    let plane = arm::Plane::new(Vector3::z(), 0.05).unwrap();
    let mut s = sim::Simulator::new(&model, plane, sim::SimConfig::default()).unwrap();
    s.reset(&[0.0, -0.5, 1.6, -0.1], &[0.0; 4]).unwrap();
    let q0 = s.q().to_vec();
    let mut data = arm::Data::new(&model);
    for preload in [0.0, 10.0, 25.0] {
        let mut tau = [0.0; 4];
        sim::holding_torque(&model, &mut data, &plane, &q0, preload, &mut tau);
        s.reset(&q0, &[0.0; 4]).unwrap();
        s.advance(&tau, 0.01).unwrap();
        assert!((s.lambda() - preload).abs() < 1e-6, "λ {} vs preload {preload}", s.lambda());
        for (i, v) in s.v().iter().enumerate() {
            assert!(v.abs() < 1e-9, "joint {i} moves: {v}");
        }
    }
}
