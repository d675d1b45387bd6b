//! Independent checks of the model: finite differences, algebraic identities, random chains.
mod common;

use arm::{compute_all_terms, compute_tool_jacobian, crba, forward_kinematics, link_pose, rnea, Data, JointKind, Model, ModelError};
use common::*;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use proptest::prelude::*;

/// Central finite differences of the tool pose give the Jacobian (linear and angular).
fn check_jacobian_fd(model: &Model, q: &[f64], tol: f64) {
    let n = model.nv();
    let mut d = Data::new(model);
    compute_tool_jacobian(model, &mut d, q);
    let jac = d.tool_jacobian.clone();
    let r0 = d.tool_rotation;
    let eps = 1e-6;
    for j in 0..n {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[j] += eps;
        qm[j] -= eps;
        forward_kinematics(model, &mut d, &qp);
        let (pp, rp) = (d.tool_position, d.tool_rotation);
        forward_kinematics(model, &mut d, &qm);
        let (pm, rm) = (d.tool_position, d.tool_rotation);
        let lin = (pp - pm) / (2.0 * eps);
        let ang = vee(&((rp - rm) / (2.0 * eps) * r0.transpose()));
        for k in 0..3 {
            assert!((jac[(k, j)] - lin[k]).abs() < tol, "linear J[{k},{j}] {} vs FD {}", jac[(k, j)], lin[k]);
            assert!((jac[(k + 3, j)] - ang[k]).abs() < tol, "angular J[{k},{j}] {} vs FD {}", jac[(k + 3, j)], ang[k]);
        }
    }
}

/// J'(q,v)v = d/dε [J(q + ε v) v] at ε = 0 (q'' = 0), by central differences.
fn check_drift_fd(model: &Model, q: &[f64], v: &[f64], tol: f64) {
    let n = model.nv();
    let mut d = Data::new(model);
    compute_all_terms(model, &mut d, q, v);
    let drift = d.tool_drift;
    let eps = 1e-6;
    let qp: Vec<f64> = (0..n).map(|i| q[i] + eps * v[i]).collect();
    let qm: Vec<f64> = (0..n).map(|i| q[i] - eps * v[i]).collect();
    compute_tool_jacobian(model, &mut d, &qp);
    let jp = &d.tool_jacobian * dv(v);
    compute_tool_jacobian(model, &mut d, &qm);
    let jm = &d.tool_jacobian * dv(v);
    let fd = (jp - jm) / (2.0 * eps);
    for k in 0..6 {
        assert!((drift[k] - fd[k]).abs() < tol, "drift[{k}] {} vs FD {}", drift[k], fd[k]);
    }
}

/// vᵀ Ṁ v = 2 vᵀ C(q,v) v (skew-symmetry of Ṁ − 2C), Ṁ by finite differences along v.
fn check_passivity(model: &Model, q: &[f64], v: &[f64], tol: f64) {
    let n = model.nv();
    let mut d = Data::new(model);
    compute_all_terms(model, &mut d, q, v);
    let cv = &d.bias - &d.gravity_torque;
    let eps = 1e-6;
    let qp: Vec<f64> = (0..n).map(|i| q[i] + eps * v[i]).collect();
    let qm: Vec<f64> = (0..n).map(|i| q[i] - eps * v[i]).collect();
    let mp = crba(model, &mut d, &qp).clone();
    let mm = crba(model, &mut d, &qm).clone();
    let mdot = (mp - mm) / (2.0 * eps);
    let vv = dv(v);
    let lhs = vv.dot(&(&mdot * &vv));
    let rhs = 2.0 * vv.dot(&cv);
    assert!((lhs - rhs).abs() < tol * (1.0 + lhs.abs()), "vᵀṀv = {lhs}, 2vᵀCv = {rhs}");
}

/// g(q) = ∂V/∂q with V = −Σ m_i gᵀ c_i (potential energy), by central differences.
fn check_gravity_fd(model: &Model, q: &[f64], tol: f64) {
    let n = model.nv();
    let mut d = Data::new(model);
    compute_all_terms(model, &mut d, q, &vec![0.0; n]);
    let g = d.gravity_torque.clone();
    let eps = 1e-6;
    for j in 0..n {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[j] += eps;
        qm[j] -= eps;
        let fd = (potential(model, &qp) - potential(model, &qm)) / (2.0 * eps);
        assert!((g[j] - fd).abs() < tol, "g[{j}] {} vs dV/dq {}", g[j], fd);
    }
}

