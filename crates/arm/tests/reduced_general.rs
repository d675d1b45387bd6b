//! The reduced quantities for general m (issue 14, item 2) on the 7-DOF Panda, every surface
//! kind (m = 1) and grooves (m = 2), against independent computations: J H = 0, Z Jᵀ = I,
//! H⁺ = H(HᵀH)⁻¹ = pinv(H)ᵀ, M* = HᵀMH, Z from an explicit inverse, H' and Cλ against finite
//! differences, λ (eq. 15) against the index-1 DAE solve. The partition: refusal by name,
//! the automatic best-conditioned choice.
mod common;

use arm::{
    compute_all_terms, compute_c_lambda, compute_c_lambda_terms, compute_coriolis_matrix, compute_reduced, compute_reduced_terms,
    Constraint, ConstraintError, ConstraintTerms, Data, Model, Partition, Plane, PlaneTerms, Reduced, Surface,
};
use common::*;
use nalgebra::{DMatrix, DVector, Vector3};

struct Eval {
    d: Data,
    t: ConstraintTerms,
    r: Reduced,
}

fn eval(model: &Model, c: &Constraint, part: &Partition, q: &[f64], v: &[f64]) -> Eval {
    let mut d = Data::new(model);
    let mut t = ConstraintTerms::new(model, c);
    let mut r = Reduced::new(model, c.m());
    compute_all_terms(model, &mut d, q, v);
    c.terms(&d, &mut t);
    compute_reduced_terms(model, &d, &t, part, v, &mut r);
    compute_coriolis_matrix(model, &mut d, q, v);
    compute_c_lambda_terms(&d, &t, part, &mut r);
    Eval { d, t, r }
}

/// v = H v1: tangent to every surface (J v = 0).
fn tangent(model: &Model, c: &Constraint, part: &Partition, q: &[f64], v1: &[f64]) -> Vec<f64> {
    let e = eval(model, c, part, q, &vec![0.0; model.nv()]);
    (&e.r.h * DVector::from_column_slice(v1)).as_slice().to_vec()
}

fn constraints() -> Vec<(String, Constraint)> {
    let kinds = every_surface_kind();
    let mut out: Vec<(String, Constraint)> = kinds.iter().map(|(n, s)| (n.to_string(), Constraint::single(s.clone()))).collect();
    let v_groove = Constraint::parse("plane:0,0.6,0.8,0.25;plane:0,-0.6,0.8,0.25").unwrap();
    out.push(("V groove (two planes)".into(), v_groove));
    out.push(("sphere + tilted plane".into(), Constraint::groove(kinds[1].1.clone(), kinds[0].1.clone())));
    out.push(("cylinder + sine height field".into(), Constraint::groove(kinds[3].1.clone(), kinds[6].1.clone())));
    out.push(("torus + bump".into(), Constraint::groove(kinds[8].1.clone(), kinds[7].1.clone())));
    out
}

const T: [[f64; 7]; 4] = [
    [0.5, 0.3, 0.5, 0.4, 0.5, 0.6, 0.5],
    [0.3, 0.6, 0.7, 0.5, 0.2, 0.4, 0.8],
    [0.7, 0.45, 0.2, 0.7, 0.6, 0.3, 0.1],
    [0.55, 0.7, 0.4, 0.25, 0.8, 0.7, 0.6],
];
const V1: [f64; 6] = [0.4, -0.7, 0.5, 1.1, -0.3, 0.8];

