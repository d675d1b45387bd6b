//! The plane constraint and the reduced quantities (ALGORITHM.md §3, eq. 14–16) against
//! finite differences, algebraic identities and a direct solve of the index-1 DAE.
mod common;

use arm::{compute_all_terms, compute_reduced, forward_kinematics, ConstraintError, Data, Model, Partition, Plane, PlaneTerms, Reduced};
use common::*;
use nalgebra::{DMatrix, DVector, Vector3};
use proptest::prelude::*;

fn table() -> Plane {
    Plane::new(Vector3::z(), 0.05).unwrap()
}

fn tilted() -> Plane {
    Plane::new(Vector3::new(0.3, -0.2, 1.0).normalize(), 0.1).unwrap()
}

struct Eval {
    d: Data,
    t: PlaneTerms,
    r: Reduced,
}

fn eval(model: &Model, plane: &Plane, part: &Partition, q: &[f64], v: &[f64]) -> Eval {
    let mut d = Data::new(model);
    let mut t = PlaneTerms::new(model);
    let mut r = Reduced::new(model, 1);
    compute_all_terms(model, &mut d, q, v);
    plane.terms(&d, &mut t);
    compute_reduced(model, &d, &t, part, v, &mut r);
    Eval { d, t, r }
}

fn phi(model: &Model, plane: &Plane, q: &[f64]) -> f64 {
    let mut d = Data::new(model);
    forward_kinematics(model, &mut d, q);
    plane.normal.dot(&d.tool_position) - plane.offset
}

/// v with J v = 0 (v on the q1 rows free, q2 solved).
fn tangent_velocity(j: &DVector<f64>, part: &Partition, v: &[f64]) -> Vec<f64> {
    let i2 = part.q2()[0];
    let mut out = v.to_vec();
    let s: f64 = part.q1().iter().map(|&i| j[i] * v[i]).sum();
    out[i2] = -s / j[i2];
    out
}

const Q: [[f64; 4]; 4] = [[0.2, -0.6, 1.2, 0.5], [-1.0, 0.3, 0.9, -0.8], [2.5, -1.2, 2.0, 1.1], [0.0, -0.3, 0.4, 0.0]];
const V: [[f64; 4]; 4] = [[0.5, -0.4, 0.8, 1.2], [1.0, 0.7, -1.1, 0.3], [-0.6, 1.5, 0.2, -2.0], [0.0, 0.0, 0.0, 0.0]];

#[test]
fn plane_terms_vs_finite_differences() {
    let model = shipped_arm();
    let part = Partition::new(&model, "shoulder").unwrap();
    for plane in [table(), tilted()] {
        for (q, v) in Q.iter().zip(V.iter()) {
            let e = eval(&model, &plane, &part, q, v);
            assert!((e.t.phi - phi(&model, &plane, q)).abs() < 1e-15);
            let eps = 1e-6;
            for j in 0..4 {
                let (mut qp, mut qm) = (*q, *q);
                qp[j] += eps;
                qm[j] -= eps;
                let fd = (phi(&model, &plane, &qp) - phi(&model, &plane, &qm)) / (2.0 * eps);
                assert!((e.t.jacobian[j] - fd).abs() < 1e-9, "J[{j}] {} vs {fd}", e.t.jacobian[j]);
            }
            // drift = d²Φ(q + s v)/ds² at s = 0.
            let h = 1e-4;
            let at = |s: f64| {
                let qs: Vec<f64> = (0..4).map(|i| q[i] + s * v[i]).collect();
                phi(&model, &plane, &qs)
            };
            let fd2 = (at(h) - 2.0 * at(0.0) + at(-h)) / (h * h);
            assert!((e.t.drift - fd2).abs() < 1e-6, "drift {} vs {fd2}", e.t.drift);
        }
    }
}

