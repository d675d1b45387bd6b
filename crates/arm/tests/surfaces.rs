//! Smooth surfaces (issue 14, item 3) against finite differences, on every kind: φ's gradient
//! and Hessian at random points, and on the 7-DOF Panda the constraint Jacobian J = ∂Φ/∂q
//! and the drift J'(q,v)v = d²Φ(q + s v)/ds² at s = 0 (property tests). Spec parsing.
mod common;

use arm::{compute_all_terms, compute_tool_jacobian, forward_kinematics, Constraint, ConstraintTerms, Data, Model, Plane, PlaneTerms, Surface};
use common::*;
use nalgebra::{DVector, Vector3};
use proptest::prelude::*;

/// Central differences of φ give ∇φ; of the analytic ∇φ give ∇²φ (symmetric).
fn check_surface_fd(name: &str, s: &Surface, p: &Vector3<f64>) -> Result<(), TestCaseError> {
    let sp = s.eval(p);
    prop_assume!(sp.phi.is_finite() && sp.gradient.iter().all(|x| x.is_finite()));
    let eps = 1e-6;
    for a in 0..3 {
        let mut pp = *p;
        let mut pm = *p;
        pp[a] += eps;
        pm[a] -= eps;
        let (ep, em) = (s.eval(&pp), s.eval(&pm));
        let g = (ep.phi - em.phi) / (2.0 * eps);
        let scale = 1.0 + sp.gradient.amax();
        prop_assert!((g - sp.gradient[a]).abs() < 1e-7 * scale, "{name}: ∇φ[{a}] {} vs FD {g}", sp.gradient[a]);
        let hcol = (ep.gradient - em.gradient) / (2.0 * eps);
        let hs = 1.0 + sp.hessian.amax();
        for b in 0..3 {
            prop_assert!((hcol[b] - sp.hessian[(b, a)]).abs() < 1e-6 * hs, "{name}: ∇²φ[{b},{a}] {} vs FD {}", sp.hessian[(b, a)], hcol[b]);
        }
    }
    prop_assert!((sp.hessian - sp.hessian.transpose()).amax() < 1e-12 * (1.0 + sp.hessian.amax()), "{name}: Hessian not symmetric");
    Ok(())
}

fn phi_of_q(model: &Model, s: &Surface, q: &[f64]) -> f64 {
    let mut d = Data::new(model);
    forward_kinematics(model, &mut d, q);
    s.eval(&d.tool_position).phi
}

/// J vs central differences of Φ(q); drift vs the second difference of Φ(q + s v) and vs the
/// first difference of J(q + s v)·v.
fn check_constraint_fd(model: &Model, name: &str, s: &Surface, q: &[f64], v: &[f64]) -> Result<(), TestCaseError> {
    let n = model.nv();
    let c = Constraint::single(s.clone());
    let mut d = Data::new(model);
    let mut t = ConstraintTerms::new(model, &c);
    compute_all_terms(model, &mut d, q, v);
    c.terms(&d, &mut t);
    prop_assume!(t.phi[0].is_finite() && t.jacobian.iter().all(|x| x.is_finite()));
    prop_assert!((t.phi[0] - phi_of_q(model, s, q)).abs() < 1e-15);
    let eps = 1e-6;
    let jscale = 1.0 + t.jacobian.amax();
    for j in 0..n {
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        qp[j] += eps;
        qm[j] -= eps;
        let fd = (phi_of_q(model, s, &qp) - phi_of_q(model, s, &qm)) / (2.0 * eps);
        prop_assert!((t.jacobian[(0, j)] - fd).abs() < 1e-7 * jscale, "{name}: J[{j}] {} vs FD {fd}", t.jacobian[(0, j)]);
    }
    let at = |h: f64| {
        let qs: Vec<f64> = (0..n).map(|i| q[i] + h * v[i]).collect();
        qs
    };
    let h = 1e-4;
    let fd2 = (phi_of_q(model, s, &at(h)) - 2.0 * t.phi[0] + phi_of_q(model, s, &at(-h))) / (h * h);
    let dscale = 1.0 + t.drift[0].abs();
    prop_assert!((t.drift[0] - fd2).abs() < 1e-4 * dscale, "{name}: drift {} vs d²Φ/ds² {fd2}", t.drift[0]);
    let jv = |qs: &[f64]| {
        let mut dd = Data::new(model);
        let mut tt = ConstraintTerms::new(model, &c);
        compute_tool_jacobian(model, &mut dd, qs);
        c.terms(&dd, &mut tt);
        (&tt.jacobian * DVector::from_column_slice(v))[0]
    };
    let fd1 = (jv(&at(eps)) - jv(&at(-eps))) / (2.0 * eps);
    prop_assert!((t.drift[0] - fd1).abs() < 1e-6 * dscale, "{name}: drift {} vs d(Jv)/ds {fd1}", t.drift[0]);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    #[test]
    fn surface_gradient_and_hessian_vs_fd(p in [-0.2..1.0f64, -0.6..0.6f64, -0.2..0.9f64]) {
        let p = Vector3::from(p);
        for (name, s) in every_surface_kind() {
            check_surface_fd(name, &s, &p)?;
        }
    }

    #[test]
    fn constraint_jacobian_and_drift_vs_fd_on_the_panda(
        t in proptest::collection::vec(0.05..0.95f64, 7),
        v in proptest::collection::vec(-1.5..1.5f64, 7),
    ) {
        let model = panda();
        let q = panda_q(&t);
        for (name, s) in every_surface_kind() {
            check_constraint_fd(&model, name, &s, &q, &v)?;
        }
    }

    /// Random chains (1–6 joints, prismatic, continuous, fixed, random origins and axes).
    #[test]
    fn constraint_terms_vs_fd_on_random_chains((spec, (q, v, _a)) in chain_spec().prop_flat_map(|s| { let n = s.n_moving(); (Just(s), state(n)) })) {
        let model = Model::from_urdf_str(&spec.to_urdf(), &spec.tip()).unwrap();
        for (name, s) in every_surface_kind() {
            check_constraint_fd(&model, name, &s, &q, &v)?;
        }
    }
}

