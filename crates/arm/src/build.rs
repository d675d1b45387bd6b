//! URDF → [`Model`]: chain extraction, fixed-joint merging, validation.
use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};
use urdf_rs::{JointType, Robot};

use crate::{Body, Inertia, JointDynamics, JointKind, JointLimits, LinkFrame, Model, ModelError};

fn vec3(v: &urdf_rs::Vec3) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// URDF rpy: R = Rz(yaw) · Ry(pitch) · Rx(roll) (fixed-axis roll, pitch, yaw).
fn rpy(v: &urdf_rs::Vec3) -> Matrix3<f64> {
    crate::rpy_matrix([v[0], v[1], v[2]])
}

fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn link_inertia(link: &urdf_rs::Link) -> Result<Inertia, ModelError> {
    let i = &link.inertial;
    let r = rpy(&i.origin.rpy);
    let com = vec3(&i.origin.xyz);
    let t = &i.inertia;
    let local = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    let mass = i.mass.value;
    if !(mass.is_finite() && mass >= 0.0) || !finite3(&com) || !local.iter().all(|x| x.is_finite()) || !r.iter().all(|x| x.is_finite()) {
        return Err(ModelError::InvalidValue(format!("inertial of link '{}'", link.name)));
    }
    Ok(Inertia { mass, com, i_com: r * local * r.transpose() })
}