#[test]
fn reduced_identities() {
    let model = shipped_arm();
    for (name, plane) in [("shoulder", table()), ("elbow", tilted()), ("wrist_pitch", table())] {
        let part = Partition::new(&model, name).unwrap();
        for (q, v) in Q.iter().zip(V.iter()) {
            let e0 = eval(&model, &plane, &part, q, v);
            let vt = tangent_velocity(&e0.t.jacobian, &part, v);
            let e = eval(&model, &plane, &part, q, &vt);
            let (h, hp, z, m) = (&e.r.h, &e.r.h_pinv, &e.r.z, &e.d.mass_matrix);
            let j = DMatrix::from_row_slice(1, 4, e.t.jacobian.as_slice());
            // J H = 0, Z Jᵀ = I.
            assert!((&j * h).amax() < 1e-14, "J H = {}", &j * h);
            assert!(((z * j.transpose())[(0, 0)] - 1.0).abs() < 1e-12);
            // H = [I; −J2⁻¹J1] in model order.
            for (c, &i1) in part.q1().iter().enumerate() {
                for (c2, &i1b) in part.q1().iter().enumerate() {
                    assert_eq!(h[(i1b, c)], if c == c2 { 1.0 } else { 0.0 });
                }
                assert!((h[(part.q2()[0], c)] + e.t.jacobian[i1] / e.t.jacobian[part.q2()[0]]).abs() < 1e-14);
            }
            // H⁺ = H(HᵀH)⁻¹ is the Moore–Penrose pseudo-inverse transposed: Hᵀ H⁺ = I and
            // equals nalgebra's SVD pseudo-inverse.
            let ht_hp = h.transpose() * hp;
            assert!((&ht_hp - DMatrix::identity(3, 3)).amax() < 1e-12);
            let pinv = h.clone().pseudo_inverse(1e-14).unwrap();
            assert!((pinv.transpose() - hp).amax() < 1e-12);
            // M* = Hᵀ M H; Z = (J M⁻¹ Jᵀ)⁻¹ J M⁻¹ from an independent inverse.
            assert!((&e.r.m_star - h.transpose() * m * h).amax() < 1e-12);
            let minv = m.clone().try_inverse().unwrap();
            let jmj = (&j * &minv * j.transpose())[(0, 0)];
            assert!((z - &j * &minv / jmj).amax() < 1e-10);
            // g* = Hᵀ g, q1'.
            assert!((&e.r.g_star - h.transpose() * &e.d.gravity_torque).amax() < 1e-12);
            for (c, &i1) in part.q1().iter().enumerate() {
                assert_eq!(e.r.qd1[c], vt[i1]);
            }
            // H' q1' by finite differences of H along the motion (q' = H q1').
            let eps = 1e-6;
            let qd1 = &e.r.qd1;
            let hq = |s: f64| {
                let qs: Vec<f64> = (0..4).map(|i| q[i] + s * vt[i]).collect();
                eval(&model, &plane, &part, &qs, &vt).r.h
            };
            let hdot = (hq(eps) - hq(-eps)) / (2.0 * eps);
            assert!((&hdot * qd1 - &e.r.hdot_qd1).amax() < 1e-7 * (1.0 + e.r.hdot_qd1.amax()), "H'q1' {} vs FD {}", &e.r.hdot_qd1, &hdot * qd1);
            // The matrices H' and Cλ: H' vs FD, Cλ q1' = the product computed without C.
            let mut d = e.d.clone();
            let mut r = e.r.clone();
            arm::compute_coriolis_matrix(&model, &mut d, q, &vt);
            arm::compute_c_lambda(&d, &plane, &part, &mut r);
            assert!((&hdot - &r.h_dot).amax() < 1e-7 * (1.0 + r.h_dot.amax()), "H' {} vs FD {}", r.h_dot, hdot);
            let prod = &r.c_lambda * qd1;
            assert!((&prod - &e.r.c_lambda_qd1).amax() < 1e-10 * (1.0 + prod.amax()), "Cλ q1' {} vs {}", prod, e.r.c_lambda_qd1);
        }
    }
}

