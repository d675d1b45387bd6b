#![allow(dead_code)]
//! Shared helpers for the simulator tests.

use arm::{Model, Plane};
use nalgebra::Vector3;
use sim::{SimConfig, Simulator};

/// The oracle data, kept in the repository (crates/arm/tests/data/README.md).
pub const REF_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../arm/tests/data");
pub const SHIPPED_URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf");

/// The shipped 4-DOF arm (same kinematics and inertia as the reference arm4.urdf).
pub fn shipped_arm() -> Model {
    Model::from_urdf_file(SHIPPED_URDF, "tool0").expect("config/arm4dof.urdf")
}

/// The horizontal plane z = 0.05 m, normal +z (toward the arm).
pub fn table() -> Plane {
    Plane::new(Vector3::new(0.0, 0.0, 1.0), 0.05).unwrap()
}

/// MuJoCo reference initial state: tool0 on z = 0.05.
pub const Q0: [f64; 4] = [-1.5, 0.0, 0.3, 1.0080460316398414];

/// Gravity torque g(q) and the plane row J at q.
pub fn gravity_and_j(model: &Model, q: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut d = arm::Data::new(model);
    let v = vec![0.0; q.len()];
    arm::compute_all_terms(model, &mut d, q, &v);
    let mut pt = arm::PlaneTerms::new(model);
    table().terms(&d, &mut pt);
    (d.gravity_torque.iter().copied().collect(), pt.jacobian.iter().copied().collect())
}

/// τ = g(q) − Jᵀ·press: at rest at q the arm presses with `press` N (λ = press).
pub fn pressing_torque(model: &Model, q: &[f64], press: f64) -> Vec<f64> {
    let (g, j) = gravity_and_j(model, q);
    g.iter().zip(&j).map(|(g, j)| g - j * press).collect()
}

pub fn sim_with(cfg: SimConfig) -> Simulator {
    let mut s = Simulator::new(&shipped_arm(), table(), cfg).unwrap();
    s.reset(&Q0, &[0.0; 4]).unwrap();
    s
}