pub(crate) fn build(robot: &Robot, tool_frame: &str) -> Result<Model, ModelError> {
    let link_index: HashMap<&str, usize> =
        robot.links.iter().enumerate().map(|(i, l)| (l.name.as_str(), i)).collect();
    if link_index.len() != robot.links.len() {
        return Err(ModelError::Parse("duplicate link names".into()));
    }
    if robot.links.is_empty() {
        return Err(ModelError::Parse("the robot has no links".into()));
    }
    // Parent joint of each link, children joints of each link.
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (j, joint) in robot.joints.iter().enumerate() {
        let p = *link_index.get(joint.parent.link.as_str()).ok_or_else(|| {
            ModelError::Parse(format!("joint '{}' has unknown parent link '{}'", joint.name, joint.parent.link))
        })?;
        let c = *link_index.get(joint.child.link.as_str()).ok_or_else(|| {
            ModelError::Parse(format!("joint '{}' has unknown child link '{}'", joint.name, joint.child.link))
        })?;
        if let Some(other) = parent_joint[c] {
            return Err(ModelError::NotSerialChain(format!(
                "link '{}' is the child of two joints ('{}' and '{}')",
                joint.child.link, robot.joints[other].name, joint.name
            )));
        }
        parent_joint[c] = Some(j);
        children[p].push(j);
        match joint.joint_type {
            JointType::Revolute | JointType::Continuous | JointType::Prismatic | JointType::Fixed => {}
            ref other => {
                return Err(ModelError::UnsupportedJoint {
                    joint: joint.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        }
    }
    let roots: Vec<usize> = (0..robot.links.len()).filter(|&l| parent_joint[l].is_none()).collect();
    if roots.len() != 1 {
        let names: Vec<&str> = roots.iter().map(|&l| robot.links[l].name.as_str()).collect();
        return Err(ModelError::NotSerialChain(format!(
            "expected exactly one root link, found {} ({})",
            roots.len(),
            names.join(", ")
        )));
    }
    let root = roots[0];

    let mut bodies: Vec<Body> = Vec::new();
    let mut joint_names = Vec::new();
    let mut limits = Vec::new();
    let mut dynamics = Vec::new();
    let mut frames: Vec<Option<LinkFrame>> = vec![None; robot.links.len()];
    // Link (by index) that owns each body, for error messages; 0 = root.
    let mut body_link: Vec<usize> = vec![root];
    frames[root] = Some(LinkFrame { body: 0, rot: Matrix3::identity(), trans: Vector3::zeros() });

    // Depth-first traversal (explicit stack, children in document order).
    let mut stack: Vec<usize> = children[root].iter().rev().copied().collect();
    let mut visited = 0usize;
    while let Some(j) = stack.pop() {
        visited += 1;
        if visited > robot.joints.len() {
            return Err(ModelError::NotSerialChain("cycle in the kinematic tree".into()));
        }
        let joint = &robot.joints[j];
        let p = link_index[joint.parent.link.as_str()];
        let c = link_index[joint.child.link.as_str()];
        let pf = frames[p].clone().ok_or_else(|| ModelError::NotSerialChain("cycle in the kinematic tree".into()))?;
        let r_o = rpy(&joint.origin.rpy);
        let t_o = vec3(&joint.origin.xyz);
        if !finite3(&t_o) || !r_o.iter().all(|x| x.is_finite()) {
            return Err(ModelError::InvalidValue(format!("origin of joint '{}'", joint.name)));
        }
        let rot = pf.rot * r_o;
        let trans = pf.trans + pf.rot * t_o;
        let child_inertia = link_inertia(&robot.links[c])?;
        match joint.joint_type {
            JointType::Fixed => {
                let f = LinkFrame { body: pf.body, rot, trans };
                if f.body > 0 {
                    let moved = Inertia {
                        mass: child_inertia.mass,
                        com: f.trans + f.rot * child_inertia.com,
                        i_com: f.rot * child_inertia.i_com * f.rot.transpose(),
                    };
                    let b = &mut bodies[f.body - 1];
                    b.inertia = b.inertia.merged(&moved);
                }
                frames[c] = Some(f);
            }
            _ => {
                if pf.body != bodies.len() {
                    return Err(ModelError::NotSerialChain(format!(
                        "joints '{}' and '{}' both move relative to link '{}' (branching tree)",
                        joint_names.get(pf.body).map(String::as_str).unwrap_or("?"),
                        joint.name,
                        robot.links[body_link[pf.body]].name
                    )));
                }
                let axis = vec3(&joint.axis.xyz);
                let norm = axis.norm();
                if !(norm.is_finite() && norm > 1e-12) {
                    return Err(ModelError::BadAxis(joint.name.clone()));
                }
                let kind = if joint.joint_type == JointType::Prismatic { JointKind::Prismatic } else { JointKind::Revolute };
                bodies.push(Body { rot, rot_is_identity: rot == Matrix3::identity(), trans, axis: axis / norm, kind, inertia: child_inertia });
                body_link.push(c);
                joint_names.push(joint.name.clone());
                let l = &joint.limit;
                limits.push(if joint.joint_type == JointType::Continuous {
                    JointLimits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity: l.velocity, effort: l.effort }
                } else {
                    JointLimits { lower: l.lower, upper: l.upper, velocity: l.velocity, effort: l.effort }
                });
                dynamics.push(
                    joint
                        .dynamics
                        .as_ref()
                        .map(|d| JointDynamics { damping: d.damping, friction: d.friction })
                        .unwrap_or_default(),
                );
                frames[c] = Some(LinkFrame { body: bodies.len(), rot: Matrix3::identity(), trans: Vector3::zeros() });
            }
        }
        stack.extend(children[c].iter().rev().copied());
    }
    if frames.iter().any(|f| f.is_none()) {
        return Err(ModelError::NotSerialChain("some links are not connected to the root".into()));
    }
    let links: Vec<LinkFrame> = frames.into_iter().flatten().collect();
    let t = *link_index.get(tool_frame).ok_or_else(|| ModelError::UnknownToolLink(tool_frame.to_string()))?;
    Ok(Model {
        name: robot.name.clone(),
        bodies,
        joint_names,
        limits,
        dynamics,
        link_names: robot.links.iter().map(|l| l.name.clone()).collect(),
        tool_frame: tool_frame.to_string(),
        tool: links[t].clone(),
        links,
        gravity: Vector3::new(0.0, 0.0, -9.81),
    })
}
