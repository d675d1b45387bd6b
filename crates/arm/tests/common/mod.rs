//! Test helpers: random URDF-like serial chains, finite differences.
#![allow(dead_code)]
use std::fmt::Write;

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};
use proptest::prelude::*;

pub const ARM4: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/arm4.urdf");
pub const CONFIG_ARM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf");

/// The shipped arm (config/arm4dof.urdf) — always available in the repository.
pub fn shipped_arm() -> arm::Model {
    arm::Model::from_urdf_file(CONFIG_ARM, "tool0").expect("config/arm4dof.urdf loads")
}

#[derive(Debug, Clone)]
pub struct JointSpec {
    pub kind: &'static str,
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
    pub axis: [f64; 3],
}

#[derive(Debug, Clone)]
pub struct LinkSpec {
    pub mass: f64,
    pub com: [f64; 3],
    pub com_rpy: [f64; 3],
    /// principal moments (triangle inequality holds)
    pub moments: [f64; 3],
}

#[derive(Debug, Clone)]
pub struct ChainSpec {
    pub joints: Vec<JointSpec>,
    pub links: Vec<LinkSpec>, // links.len() == joints.len(); link k is the child of joint k
}

impl ChainSpec {
    pub fn n_moving(&self) -> usize {
        self.joints.iter().filter(|j| j.kind != "fixed").count()
    }

    pub fn to_urdf(&self) -> String {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<robot name=\"random\">\n  <link name=\"base\"/>\n");
        for (k, (j, l)) in self.joints.iter().zip(&self.links).enumerate() {
            let parent = if k == 0 { "base".to_string() } else { format!("l{}", k - 1) };
            let r = Rotation3::from_euler_angles(l.com_rpy[0], l.com_rpy[1], l.com_rpy[2]);
            let i = r.matrix() * Matrix3::from_diagonal(&Vector3::from(l.moments)) * r.matrix().transpose();
            write!(
                s,
                "  <link name=\"l{k}\"><inertial><origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/><mass value=\"{}\"/>\
                 <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/></inertial></link>\n",
                l.com[0], l.com[1], l.com[2], l.mass, i[(0, 0)], i[(0, 1)], i[(0, 2)], i[(1, 1)], i[(1, 2)], i[(2, 2)]
            )
            .unwrap();
            write!(
                s,
                "  <joint name=\"j{k}\" type=\"{}\"><parent link=\"{parent}\"/><child link=\"l{k}\"/>\
                 <origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><axis xyz=\"{} {} {}\"/>\
                 <limit lower=\"-3\" upper=\"3\" effort=\"10\" velocity=\"2\"/></joint>\n",
                j.kind, j.xyz[0], j.xyz[1], j.xyz[2], j.rpy[0], j.rpy[1], j.rpy[2], j.axis[0], j.axis[1], j.axis[2]
            )
            .unwrap();
        }
        s.push_str("</robot>\n");
        s
    }

    pub fn tip(&self) -> String {
        format!("l{}", self.joints.len() - 1)
    }
}

fn v3(r: f64) -> impl Strategy<Value = [f64; 3]> {
    [-r..r, -r..r, -r..r]
}

pub fn joint_spec() -> impl Strategy<Value = JointSpec> {
    (
        prop_oneof![3 => Just("revolute"), 1 => Just("continuous"), 2 => Just("prismatic"), 1 => Just("fixed")],
        v3(0.4),
        v3(3.1),
        v3(1.0).prop_filter("axis not tiny", |a| a.iter().map(|x| x * x).sum::<f64>() > 0.05),
    )
        .prop_map(|(kind, xyz, rpy, axis)| JointSpec { kind, xyz, rpy, axis })
}

pub fn link_spec() -> impl Strategy<Value = LinkSpec> {
    (0.1..5.0f64, v3(0.2), v3(3.1), [0.001..0.05f64, 0.001..0.05f64, 0.0..1.0f64]).prop_map(|(mass, com, com_rpy, m)| {
        // third moment between |a−b| and a+b: triangle inequality holds.
        let (a, b) = (m[0], m[1]);
        let c = (a - b).abs() + m[2] * (a + b - (a - b).abs());
        LinkSpec { mass, com, com_rpy, moments: [a, b, c.max(1e-6)] }
    })
}

/// Chains of 1..=6 joints with at least one moving joint.
pub fn chain_spec() -> impl Strategy<Value = ChainSpec> {
    (1usize..=6)
        .prop_flat_map(|n| (proptest::collection::vec(joint_spec(), n), proptest::collection::vec(link_spec(), n)))
        .prop_map(|(joints, links)| ChainSpec { joints, links })
        .prop_filter("at least one moving joint", |c| c.n_moving() > 0)
}

pub fn state(n: usize) -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<f64>)> {
    (
        proptest::collection::vec(-2.5..2.5f64, n),
        proptest::collection::vec(-2.0..2.0f64, n),
        proptest::collection::vec(-3.0..3.0f64, n),
    )
}

pub fn dv(x: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(x)
}

pub fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.amax()
}

/// Vee of the skew part of a 3×3 matrix.
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]) * 0.5
}
