//! Trees, locked joints and mimic joints (issue 14, item 1): the chain from the root to the
//! tool frame is kept, joints off it are locked; a locked joint equals the fixed joint at
//! that position (an oracle independent of the locking code); every refusal names the joint
//! and none panics.
use arm::{compute_all_terms, link_pose, Data, Model, ModelError, ModelOptions};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn link(name: &str, mass: f64, com: &str) -> String {
    format!(
        r#"<link name="{name}"><inertial><origin xyz="{com}" rpy="0.1 -0.2 0.3"/><mass value="{mass}"/>
        <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.025"/></inertial></link>"#
    )
}

fn joint(name: &str, kind: &str, parent: &str, child: &str, xyz: &str, rpy: &str, axis: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
        <origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/><limit lower="-2" upper="2" effort="10" velocity="2"/>{extra}</joint>"#
    )
}

/// base → a → b → tool (j1, j2 revolute, tool fixed); a side branch on `a`:
/// a → s1 (SIDE joint `side`) → s2 (`side2`, a mimic of `side` when MIMIC is set).
fn tree(side_kind: &str, side_rpy: &str, side_xyz: &str, mimic: &str) -> String {
    let mut s = String::from("<robot name=\"tree\">\n<link name=\"base\"/>\n");
    for (n, m, c) in [("a", 2.0, "0.1 0 0.05"), ("b", 1.5, "0.05 0.02 0"), ("tool", 0.2, "0 0 0.01"), ("s1", 0.7, "0.02 0.03 0.04"), ("s2", 0.4, "0 0.05 0")] {
        s += &link(n, m, c);
    }
    s += &joint("j1", "revolute", "base", "a", "0 0 0.3", "0 0 0", "0 0 1", "");
    s += &joint("j2", "revolute", "a", "b", "0.4 0 0", "0.3 0 0", "0 1 0", "");
    s += &joint("tool_joint", "fixed", "b", "tool", "0.3 0 0", "0 0 0", "1 0 0", "");
    s += &joint("side", side_kind, "a", "s1", side_xyz, side_rpy, "0 0 1", "");
    s += &joint("side2", "prismatic", "s1", "s2", "0 0.1 0", "0 0 0", "0 1 0", mimic);
    s + "</robot>\n"
}

fn eval(m: &Model, q: &[f64], v: &[f64]) -> Data {
    let mut d = Data::new(m);
    compute_all_terms(m, &mut d, q, v);
    d
}

fn assert_same(a: &Model, b: &Model) {
    for (q, v) in [([0.3, -0.7], [1.0, -0.5]), ([-1.2, 0.4], [-2.0, 1.5])] {
        let (da, db) = (eval(a, &q, &v), eval(b, &q, &v));
        assert!((&da.mass_matrix - &db.mass_matrix).amax() < 1e-13, "M differs");
        assert!((&da.bias - &db.bias).amax() < 1e-12, "bias differs");
        assert!((da.tool_position - db.tool_position).amax() < 1e-15);
        let (pa, _) = link_pose(a, &da, a.link_id("s2").unwrap());
        let (pb, _) = link_pose(b, &db, b.link_id("s2").unwrap());
        assert!((pa - pb).amax() < 1e-14, "locked link frame differs: {pa} vs {pb}");
    }
}

