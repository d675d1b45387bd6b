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

pub const PANDA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/robots/panda/panda.urdf");

/// The 7-DOF Panda with its hand (fingers locked 2 cm open), tool frame panda_hand_tcp.
pub fn panda() -> arm::Model {
    arm::Model::from_urdf_file_with(PANDA, &arm::ModelOptions::new("panda_hand_tcp").lock("panda_finger_joint1", 0.02))
        .expect("config/robots/panda/panda.urdf loads")
}

/// A Panda state inside its joint limits (fractions t ∈ [0, 1] of each range).
pub fn panda_q(t: &[f64]) -> Vec<f64> {
    let m = panda();
    m.joint_limits().iter().zip(t).map(|(l, t)| l.lower + t * (l.upper - l.lower)).collect()
}

/// A user-supplied implicit surface (the `Custom` kind): a torus about the z axis through
/// `c`, tube radius r around a circle of radius big_r, arm outside: φ = √((ρ − R)² + z²) − r.
#[derive(Debug)]
pub struct Torus {
    pub c: Vector3<f64>,
    pub big_r: f64,
    pub r: f64,
}

impl arm::SmoothSurface for Torus {
    fn eval(&self, p: &Vector3<f64>) -> arm::SurfacePoint {
        let d = p - self.c;
        let rho = (d.x * d.x + d.y * d.y).sqrt();
        let e = Vector3::new(d.x / rho, d.y / rho, 0.0);
        // w = vector from the tube's centre circle to p.
        let w = Vector3::new(e.x * (rho - self.big_r), e.y * (rho - self.big_r), d.z);
        let s = w.norm();
        let u = w / s;
        // ∂w/∂p = e eᵀ + (ρ − R)/ρ (I_xy − e eᵀ) + e_z e_zᵀ
        let ixy = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0);
        let ee = e * e.transpose();
        let dw = ee + (ixy - ee) * ((rho - self.big_r) / rho) + Vector3::z() * Vector3::z().transpose();
        // ∇φ = dwᵀ u; ∇²φ = dwᵀ (I − u uᵀ) dw / s + Σ_k u_k ∇²w_k.
        let g = dw.transpose() * u;
        let mut h = dw.transpose() * (Matrix3::identity() - u * u.transpose()) * dw / s;
        // ∇²w_k for k = x, y: w_xy = (1 − R/ρ) d_xy; only the (x, y) block is non-zero.
        let rr = self.big_r;
        let r3 = rho * rho * rho;
        for (k, dk) in [(0usize, d.x), (1usize, d.y)] {
            // ∂²/∂a∂b [(1 − R/ρ) d_k] = R/ρ³ (δ_ka d_b + δ_kb d_a) − 3R d_k d_a d_b/ρ⁵ + R d_k δ_ab/ρ³
            for a in 0..2 {
                for b in 0..2 {
                    let (da, db) = (d[a], d[b]);
                    let dab = if a == b { 1.0 } else { 0.0 };
                    let t = rr / r3 * ((if k == a { db } else { 0.0 }) + (if k == b { da } else { 0.0 }) + dk * dab)
                        - 3.0 * rr * dk * da * db / (r3 * rho * rho);
                    h[(a, b)] += u[k] * t;
                }
            }
        }
        arm::SurfacePoint { phi: s - self.r, gradient: g, hessian: h }
    }
}

/// One surface of every kind, placed around the Panda's reach (0.3..0.7 m in front, z ≈ 0.1..0.6).
pub fn every_surface_kind() -> Vec<(&'static str, arm::Surface)> {
    use arm::*;
    use std::sync::Arc;
    vec![
        ("plane (tilted)", Surface::Plane(Plane::new(Vector3::new(0.2, -0.3, 1.0).normalize(), 0.2).unwrap())),
        ("sphere", Surface::Sphere(Sphere::new(Vector3::new(0.5, 0.0, 0.0), 0.3, Side::Outside).unwrap())),
        ("sphere inside", Surface::Sphere(Sphere::new(Vector3::new(0.4, 0.1, 0.5), 0.6, Side::Inside).unwrap())),
        ("cylinder", Surface::Cylinder(Cylinder::new(Vector3::new(0.5, 0.0, 0.1), Vector3::new(0.1, 1.0, 0.2), 0.15, Side::Outside).unwrap())),
        ("cylinder inside", Surface::Cylinder(Cylinder::new(Vector3::new(0.3, 0.0, 0.4), Vector3::new(1.0, 0.0, 0.0), 0.8, Side::Inside).unwrap())),
        (
            "quadric (saddle)",
            Surface::Quadric(Quadric::new(Matrix3::new(0.8, 0.3, 0.0, 0.3, -0.5, 0.2, 0.0, 0.2, 0.1), Vector3::new(0.1, 0.0, 1.0), -0.3).unwrap()),
        ),
        ("height field (sine)", Surface::HeightField(HeightField::new(Arc::new(SineWave { z0: 0.2, amplitude: 0.03, kx: 9.0, ky: -5.0 })))),
        (
            "height field (bump)",
            Surface::HeightField(HeightField::new(Arc::new(GaussianBump { z0: 0.15, height: 0.08, cx: 0.45, cy: 0.05, sigma: 0.1 }))),
        ),
        ("custom (torus)", Surface::Custom(Arc::new(Torus { c: Vector3::new(0.3, 0.0, 0.3), big_r: 0.35, r: 0.1 }))),
    ]
}