/// Potential energy V(q) = −Σ m gᵀ c from forward kinematics of every body COM (no dynamics code).
fn potential(model: &Model, q: &[f64]) -> f64 {
    let mut d = Data::new(model);
    forward_kinematics(model, &mut d, q);
    let g = model.gravity();
    model.body_mass_properties().iter().enumerate().map(|(k, (m, com))| {
        let (p, r) = d.body_pose(k + 1).unwrap();
        -m * g.dot(&(p + r * com))
    }).sum()
}

#[test]
fn shipped_arm_fd_and_identities() {
    let model = shipped_arm();
    let samples: [([f64; 4], [f64; 4]); 4] = [
        ([0.0; 4], [0.3, -0.2, 0.5, 1.0]),
        ([0.4, -0.7, 1.1, -0.5], [1.0, 0.8, -1.2, 2.0]),
        ([-2.0, 1.5, -2.2, 2.0], [-1.5, 1.9, 2.4, -2.9]),
        ([2.9, 0.1, 0.2, -2.1], [0.0, 0.0, 0.0, 3.0]),
    ];
    for (q, v) in samples {
        check_jacobian_fd(&model, &q, 1e-8);
        check_drift_fd(&model, &q, &v, 1e-7);
        check_passivity(&model, &q, &v, 1e-7);
        check_gravity_fd(&model, &q, 1e-7);
    }
}

#[test]
fn mass_matrix_symmetric_positive_definite() {
    let model = shipped_arm();
    let mut d = Data::new(&model);
    for k in 0..50 {
        let t = k as f64 * 0.37;
        let q = [t.sin() * 2.9, (1.3 * t).cos() * 2.0, (0.7 * t).sin() * 2.6, (2.1 * t).cos() * 2.2];
        let m = crba(&model, &mut d, &q).clone();
        assert_eq!(m, m.transpose());
        let e = SymmetricEigen::new(m).eigenvalues;
        assert!(e.min() > 1e-5, "M not PD at {q:?}: {e}");
    }
}

#[test]
fn gravity_is_a_parameter() {
    let base = shipped_arm();
    let q = [0.3, -0.4, 0.9, 0.2];
    let z = [0.0; 4];
    let mut d = Data::new(&base);
    let g1 = rnea(&base, &mut d, &q, &z, &z).clone();
    let m2 = base.clone().with_gravity(Vector3::new(0.0, 0.0, -2.0 * 9.81));
    let g2 = rnea(&m2, &mut d, &q, &z, &z).clone();
    assert!((g2 - 2.0 * &g1).amax() < 1e-12);
    let m0 = base.clone().with_gravity(Vector3::zeros());
    assert!(rnea(&m0, &mut d, &q, &z, &z).amax() < 1e-15);
    // Sideways gravity moves the base yaw joint.
    let ms = base.with_gravity(Vector3::new(0.0, 9.81, 0.0));
    assert!(rnea(&ms, &mut d, &q, &z, &z)[0].abs() > 0.1);
}

#[test]
fn inertia_tensors_physically_valid() {
    let model = shipped_arm();
    for (m, _) in model.body_mass_properties() {
        assert!(m > 0.0);
    }
    for i in model.body_rotational_inertias() {
        let e = SymmetricEigen::new(i).eigenvalues;
        assert!(e.min() > 0.0);
        let (a, b, c) = (e[0], e[1], e[2]);
        assert!(a <= b + c && b <= a + c && c <= a + b, "triangle inequality fails: {e}");
    }
    assert_eq!(model.nv(), 4);
    assert_eq!(model.joint_names(), ["base_yaw", "shoulder", "elbow", "wrist_pitch"]);
    for l in model.joint_limits() {
        assert!(l.lower < l.upper && l.effort > 0.0 && l.velocity > 0.0);
    }
}