#[test]
fn identities_and_eq15_for_m1_and_m2_on_the_panda() {
    let model = panda();
    let n = model.nv();
    let mut checked = [0usize; 3];
    for (name, c) in constraints() {
        let m = c.m();
        for t in T {
            let q = panda_q(&t);
            // The best-conditioned q2 at this state.
            let mut d = Data::new(&model);
            let mut ct = ConstraintTerms::new(&model, &c);
            compute_all_terms(&model, &mut d, &q, &[0.0; 7]);
            c.terms(&d, &mut ct);
            let (part, sigma) = Partition::best_at(&model, &ct).unwrap();
            assert!(sigma > 1e-3, "{name}: σ_min(J2) = {sigma}");
            let v = tangent(&model, &c, &part, &q, &V1[..n - m]);
            let e = eval(&model, &c, &part, &q, &v);
            let (j, h, hp, z, mm) = (&e.t.jacobian, &e.r.h, &e.r.h_pinv, &e.r.z, &e.d.mass_matrix);
            let k = n - m;
            assert!((j * DVector::from_column_slice(&v)).amax() < 1e-12, "{name}: v not tangent");
            assert!((j * h).amax() < 1e-12 * (1.0 + h.amax()), "{name}: J H = {}", j * h);
            assert!((z * j.transpose() - DMatrix::identity(m, m)).amax() < 1e-10, "{name}: Z Jᵀ = {}", z * j.transpose());
            // H = [I; −J2⁻¹J1] on the q1 / q2 rows.
            for cc in 0..k {
                for (c2, &i1b) in part.q1().iter().enumerate() {
                    assert_eq!(h[(i1b, cc)], if cc == c2 { 1.0 } else { 0.0 });
                }
            }
            let j2 = DMatrix::from_fn(m, m, |r, s| j[(r, part.q2()[s])]);
            let j1 = DMatrix::from_fn(m, k, |r, cc| j[(r, part.q1()[cc])]);
            let h2 = -j2.clone().try_inverse().unwrap() * &j1;
            for s in 0..m {
                for cc in 0..k {
                    assert!((h[(part.q2()[s], cc)] - h2[(s, cc)]).abs() < 1e-10 * (1.0 + h2.amax()), "{name}: H q2 rows");
                }
            }
            assert!((&e.r.j2_matrix - &j2).amax() == 0.0);
            // H⁺ = H (HᵀH)⁻¹ (eq. 16) = pinv(H)ᵀ.
            let hp_direct = h * (h.transpose() * h).try_inverse().unwrap();
            assert!((hp - &hp_direct).amax() < 1e-10 * (1.0 + hp.amax()), "{name}: H⁺");
            let pinv = h.clone().pseudo_inverse(1e-14).unwrap();
            assert!((pinv.transpose() - hp).amax() < 1e-10 * (1.0 + hp.amax()), "{name}: pinv(H)ᵀ");
            assert!((h.transpose() * hp - DMatrix::identity(k, k)).amax() < 1e-10);
            // M*, Z, g*.
            assert!((&e.r.m_star - h.transpose() * mm * h).amax() < 1e-11, "{name}: M*");
            let minv = mm.clone().try_inverse().unwrap();
            let jmj = j * &minv * j.transpose();
            let z_direct = jmj.clone().try_inverse().unwrap() * j * &minv;
            assert!((z - &z_direct).amax() < 1e-8 * (1.0 + z_direct.amax()), "{name}: Z {z} vs {z_direct}");
            assert!((&e.r.j_minv_jt_matrix - &jmj).amax() < 1e-10 * (1.0 + jmj.amax()));
            assert!((&e.r.g_star - h.transpose() * &e.d.gravity_torque).amax() < 1e-11);
            // H' q1' and H' by finite differences of H along q' = v; Cλ q1' = the product.
            let eps = 1e-6;
            let hq = |s: f64| {
                let qs: Vec<f64> = (0..n).map(|i| q[i] + s * v[i]).collect();
                eval(&model, &c, &part, &qs, &v).r.h
            };
            let hdot = (hq(eps) - hq(-eps)) / (2.0 * eps);
            let tol = 1e-6 * (1.0 + hdot.amax());
            assert!((&hdot - &e.r.h_dot).amax() < tol, "{name}: H' {} vs FD {}", e.r.h_dot, hdot);
            assert!((&hdot * &e.r.qd1 - &e.r.hdot_qd1).amax() < tol, "{name}: H'q1'");
            let prod = &e.r.c_lambda * &e.r.qd1;
            assert!((&prod - &e.r.c_lambda_qd1).amax() < 1e-9 * (1.0 + prod.amax()), "{name}: Cλ q1' {prod} vs {}", e.r.c_lambda_qd1);
            // λ = Z(Cλ q1' + g − τ) (eq. 15) vs [M −Jᵀ; J 0][q''; λ] = [τ − bias; −J'q'],
            // and M* q1'' + C* q1' + g* = Hᵀ τ with that q''.
            let tau = DVector::from_fn(n, |i, _| 3.0 * (i as f64 * 0.7).sin() - 1.0);
            let mut a = DMatrix::zeros(n + m, n + m);
            a.view_mut((0, 0), (n, n)).copy_from(mm);
            a.view_mut((0, n), (n, m)).copy_from(&(-j.transpose()));
            a.view_mut((n, 0), (m, n)).copy_from(j);
            let mut b = DVector::zeros(n + m);
            b.rows_mut(0, n).copy_from(&(&tau - &e.d.bias));
            b.rows_mut(n, m).copy_from(&(-&e.t.drift));
            let x = a.lu().solve(&b).unwrap();
            let lambda = &e.r.z * (&e.r.c_lambda_qd1 + &e.d.gravity_torque - &tau);
            for r in 0..m {
                assert!((x[n + r] - lambda[r]).abs() < 1e-8 * (1.0 + x[n + r].abs()), "{name}: λ[{r}] DAE {} vs eq.15 {}", x[n + r], lambda[r]);
            }
            let qdd1 = DVector::from_iterator(k, part.q1().iter().map(|&i| x[i]));
            let lhs = &e.r.m_star * qdd1 + &e.r.c_star_qd1 + &e.r.g_star;
            assert!((&lhs - h.transpose() * &tau).amax() < 1e-8 * (1.0 + lhs.amax()), "{name}: reduced dynamics");
            checked[m] += 1;
        }
    }
    assert_eq!(checked, [0, 9 * T.len(), 4 * T.len()]);
}