#[test]
fn locked_joints_equal_fixed_joints_at_that_position() {
    // Revolute branch about z (identity origin rotation): locked at θ = fixed joint rpy (0 0 θ).
    // Its child prismatic joint along y locked at x = fixed joint origin shifted by x along y.
    let locked = Model::from_urdf_str_with(
        &tree("revolute", "0 0 0", "0.1 0.2 0", ""),
        &ModelOptions::new("tool").lock("side", 0.7).lock("side2", 0.03),
    )
    .unwrap();
    assert_eq!(locked.joint_names(), ["j1", "j2"]);
    let l: Vec<(&str, f64)> = locked.locked_joints().iter().map(|l| (l.name.as_str(), l.position)).collect();
    assert_eq!(l, [("side", 0.7), ("side2", 0.03)]);
    let fixed = Model::from_urdf_str(
        &tree("fixed", "0 0 0.7", "0.1 0.2 0", "").replace(
            r#"type="prismatic"><parent link="s1"/><child link="s2"/>
        <origin xyz="0 0.1 0""#,
            r#"type="fixed"><parent link="s1"/><child link="s2"/>
        <origin xyz="0 0.13 0""#,
        ),
        "tool",
    )
    .unwrap();
    assert!(fixed.locked_joints().is_empty());
    assert_same(&locked, &fixed);
    // The lock matters: at another position the dynamics differ.
    let other = Model::from_urdf_str_with(&tree("revolute", "0 0 0", "0.1 0.2 0", ""), &ModelOptions::new("tool").lock("side", -0.4)).unwrap();
    assert!((eval(&other, &[0.3, -0.7], &[0.0; 2]).mass_matrix - eval(&locked, &[0.3, -0.7], &[0.0; 2]).mass_matrix).amax() > 1e-4);
}