#[test]
fn sensor_frame_pose() {
    let model = shipped_arm();
    let mut d = Data::new(&model);
    let q = [0.2, -0.3, 0.5, 0.4];
    forward_kinematics(&model, &mut d, &q);
    let (p, r) = link_pose(&model, &d, model.link_id("ft_sensor").unwrap());
    // 2 cm behind tool0 along the tool x axis; sensor z = tool x.
    let tool_x = d.tool_rotation.column(0).into_owned();
    assert!((p + tool_x * 0.02 - d.tool_position).norm() < 1e-14);
    assert!((r.column(2) - tool_x).norm() < 1e-14);
    let (pt, rt) = link_pose(&model, &d, model.link_id("tool0").unwrap());
    assert!((pt - d.tool_position).norm() < 1e-15 && (rt - d.tool_rotation).norm() < 1e-15);
}

const TWO_LINK: &str = r#"<robot name="t">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.2 0 0"/><mass value="2"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  JOINT2
</robot>"#;

fn err(xml: &str, tool: &str) -> ModelError {
    Model::from_urdf_str(xml, tool).expect_err("must be refused")
}

#[test]
fn rejects_bad_urdf() {
    let floating = TWO_LINK.replace("JOINT2", r#"<joint name="free" type="floating"><parent link="a"/><child link="b"/></joint>"#);
    let e = err(&floating, "b");
    assert!(matches!(&e, ModelError::UnsupportedJoint { joint, .. } if joint == "free"), "{e}");
    assert!(e.to_string().contains("floating"));
    let planar = TWO_LINK.replace("JOINT2", r#"<joint name="pl" type="planar"><parent link="a"/><child link="b"/></joint>"#);
    assert!(matches!(err(&planar, "b"), ModelError::UnsupportedJoint { joint, .. } if joint == "pl"));
    let ok = TWO_LINK.replace("JOINT2", r#"<joint name="j2" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 2"/></joint>"#);
    let m = Model::from_urdf_str(&ok, "b").unwrap();
    assert_eq!(m.nv(), 2);
    assert_eq!(m.joint_limits()[1].lower, f64::NEG_INFINITY);
    assert!(matches!(err(&ok, "nope"), ModelError::UnknownToolLink(l) if l == "nope"));
    // Two moving joints on the same parent: a tree. The chain to the tool keeps j2, the
    // branch j1 is locked at 0 (tests/urdf_trees.rs covers trees in depth).
    let branch = TWO_LINK.replace(
        "JOINT2",
        r#"<joint name="j2" type="revolute"><parent link="base"/><child link="b"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
    );
    let m = Model::from_urdf_str(&branch, "b").unwrap();
    assert_eq!(m.joint_names(), ["j2"]);
    assert_eq!(m.locked_joints().len(), 1);
    assert_eq!((m.locked_joints()[0].name.as_str(), m.locked_joints()[0].position), ("j1", 0.0));
    // Zero axis.
    let zero = TWO_LINK.replace("JOINT2", r#"<joint name="j2" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#);
    assert!(matches!(err(&zero, "b"), ModelError::BadAxis(j) if j == "j2"));
    // Not XML.
    assert!(matches!(err("<robot", "b"), ModelError::Parse(_)));
    // Unreadable file.
    assert!(matches!(Model::from_urdf_file("/nonexistent/x.urdf", "b"), Err(ModelError::Io { .. })));
    // Fixed side branch is fine (merged).
    let side = TWO_LINK.replace(
        "JOINT2",
        r#"<joint name="j2" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <link name="cam"><inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
        <joint name="camj" type="fixed"><parent link="a"/><child link="cam"/><origin xyz="0 0.1 0"/></joint>"#,
    );
    // As the tool, cam makes j2 an off-chain joint (locked); with tool b, cam is carried by
    // body a, and j2 does not move it.
    let m = Model::from_urdf_str(&side, "cam").unwrap();
    assert_eq!(m.joint_names(), ["j1"]);
    let m = Model::from_urdf_str(&side, "b").unwrap();
    assert_eq!(m.nv(), 2);
    let mut d = Data::new(&m);
    let cam = m.link_id("cam").unwrap();
    forward_kinematics(&m, &mut d, &[0.3, 0.0]);
    let p0 = link_pose(&m, &d, cam).0;
    forward_kinematics(&m, &mut d, &[0.3, 1.0]);
    assert_eq!(link_pose(&m, &d, cam).0, p0);
}

/// A link split in two by a fixed joint has the same dynamics as the single merged link, and
/// with_tool_payload equals a payload link attached by a fixed joint in the URDF.
#[test]
fn fixed_joint_merging_and_payload() {
    let whole = shipped_arm();
    let payload_xml = std::fs::read_to_string(CONFIG_ARM).unwrap().replace(
        "</robot>",
        r#"<link name="payload"><inertial><origin xyz="0.01 0.02 0.03" rpy="0.3 -0.2 0.1"/><mass value="0.7"/>
        <inertia ixx="0.002" ixy="0.0001" ixz="0" iyy="0.003" iyz="0.0002" izz="0.004"/></inertial></link>
        <joint name="payload_fixed" type="fixed"><parent link="tool0"/><child link="payload"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
        </robot>"#,
    );
    let with_link = Model::from_urdf_str(&payload_xml, "tool0").unwrap();
    let r = *nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 0.1).matrix();
    let i_local = Matrix3::new(0.002, 0.0001, 0.0, 0.0001, 0.003, 0.0002, 0.0, 0.0002, 0.004);
    let with_api = whole.with_tool_payload(0.7, Vector3::new(0.01, 0.02, 0.03), r * i_local * r.transpose());
    let (q, v, a) = ([0.3, -0.5, 0.8, 0.4], [0.5, -1.0, 1.5, 2.0], [1.0, 2.0, -1.0, 0.5]);
    let mut d1 = Data::new(&with_link);
    let mut d2 = Data::new(&with_api);
    let mut d0 = Data::new(&whole);
    let t1 = rnea(&with_link, &mut d1, &q, &v, &a).clone();
    let t2 = rnea(&with_api, &mut d2, &q, &v, &a).clone();
    let t0 = rnea(&whole, &mut d0, &q, &v, &a).clone();
    assert!((&t1 - &t2).amax() < 1e-12, "{t1} vs {t2}");
    assert!((&t1 - &t0).amax() > 0.1);
    // Mass scaling: M and g scale linearly when mass and inertia scale together.
    let s = whole.with_mass_scale(1.3, 1.3);
    let m0 = crba(&whole, &mut d0, &q).clone();
    let ms = crba(&s, &mut d0, &q).clone();
    assert!((ms - m0 * 1.3).amax() < 1e-12);
}

#[test]
fn prismatic_joint_analytic() {
    // A vertical prismatic joint carrying a point-ish mass: M = m, g = m·9.81, J = axis.
    let xml = r#"<robot name="p"><link name="base"/>
      <link name="slider"><inertial><origin xyz="0.1 0 0"/><mass value="2.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
      <joint name="lift" type="prismatic"><parent link="base"/><child link="slider"/><origin xyz="0 0 0.2"/><axis xyz="0 0 3"/><limit lower="0" upper="1" effort="100" velocity="1"/></joint>
    </robot>"#;
    let m = Model::from_urdf_str(xml, "slider").unwrap();
    assert_eq!(m.joint_kind(0), Some(JointKind::Prismatic));
    let mut d = Data::new(&m);
    compute_all_terms(&m, &mut d, &[0.3], &[0.7]);
    assert!((d.mass_matrix[(0, 0)] - 2.5).abs() < 1e-14);
    assert!((d.gravity_torque[0] - 2.5 * 9.81).abs() < 1e-12);
    assert!((d.bias[0] - 2.5 * 9.81).abs() < 1e-12);
    assert!((d.tool_position - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-15);
    assert_eq!(d.tool_jacobian.column(0).as_slice(), &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    assert!(d.tool_drift.amax() == 0.0);
}

#[test]
fn pendulum_analytic() {
    // Single revolute pendulum about y, COM at distance l along x: M = I_yy + m l², g = m g l cos q.
    let xml = r#"<robot name="p"><link name="base"/>
      <link name="bob"><inertial><origin xyz="0.5 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.02"/></inertial></link>
      <joint name="hinge" type="continuous"><parent link="base"/><child link="bob"/><axis xyz="0 -1 0"/></joint>
      <link name="tip"/><joint name="tipj" type="fixed"><parent link="bob"/><child link="tip"/><origin xyz="1 0 0"/></joint>
    </robot>"#;
    let m = Model::from_urdf_str(xml, "tip").unwrap();
    let mut d = Data::new(&m);
    let (q, v) = (0.4f64, 1.3f64);
    compute_all_terms(&m, &mut d, &[q], &[v]);
    assert!((d.mass_matrix[(0, 0)] - (0.03 + 2.0 * 0.25)).abs() < 1e-14);
    // axis −y: positive q lifts the bob (x→z), torque to hold = m g l cos q.
    assert!((d.gravity_torque[0] - 2.0 * 9.81 * 0.5 * q.cos()).abs() < 1e-12);
    assert!((d.bias[0] - d.gravity_torque[0]).abs() < 1e-12, "no Coriolis for one joint");
    let p = Vector3::new(q.cos(), 0.0, q.sin());
    assert!((d.tool_position - p).norm() < 1e-14);
    // Centripetal acceleration of the tip: −v² p.
    let drift = Vector3::new(d.tool_drift[0], d.tool_drift[1], d.tool_drift[2]);
    assert!((drift + p * v * v).norm() < 1e-13);
}

#[test]
fn wrong_lengths_give_nan_not_panic() {
    let model = shipped_arm();
    let mut d = Data::new(&model);
    compute_all_terms(&model, &mut d, &[0.0; 3], &[0.0; 4]);
    assert!(d.mass_matrix[(0, 0)].is_nan() && d.bias[0].is_nan() && d.tool_position.x.is_nan());
    let t = rnea(&model, &mut d, &[0.0; 4], &[0.0; 4], &[0.0; 5]);
    assert!(t[0].is_nan());
}

fn rnea_matches_crba_plus_bias(model: &Model, q: &[f64], v: &[f64], a: &[f64]) -> Result<(), TestCaseError> {
    let mut d = Data::new(model);
    compute_all_terms(model, &mut d, q, v);
    let expect = &d.mass_matrix * dv(a) + &d.bias;
    let m = d.mass_matrix.clone();
    let tau = rnea(model, &mut d, q, v, a).clone();
    let scale = 1.0 + expect.amax();
    prop_assert!((&tau - &expect).amax() < 1e-10 * scale, "rnea {} vs M a + b {}", tau, expect);
    prop_assert!((&m - m.transpose()).amax() < 1e-14 * (1.0 + m.amax()));
    let e = SymmetricEigen::new(m).eigenvalues;
    prop_assert!(e.min() > 0.0, "M not PD: {}", e);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    #[test]
    fn random_chains((spec, (q, v, a)) in chain_spec().prop_flat_map(|s| { let n = s.n_moving(); (Just(s), state(n)) })) {
        let xml = spec.to_urdf();
        let model = Model::from_urdf_str(&xml, &spec.tip()).unwrap();
        prop_assert_eq!(model.nv(), spec.n_moving());
        rnea_matches_crba_plus_bias(&model, &q, &v, &a)?;
        check_jacobian_fd(&model, &q, 1e-7);
        check_drift_fd(&model, &q, &v, 1e-6);
        check_passivity(&model, &q, &v, 1e-6);
        check_gravity_fd(&model, &q, 1e-6);
    }

    /// Kinetic energy ½ vᵀ M v from the mass matrix equals the sum over bodies of
    /// ½ m |v_com|² + ½ ωᵀ I ω, with body velocities from finite differences of poses.
    #[test]
    fn kinetic_energy_random_chains((spec, (q, v, _a)) in chain_spec().prop_flat_map(|s| { let n = s.n_moving(); (Just(s), state(n)) })) {
        let model = Model::from_urdf_str(&spec.to_urdf(), &spec.tip()).unwrap();
        let mut d = Data::new(&model);
        let m = crba(&model, &mut d, &q).clone();
        let vv = dv(&v);
        let t_m = 0.5 * vv.dot(&(&m * &vv));
        let eps = 1e-6;
        let n = model.nv();
        let qp: Vec<f64> = (0..n).map(|i| q[i] + eps * v[i]).collect();
        let qm: Vec<f64> = (0..n).map(|i| q[i] - eps * v[i]).collect();
        let mut dp = Data::new(&model);
        let mut dm = Data::new(&model);
        forward_kinematics(&model, &mut dp, &qp);
        forward_kinematics(&model, &mut dm, &qm);
        forward_kinematics(&model, &mut d, &q);
        let mut t_b = 0.0;
        for (k, ((mass, com), ic)) in model.body_mass_properties().into_iter().zip(model.body_rotational_inertias()).enumerate() {
            let (pp, rp) = dp.body_pose(k + 1).unwrap();
            let (pm, rm) = dm.body_pose(k + 1).unwrap();
            let (_, r) = d.body_pose(k + 1).unwrap();
            let vc = ((pp + rp * com) - (pm + rm * com)) / (2.0 * eps);
            let w = vee(&((rp - rm) / (2.0 * eps) * r.transpose()));
            let iw: Matrix3<f64> = r * ic * r.transpose();
            t_b += 0.5 * mass * vc.norm_squared() + 0.5 * w.dot(&(iw * w));
        }
        prop_assert!((t_m - t_b).abs() < 1e-6 * (1.0 + t_m), "½vᵀMv = {} vs Σ body energies {}", t_m, t_b);
    }
}

/// The Coriolis matrix: C v = bias − g, Ṁ − 2C skew-symmetric (Ṁ by finite differences along
/// v), and the tool J' against finite differences; random chains.
fn check_coriolis(model: &Model, q: &[f64], v: &[f64]) -> Result<(), TestCaseError> {
    let n = model.nv();
    let mut d = Data::new(model);
    compute_all_terms(model, &mut d, q, v);
    let cv = &d.bias - &d.gravity_torque;
    let drift = d.tool_drift;
    arm::compute_coriolis_matrix(model, &mut d, q, v);
    let c = d.coriolis.clone();
    let scale = 1.0 + c.amax();
    prop_assert!((&c * dv(v) - &cv).amax() < 1e-10 * scale, "C v {} vs bias − g {}", &c * dv(v), cv);
    prop_assert!((&d.tool_jacobian_dot * dv(v) - drift).amax() < 1e-10 * (1.0 + drift.amax()));
    let jdot = d.tool_jacobian_dot.clone();
    let eps = 1e-6;
    let qp: Vec<f64> = (0..n).map(|i| q[i] + eps * v[i]).collect();
    let qm: Vec<f64> = (0..n).map(|i| q[i] - eps * v[i]).collect();
    let mp = crba(model, &mut d, &qp).clone();
    let mm = crba(model, &mut d, &qm).clone();
    let mdot = (mp - mm) / (2.0 * eps);
    let s = &mdot - 2.0 * &c;
    prop_assert!((&s + s.transpose()).amax() < 1e-6 * scale, "Ṁ − 2C not skew: {}", s);
    compute_tool_jacobian(model, &mut d, &qp);
    let jp = d.tool_jacobian.clone();
    compute_tool_jacobian(model, &mut d, &qm);
    let fd = (jp - &d.tool_jacobian) / (2.0 * eps);
    prop_assert!((fd - jdot).amax() < 1e-6, "J' vs FD");
    Ok(())
}

#[test]
fn coriolis_matrix_shipped_arm() {
    let model = shipped_arm();
    check_coriolis(&model, &[0.4, -0.7, 1.1, -0.5], &[1.0, 0.8, -1.2, 2.0]).unwrap();
    check_coriolis(&model, &[-2.0, 1.5, -2.2, 2.0], &[-1.5, 1.9, 2.4, -2.9]).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]
    #[test]
    fn coriolis_matrix_random_chains((spec, (q, v, _a)) in chain_spec().prop_flat_map(|s| { let n = s.n_moving(); (Just(s), state(n)) })) {
        let model = Model::from_urdf_str(&spec.to_urdf(), &spec.tip()).unwrap();
        check_coriolis(&model, &q, &v)?;
    }
}