/// The plane path (Plane, PlaneTerms, compute_reduced, compute_c_lambda) equals the general one.
#[test]
fn plane_api_equals_general_api() {
    let model = panda();
    let plane = Plane::new(Vector3::new(0.2, 0.1, 1.0).normalize(), 0.25).unwrap();
    let c = Constraint::from(plane);
    let part = Partition::new(&model, "panda_joint2").unwrap();
    let q = panda_q(&T[1]);
    let v = tangent(&model, &c, &part, &q, &V1);
    let e = eval(&model, &c, &part, &q, &v);
    let mut d = Data::new(&model);
    compute_all_terms(&model, &mut d, &q, &v);
    let mut pt = PlaneTerms::new(&model);
    plane.terms(&d, &mut pt);
    let mut r = Reduced::new(&model, 1);
    compute_reduced(&model, &d, &pt, &part, &v, &mut r);
    compute_coriolis_matrix(&model, &mut d, &q, &v);
    compute_c_lambda(&d, &plane, &part, &mut r);
    for (a, b) in [(&r.h, &e.r.h), (&r.h_pinv, &e.r.h_pinv), (&r.z, &e.r.z), (&r.m_star, &e.r.m_star), (&r.c_lambda, &e.r.c_lambda), (&r.h_dot, &e.r.h_dot)] {
        assert!((a - b).amax() < 1e-14, "{a} vs {b}");
    }
    assert!((&r.c_lambda_qd1 - &e.r.c_lambda_qd1).amax() < 1e-13);
    assert_eq!(r.j2, e.r.j2);
    assert!((r.minv_jt.clone() - e.r.minv_jt_matrix.column(0)).amax() < 1e-15);
}

/// A task box around the Panda's "ready" pose (±0.25 rad; ±0.4 rad for the wrist joints).
fn task_box(model: &Model) -> (Vec<f64>, Vec<f64>) {
    let ready: [f64; 7] = [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785];
    let half: [f64; 7] = [0.25, 0.25, 0.25, 0.25, 0.4, 0.4, 0.4];
    let lim = model.joint_limits();
    let lo = (0..7).map(|i| (ready[i] - half[i]).max(lim[i].lower)).collect();
    let hi = (0..7).map(|i| (ready[i] + half[i]).min(lim[i].upper)).collect();
    (lo, hi)
}

#[test]
fn partition_refuses_a_base_yaw_on_a_table_by_name() {
    let model = panda();
    let (lo, hi) = task_box(&model);
    let table = Plane::new(Vector3::z(), 0.1).unwrap();
    let p = Partition::new(&model, "panda_joint1").unwrap();
    let e = p.check_workspace(&model, &table, &lo, &hi, 1e-3).unwrap_err();
    assert!(matches!(&e, ConstraintError::SingularPartition { joint, abs_j2, .. } if joint == "panda_joint1" && *abs_j2 < 1e-12), "{e}");
    assert!(e.to_string().contains("panda_joint1"));
    // m = 2: joint 1 in q2 of a groove of two horizontal-ish planes cannot work either.
    let groove = Constraint::parse("plane:0,0.28,0.96,0.1;plane:0.6,0,0.8,0.3").unwrap();
    let p2 = Partition::with_joints(&model, &["panda_joint1", "panda_joint7"]).unwrap();
    let e = p2.check_workspace_for(&model, &groove, &lo, &hi, 1e-3).unwrap_err();
    assert!(e.to_string().contains("panda_joint1, panda_joint7"), "{e}");
}