/// The plane as a `Surface` gives exactly the terms of `Plane::terms` (the API hybrid, sim and
/// node use), and a groove stacks the two surfaces' rows.
#[test]
fn plane_surface_equals_plane_terms_and_groove_stacks_rows() {
    let model = panda();
    let plane = Plane::new(Vector3::new(0.1, 0.2, 1.0).normalize(), 0.3).unwrap();
    let q = panda_q(&[0.3, 0.6, 0.5, 0.7, 0.4, 0.5, 0.2]);
    let v = [0.3, -0.5, 0.8, 0.2, -1.0, 0.6, 0.4];
    let mut d = Data::new(&model);
    compute_all_terms(&model, &mut d, &q, &v);
    let mut pt = PlaneTerms::new(&model);
    plane.terms(&d, &mut pt);
    let c = Constraint::from(plane);
    let mut t = ConstraintTerms::new(&model, &c);
    c.terms(&d, &mut t);
    assert_eq!(t.phi[0], pt.phi);
    assert!((t.drift[0] - pt.drift).abs() < 1e-15);
    for j in 0..7 {
        assert_eq!(t.jacobian[(0, j)], pt.jacobian[j]);
    }
    let kinds = every_surface_kind();
    let g = Constraint::groove(kinds[1].1.clone(), kinds[3].1.clone());
    let mut tg = ConstraintTerms::new(&model, &g);
    g.terms(&d, &mut tg);
    for (row, s) in [(0, &kinds[1].1), (1, &kinds[3].1)] {
        let c1 = Constraint::single(s.clone());
        let mut t1 = ConstraintTerms::new(&model, &c1);
        c1.terms(&d, &mut t1);
        assert_eq!(tg.phi[row], t1.phi[0]);
        assert_eq!(tg.drift[row], t1.drift[0]);
        assert_eq!(tg.jacobian.row(row), t1.jacobian.row(0));
    }
    // Terms sized for another m give NaN, no panic.
    let mut wrong = ConstraintTerms::new(&model, &c);
    g.terms(&d, &mut wrong);
    assert!(wrong.phi[0].is_nan());
}

#[test]
fn sign_convention_positive_on_the_arms_side() {
    let p_out = Vector3::new(0.5, 0.0, 0.5);
    let cases = [
        ("plane:0,0,1,0.1", 0.4),
        ("sphere:0.5,0,0,0.3", 0.2),
        ("sphere_inside:0.5,0,0,0.8", 0.3),
        ("cylinder:0.5,-1,0,0,1,0,0.3", 0.2),
        ("cylinder_inside:0.5,-1,0,0,1,0,0.8", 0.3),
        ("sine:0.1,0.0,3,4", 0.4),
        ("bump:0.1,0.2,0.5,0,0.1", 0.2),
        ("quadric:0,0,0,0,0,0,0,0,1,-0.1", 0.4),
    ];
    for (spec, want) in cases {
        let s = Surface::parse(spec).unwrap_or_else(|e| panic!("{spec}: {e}"));
        let sp = s.eval(&p_out);
        assert!((sp.phi - want).abs() < 1e-12, "{spec}: φ = {} want {want}", sp.phi);
        // ∇φ points toward the arm's side: stepping along it increases φ.
        assert!(s.eval(&(p_out + sp.gradient * 1e-3)).phi > sp.phi, "{spec}");
    }
    let groove = Constraint::parse("plane:0,0.6,0.8,0.1; plane:0,-0.6,0.8,0.1").unwrap();
    assert_eq!(groove.m(), 2);
}

#[test]
fn bad_surface_specs_are_refused_with_a_message() {
    for (spec, word) in [
        ("plane:0,0,2,0", "unit"),
        ("plane:0,0,1", "4 values"),
        ("sphere:0,0,0,-1", "radius"),
        ("sphere:0,0,0,nan", "finite"),
        ("cylinder:0,0,0,0,0,0,0.1", "axis"),
        ("quadric:0,0,0,0,0,0,0,0,0,1", "no surface"),
        ("bump:0,1,0,0,0", "sigma"),
        ("torus:1,2", "unknown surface kind"),
        ("plane", "KIND"),
    ] {
        let e = Surface::parse(spec).expect_err(spec).to_string();
        assert!(e.contains(word) && e.contains(spec), "{spec}: {e}");
    }
    assert!(Constraint::parse("plane:0,0,1,0;plane:0,1,0,0;plane:1,0,0,0").is_err());
    assert!(Constraint::new(vec![]).is_err());
}