/// λ = Z(Cλ q1' + g − τ) (eq. 15) against λ from the index-1 DAE solve
/// [M −Jᵀ; J 0][q''; λ] = [τ − bias; −J'q'], and the reduced dynamics
/// M* q1'' + C* q1' + g* = Hᵀ τ with that q''.
#[test]
fn lambda_and_reduced_dynamics_vs_dae_solve() {
    let model = shipped_arm();
    for (name, plane) in [("shoulder", table()), ("elbow", tilted())] {
        let part = Partition::new(&model, name).unwrap();
        for (k, (q, v)) in Q.iter().zip(V.iter()).enumerate() {
            let e0 = eval(&model, &plane, &part, q, v);
            let vt = tangent_velocity(&e0.t.jacobian, &part, v);
            let e = eval(&model, &plane, &part, q, &vt);
            let tau = DVector::from_vec(vec![1.0 + k as f64, -20.0, -3.0 * k as f64, 0.5]);
            let n = 4;
            let mut a = DMatrix::zeros(n + 1, n + 1);
            a.view_mut((0, 0), (n, n)).copy_from(&e.d.mass_matrix);
            for i in 0..n {
                a[(i, n)] = -e.t.jacobian[i];
                a[(n, i)] = e.t.jacobian[i];
            }
            let mut b = DVector::zeros(n + 1);
            b.rows_mut(0, n).copy_from(&(&tau - &e.d.bias));
            b[n] = -e.t.drift;
            let x = a.lu().solve(&b).unwrap();
            let lambda_dae = x[n];
            let qdd = x.rows(0, n).into_owned();
            let lambda_15 = (&e.r.z * (&e.r.c_lambda_qd1 + &e.d.gravity_torque - &tau))[0];
            assert!((lambda_dae - lambda_15).abs() < 1e-9 * (1.0 + lambda_dae.abs()), "λ DAE {lambda_dae} vs eq.15 {lambda_15}");
            let qdd1 = DVector::from_iterator(3, part.q1().iter().map(|&i| qdd[i]));
            let lhs = &e.r.m_star * qdd1 + &e.r.c_star_qd1 + &e.r.g_star;
            let rhs = e.r.h.transpose() * &tau;
            assert!((&lhs - &rhs).amax() < 1e-9, "reduced dynamics {lhs} vs Hᵀτ {rhs}");
            // Decoupling (eq. 16–17): τ = H⁺τ1 + Jᵀτ2 ⇒ λ = θ2 − Z H⁺ τ1 − τ2 with θ2 = Z(Cλq1' + g).
            let tau1 = DVector::from_vec(vec![0.3, -1.0, 2.0]);
            let tau2 = 4.0;
            let tau_d = &e.r.h_pinv * &tau1 + &e.t.jacobian * tau2;
            let l_d = (&e.r.z * (&e.r.c_lambda_qd1 + &e.d.gravity_torque - &tau_d))[0];
            let theta2 = (&e.r.z * (&e.r.c_lambda_qd1 + &e.d.gravity_torque))[0];
            let zh = (&e.r.z * &e.r.h_pinv * &tau1)[0];
            assert!((l_d - (theta2 - zh - tau2)).abs() < 1e-9);
            // and Hᵀτ = HᵀH⁺τ1 = τ1.
            assert!((e.r.h.transpose() * &tau_d - &tau1).amax() < 1e-12);
        }
    }
}

