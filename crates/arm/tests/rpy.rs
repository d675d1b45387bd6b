//! `arm::rpy_matrix` (the one roll-pitch-yaw conversion of the project) against the
//! elementary rotations multiplied out by hand, and against URDF: a fixed joint with an
//! rpy origin rotates the tool frame by exactly that matrix.
use nalgebra::Matrix3;

fn by_hand(r: f64, p: f64, y: f64) -> Matrix3<f64> {
    let (cr, sr) = (r.cos(), r.sin());
    let (cp, sp) = (p.cos(), p.sin());
    let (cy, sy) = (y.cos(), y.sin());
    let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    rz * ry * rx
}

#[test]
fn rpy_is_rz_ry_rx() {
    for (r, p, y) in [(0.0, 0.0, 0.0), (0.3, -1.1, 2.5), (-3.0, 0.7, -0.2), (1.2, 0.0, 1.0)] {
        let d = arm::rpy_matrix([r, p, y]) - by_hand(r, p, y);
        assert!(d.abs().max() < 1e-15, "{r} {p} {y}: {d}");
    }
}

#[test]
fn urdf_fixed_joint_rpy_matches() {
    let urdf = r#"<robot name="r">
      <link name="base"/>
      <link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <link name="tool"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
      <joint name="t" type="fixed"><parent link="l1"/><child link="tool"/><origin xyz="0 0 0" rpy="0.3 -1.1 2.5"/></joint>
    </robot>"#;
    let m = arm::Model::from_urdf_str(urdf, "tool").unwrap();
    let mut d = arm::Data::new(&m);
    arm::forward_kinematics(&m, &mut d, &[0.0]);
    let e = d.tool_rotation - by_hand(0.3, -1.1, 2.5);
    assert!(e.abs().max() < 1e-12, "{e}");
}