#[test]
fn locked_mimic_follows_its_leader() {
    // side2 mimics side: x = −2·θ + 0.1, θ = 0.3 → −0.5 (outside side2's limits would be
    // refused only for a configured value; derived values are taken as they are).
    let xml = tree("prismatic", "0 0 0", "0 0 0", r#"<mimic joint="side" multiplier="-2" offset="0.1"/>"#);
    let m = Model::from_urdf_str_with(&xml, &ModelOptions::new("tool").lock("side", 0.3)).unwrap();
    let s2 = m.locked_joints().iter().find(|l| l.name == "side2").unwrap();
    assert!((s2.position - (-0.5)).abs() < 1e-15, "{}", s2.position);
    assert_eq!(s2.mimics.as_deref(), Some("side"));
    // Configured explicitly, the mimic takes the configured value.
    let m2 = Model::from_urdf_str_with(&xml, &ModelOptions::new("tool").lock("side", 0.3).lock("side2", 0.05)).unwrap();
    let s2 = m2.locked_joints().iter().find(|l| l.name == "side2").unwrap();
    assert_eq!((s2.position, s2.mimics.as_deref()), (0.05, None));
}

fn refused(xml: &str, opts: &ModelOptions) -> ModelError {
    match std::panic::catch_unwind(|| Model::from_urdf_str_with(xml, opts)) {
        Ok(Err(e)) => e,
        Ok(Ok(_)) => panic!("must be refused"),
        Err(_) => panic!("panicked"),
    }
}

#[test]
fn refusals_name_the_joint() {
    let base = tree("revolute", "0 0 0", "0 0 0", "");
    let cases: Vec<(String, ModelOptions, &str, &str)> = vec![
        // (URDF, options, joint that must be named, another word that must appear)
        (base.clone(), ModelOptions::new("tool").lock("nope", 0.1), "nope", "no joint"),
        (base.clone(), ModelOptions::new("tool").lock("j2", 0.1), "j2", "chain"),
        (base.clone(), ModelOptions::new("tool").lock("tool_joint", 0.1), "tool_joint", "fixed"),
        (base.clone(), ModelOptions::new("tool").lock("side", 2.5), "side", "limits"),
        (base.clone(), ModelOptions::new("tool").lock("side", f64::NAN), "side", "finite"),
        // A mimic joint on the chain to the tool.
        (tree("revolute", "0 0 0", "0 0 0", r#"<mimic joint="j1"/>"#), ModelOptions::new("s2"), "side2", "chain"),
        // A locked mimic joint following an actuated chain joint.
        (tree("revolute", "0 0 0", "0 0 0", r#"<mimic joint="j2"/>"#), ModelOptions::new("tool"), "side2", "j2"),
        // A mimic of a joint that does not exist.
        (tree("revolute", "0 0 0", "0 0 0", r#"<mimic joint="ghost"/>"#), ModelOptions::new("tool"), "side2", "ghost"),
        // Unsupported joint types, on and off the chain.
        (tree("floating", "0 0 0", "0 0 0", ""), ModelOptions::new("tool"), "side", "floating"),
        (tree("planar", "0 0 0", "0 0 0", ""), ModelOptions::new("s2"), "side", "planar"),
        (tree("spherical", "0 0 0", "0 0 0", ""), ModelOptions::new("tool"), "side", "spherical"),
        // Negative damping on an actuated joint.
        (base.replace(r#"<limit lower="-2" upper="2" effort="10" velocity="2"/></joint>"#, r#"<limit lower="-2" upper="2" effort="10" velocity="2"/><dynamics damping="-1" friction="0"/></joint>"#), ModelOptions::new("tool"), "j1", "damping"),
    ];
    for (xml, opts, joint, word) in cases {
        let e = refused(&xml, &opts).to_string();
        assert!(e.contains(&format!("'{joint}'")), "error does not name '{joint}': {e}");
        assert!(e.contains(word), "error lacks '{word}': {e}");
    }
    // Mimic cycle off the chain.
    let cyc = tree("revolute", "0 0 0", "0 0 0", r#"<mimic joint="side"/>"#)
        .replace(r#"<child link="s1"/>"#, r#"<child link="s1"/><mimic joint="side2"/>"#);
    let e = refused(&cyc, &ModelOptions::new("tool")).to_string();
    assert!(e.contains("cycle") && (e.contains("'side'") || e.contains("'side2'")), "{e}");
}

#[test]
fn tool_anywhere_on_the_tree() {
    let xml = tree("revolute", "0 0 0", "0 0 0", "");
    // Tool on the branch: the chain is j1 → side → side2; j2 (and the tool link) are locked.
    let m = Model::from_urdf_str(&xml, "s2").unwrap();
    assert_eq!(m.joint_names(), ["j1", "side", "side2"]);
    assert_eq!(m.locked_joints().iter().map(|l| l.name.as_str()).collect::<Vec<_>>(), ["j2"]);
    // Tool on the root: nothing moves it, every joint is locked; evaluations are finite.
    let m = Model::from_urdf_str(&xml, "base").unwrap();
    assert_eq!(m.nv(), 0);
    assert_eq!(m.locked_joints().len(), 4);
    let d = eval(&m, &[], &[]);
    assert!(d.tool_position.iter().all(|x| x.is_finite()));
}

#[test]
fn shipped_descriptions_load_with_any_tool_frame() {
    let panda = format!("{ROOT}/config/robots/panda/panda.urdf");
    for (tool, n, locked) in [("panda_hand_tcp", 7, 2), ("panda_link8", 7, 2), ("panda_link3", 3, 6), ("panda_link0", 0, 9)] {
        let m = Model::from_urdf_file(&panda, tool).unwrap_or_else(|e| panic!("{tool}: {e}"));
        assert_eq!((m.nv(), m.locked_joints().len()), (n, locked), "{tool}");
    }
    // The right finger's joint mimics the left one's: with a finger as the tool, one of the
    // two is on the chain and the mimic cannot be honoured; refused by name.
    for tool in ["panda_rightfinger", "panda_leftfinger"] {
        let e = Model::from_urdf_file(&panda, tool).unwrap_err().to_string();
        assert!(e.contains("'panda_finger_joint2'") && e.contains("mimic"), "{tool}: {e}");
    }
    let kinova = format!("{ROOT}/config/robots/kinova/kinova.urdf");
    let m = Model::from_urdf_file(&kinova, "j2s6s200_end_effector").unwrap();
    let cont: Vec<bool> = m.joint_limits().iter().map(|l| l.lower == f64::NEG_INFINITY).collect();
    assert_eq!(cont, [true, false, false, true, false, true]);
}