#[test]
fn partition_refuses_singular_joint() {
    let model = shipped_arm();
    let lower: Vec<f64> = model.joint_limits().iter().map(|l| l.lower).collect();
    let upper: Vec<f64> = model.joint_limits().iter().map(|l| l.upper).collect();
    // base_yaw never moves the tool vertically: J2 ≡ 0 on a horizontal plane.
    let p = Partition::new(&model, "base_yaw").unwrap();
    let err = p.check_workspace(&model, &table(), &lower, &upper, 1e-3).unwrap_err();
    assert!(matches!(&err, ConstraintError::SingularPartition { joint, .. } if joint == "base_yaw"));
    assert!(err.to_string().contains("base_yaw"), "{err}");
    // The shoulder over the full joint range passes through J2 = 0 (arm vertical): refused.
    let s = Partition::new(&model, "shoulder").unwrap();
    assert!(s.check_workspace(&model, &table(), &lower, &upper, 1e-3).is_err());
    // On a task-like box (arm reaching forward and down onto a table) the shoulder is fine.
    let lo = [-0.5, 0.2, 0.6, 0.3];
    let hi = [0.5, 0.6, 1.4, 1.2];
    s.check_workspace(&model, &table(), &lo, &hi, 1e-2).unwrap();
    // but not if the threshold exceeds the smallest |J2| on that box.
    assert!(s.check_workspace(&model, &table(), &lo, &hi, 10.0).is_err());
    // Unknown joint, bad boxes.
    assert!(matches!(Partition::new(&model, "nope"), Err(ConstraintError::UnknownJoint(j)) if j == "nope"));
    assert!(matches!(s.check_workspace(&model, &table(), &lo[..3], &hi, 1e-3), Err(ConstraintError::BadWorkspace(_))));
    assert!(s.check_workspace(&model, &table(), &hi, &lo, 1e-3).is_err());
    assert_eq!(s.q2(), &[1]);
    assert_eq!(s.q1(), &[0, 2, 3]);
}

#[test]
fn plane_validation() {
    assert!(Plane::new(Vector3::new(0.0, 0.0, 2.0), 0.0).is_err());
    assert!(Plane::new(Vector3::zeros(), 0.0).is_err());
    assert!(Plane::new(Vector3::new(f64::NAN, 0.0, 1.0), 0.0).is_err());
    assert!(Plane::new(Vector3::z(), f64::INFINITY).is_err());
    let p = Plane::new(Vector3::new(0.0, 0.0, 1.0 + 1e-9), 0.1).unwrap();
    assert!((p.normal.norm() - 1.0).abs() < 1e-15);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]
    /// Random chains, planes and partitions: J H = 0, Z Jᵀ = 1, eq. 15 vs the DAE solve.
    #[test]
    fn random_chain_reduced((spec, (q, v, a)) in chain_spec().prop_filter("n ≥ 2", |s| s.n_moving() >= 2)
            .prop_flat_map(|s| { let n = s.n_moving(); (Just(s), state(n)) }),
        nrm in [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64], pick in 0usize..6) {
        let model = Model::from_urdf_str(&spec.to_urdf(), &spec.tip()).unwrap();
        let n = model.nv();
        let nv = Vector3::from(nrm);
        prop_assume!(nv.norm() > 0.1);
        let plane = Plane::new(nv.normalize(), 0.0).unwrap();
        let name = model.joint_names()[pick % n].clone();
        let part = Partition::new(&model, &name).unwrap();
        let e0 = eval(&model, &plane, &part, &q, &v);
        prop_assume!(e0.t.jacobian[part.q2()[0]].abs() > 0.05);
        let vt = tangent_velocity(&e0.t.jacobian, &part, &v);
        let e = eval(&model, &plane, &part, &q, &vt);
        let j = DMatrix::from_row_slice(1, n, e.t.jacobian.as_slice());
        prop_assert!((&j * &e.r.h).amax() < 1e-12);
        prop_assert!(((&e.r.z * j.transpose())[(0, 0)] - 1.0).abs() < 1e-9);
        let tau = DVector::from_column_slice(&a);
        let mut aa = DMatrix::zeros(n + 1, n + 1);
        aa.view_mut((0, 0), (n, n)).copy_from(&e.d.mass_matrix);
        for i in 0..n { aa[(i, n)] = -e.t.jacobian[i]; aa[(n, i)] = e.t.jacobian[i]; }
        let mut b = DVector::zeros(n + 1);
        b.rows_mut(0, n).copy_from(&(&tau - &e.d.bias));
        b[n] = -e.t.drift;
        let x = aa.lu().solve(&b).unwrap();
        let l15 = (&e.r.z * (&e.r.c_lambda_qd1 + &e.d.gravity_torque - &tau))[0];
        prop_assert!((x[n] - l15).abs() < 1e-7 * (1.0 + x[n].abs()), "λ {} vs {}", x[n], l15);
    }
}
