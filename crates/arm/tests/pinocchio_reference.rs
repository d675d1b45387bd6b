//! The model against Pinocchio 4.1 (tests/data/pinocchio_reference.json, arm4.urdf,
//! 50 samples): M, nle, g, RNEA, tool position, linear Jacobian and drift to 1e-12 absolute.
use arm::{compute_all_terms, compute_gravity, crba, nonlinear_effects, rnea, Data, Model};
use serde_json::Value;

const REF_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");
const TOL: f64 = 1e-12;

/// The reference data is part of the repository: missing is a failure, never a skip.
fn load(urdf: &str) -> (Model, Value) {
    let path = format!("{REF_DIR}/pinocchio_reference.json");
    let json = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("reference data {path}: {e}"));
    let model = Model::from_urdf_file(urdf, "tool0").expect("URDF loads");
    (model, serde_json::from_str(&json).expect("valid JSON"))
}

fn vecf(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn check(name: &str, id: u64, got: f64, want: f64, worst: &mut f64) {
    let e = (got - want).abs();
    *worst = worst.max(e);
    assert!(e <= TOL, "sample {id} {name}: got {got:.17e}, Pinocchio {want:.17e} (|err| = {e:e})");
}

#[test]
fn reference_arm4_matches_pinocchio() {
    check_urdf(&format!("{REF_DIR}/arm4.urdf"));
}

/// config/arm4dof.urdf copies arm4.urdf's kinematics and inertia (plus a massless sensor
/// frame between wrist and tool0), so the same oracle applies.
#[test]
fn shipped_arm4dof_matches_pinocchio() {
    check_urdf(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf"));
}

fn check_urdf(urdf: &str) {
    let (model, r) = load(urdf);
    let meta = &r["meta"];
    let names: Vec<String> = meta["joint_names"].as_array().unwrap().iter().map(|s| s.as_str().unwrap().to_string()).collect();
    assert_eq!(model.joint_names(), names.as_slice());
    let g = vecf(&meta["gravity"]);
    assert_eq!(model.gravity().as_slice(), g.as_slice());
    let lower = vecf(&meta["joint_lower"]);
    for (l, want) in model.joint_limits().iter().zip(&lower) {
        assert_eq!(l.lower, *want);
    }
    let mut d = Data::new(&model);
    let mut d2 = Data::new(&model);
    let samples = r["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 50);
    let mut worst = 0.0f64;
    for s in samples {
        let id = s["id"].as_u64().unwrap();
        let (q, v, a) = (vecf(&s["q"]), vecf(&s["v"]), vecf(&s["a"]));
        compute_all_terms(&model, &mut d, &q, &v);
        let n = model.nv();
        let mref = s["M"].as_array().unwrap();
        for i in 0..n {
            let row = vecf(&mref[i]);
            for j in 0..n {
                check("M", id, d.mass_matrix[(i, j)], row[j], &mut worst);
            }
        }
        let (nle, gr, tau) = (vecf(&s["nle"]), vecf(&s["g"]), vecf(&s["tau_rnea"]));
        for i in 0..n {
            check("nle", id, d.bias[i], nle[i], &mut worst);
            check("g", id, d.gravity_torque[i], gr[i], &mut worst);
        }
        let p = vecf(&s["tool0_pos"]);
        let jd = vecf(&s["jdot_v_pos"]);
        let jac = s["jac_pos"].as_array().unwrap();
        for k in 0..3 {
            check("tool0_pos", id, d.tool_position[k], p[k], &mut worst);
            check("jdot_v_pos", id, d.tool_drift[k], jd[k], &mut worst);
            let row = vecf(&jac[k]);
            for j in 0..n {
                check("jac_pos", id, d.tool_jacobian[(k, j)], row[j], &mut worst);
            }
        }
        // The standalone algorithms agree with the combined call and with Pinocchio.
        let t = rnea(&model, &mut d2, &q, &v, &a).clone();
        for i in 0..n {
            check("tau_rnea", id, t[i], tau[i], &mut worst);
        }
        let m = crba(&model, &mut d2, &q).clone();
        assert!((m - &d.mass_matrix).amax() <= TOL);
        let b = nonlinear_effects(&model, &mut d2, &q, &v).clone();
        assert!((b - &d.bias).amax() <= TOL);
        let gg = compute_gravity(&model, &mut d2, &q).clone();
        assert!((gg - &d.gravity_torque).amax() <= TOL);
    }
    eprintln!("worst |err| vs Pinocchio over 50 samples: {worst:e}");
}