#[test]
fn automatic_partition_is_the_best_conditioned() {
    let model = panda();
    let (lo, hi) = task_box(&model);
    let table = Constraint::parse("plane:0,0,1,0.1").unwrap();
    let ch = Partition::choose(&model, &table, &lo, &hi, 1e-3).unwrap();
    assert_eq!(ch.candidates.len(), 7);
    assert_eq!(ch.worst_sigma, ch.candidates[0].1);
    assert!(ch.candidates.windows(2).all(|w| w[0].1 >= w[1].1), "ranked best first");
    assert_eq!(ch.partition.q2_joints(), ch.candidates[0].0.as_slice());
    // The base yaw never moves the tool up or down, nor does the last joint (the TCP is on
    // its axis): σ ≈ 0. Joints 3, 5 and 6 pass through J2 = 0 in this box (score 0).
    for (names, s) in &ch.candidates {
        if names[0] == "panda_joint1" || names[0] == "panda_joint7" {
            assert!(*s < 1e-9, "{names:?}: {s}");
        }
    }
    // The choice passes the check it was chosen by; a shoulder-like joint in this pose.
    ch.partition.check_workspace_for(&model, &table, &lo, &hi, ch.worst_sigma * 0.999).unwrap();
    assert_eq!(ch.partition.q2_joints(), ["panda_joint2"], "{:?}", ch.candidates);
    // m = 2: a V groove; 21 candidate pairs.
    let groove = Constraint::parse("plane:0,0.6,0.8,0.25;plane:0,-0.6,0.8,0.25").unwrap();
    let ch2 = Partition::choose(&model, &groove, &lo, &hi, 1e-3).unwrap();
    assert_eq!(ch2.candidates.len(), 21);
    assert_eq!(ch2.partition.m(), 2);
    ch2.partition.check_workspace_for(&model, &groove, &lo, &hi, ch2.worst_sigma * 0.999).unwrap();
    // Nothing reaches an absurd threshold: refused, naming the best candidate.
    let e = Partition::choose(&model, &table, &lo, &hi, 100.0).unwrap_err();
    assert!(matches!(&e, ConstraintError::NoPartition { best, .. } if *best == ch.partition.q2_joints().join(", ")), "{e}");
}

#[test]
fn partition_validation() {
    let model = panda();
    let (lo, hi) = task_box(&model);
    assert!(matches!(Partition::with_joints(&model, &["panda_joint2", "panda_joint2"]), Err(ConstraintError::BadPartition(_))));
    assert!(matches!(Partition::with_joints(&model, &["nope"]), Err(ConstraintError::UnknownJoint(j)) if j == "nope"));
    assert!(Partition::with_joints(&model, &["panda_joint1", "panda_joint2", "panda_joint3"]).is_err());
    assert!(Partition::with_joints(&model, &[]).is_err());
    let table = Constraint::single(Surface::parse("plane:0,0,1,0").unwrap());
    let p2 = Partition::with_joints(&model, &["panda_joint2", "panda_joint4"]).unwrap();
    assert!(matches!(p2.check_workspace_for(&model, &table, &lo, &hi, 1e-3), Err(ConstraintError::BadPartition(_))));
    assert!(matches!(p2.check_workspace_for(&model, &table, &lo[..3], &hi, 1e-3), Err(ConstraintError::BadPartition(_) | ConstraintError::BadWorkspace(_))));
    assert_eq!(p2.q2(), &[1, 3]);
    assert_eq!(p2.q1(), &[0, 2, 4, 5, 6]);
    // Mismatched workspaces give NaN, never a panic.
    let mut r = Reduced::new(&model, 2);
    let d = Data::new(&model);
    let t = ConstraintTerms::new(&model, &table);
    compute_reduced_terms(&model, &d, &t, &p2, &[0.0; 7], &mut r);
    assert!(r.h[(0, 0)].is_nan());
}
