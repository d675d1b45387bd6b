//! URDF → [`Model`]: the chain from the root to the tool frame, locked off-chain joints,
//! fixed-joint merging, validation.
//!
//! The moving bodies of the model are the child links of the movable joints on the path from
//! the root link to the tool link. Every other joint is rigid: fixed joints as written,
//! movable joints off that path **locked** at a configured position (default 0; a locked
//! mimic joint follows its locked leader). Each rigid link's inertia is lumped into the
//! moving body it hangs from — what Pinocchio's `buildReducedModel` does (checked against it
//! on the Panda with its hand, `tests/pinocchio_robots.rs`).
use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};
use urdf_rs::{JointType, Robot};

use crate::{
    Body, Inertia, JointDynamics, JointKind, JointLimits, LinkFrame, LockedJoint, Model, ModelError, ModelOptions,
};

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

fn type_name(t: &JointType) -> String {
    format!("{t:?}").to_lowercase()
}

fn is_movable(t: &JointType) -> bool {
    matches!(t, JointType::Revolute | JointType::Continuous | JointType::Prismatic)
}

fn link_inertia(link: &urdf_rs::Link) -> Result<Inertia, ModelError> {
    let i = &link.inertial;
    let r = rpy(&i.origin.rpy);
    let com = vec3(&i.origin.xyz);
    let t = &i.inertia;
    let local = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    let mass = i.mass.value;
    let finite = mass.is_finite() && finite3(&com) && local.iter().all(|x| x.is_finite()) && r.iter().all(|x| x.is_finite());
    if !(finite && mass >= 0.0) {
        return Err(ModelError::InvalidValue(format!("inertial of link '{}'", link.name)));
    }
    Ok(Inertia { mass, com, i_com: r * local * r.transpose() })
}

fn unit_axis(joint: &urdf_rs::Joint) -> Result<Vector3<f64>, ModelError> {
    let axis = vec3(&joint.axis.xyz);
    let norm = axis.norm();
    if !(norm.is_finite() && norm > 1e-12) {
        return Err(ModelError::BadAxis(joint.name.clone()));
    }
    Ok(axis / norm)
}

/// Locked positions of the movable joints off the chain: configured, else (mimic joints)
/// `multiplier · leader + offset` of a locked leader, else 0.
fn lock_positions(
    robot: &Robot,
    on_chain: &[bool],
    joint_index: &HashMap<&str, usize>,
    opts: &ModelOptions,
    root: &str,
    tool: &str,
) -> Result<HashMap<usize, (f64, Option<String>)>, ModelError> {
    let mut configured: HashMap<usize, f64> = HashMap::new();
    for (name, &pos) in &opts.locked {
        let bad = |reason: String| ModelError::BadLock { joint: name.clone(), reason };
        let &j = joint_index.get(name.as_str()).ok_or_else(|| bad("no joint of that name in the URDF".into()))?;
        let joint = &robot.joints[j];
        if !is_movable(&joint.joint_type) {
            return Err(bad(format!("it is a {} joint: nothing to lock", type_name(&joint.joint_type))));
        }
        if on_chain[j] {
            return Err(bad(format!("it is on the chain from '{root}' to the tool frame '{tool}' (an actuated joint)")));
        }
        if !pos.is_finite() {
            return Err(bad(format!("position {pos} is not finite")));
        }
        let l = &joint.limit;
        if joint.joint_type != JointType::Continuous && (pos < l.lower || pos > l.upper) {
            return Err(bad(format!("position {pos} is outside its limits [{}, {}]", l.lower, l.upper)));
        }
        configured.insert(j, pos);
    }
    let mut out: HashMap<usize, (f64, Option<String>)> = HashMap::new();
    for (j, joint) in robot.joints.iter().enumerate() {
        if on_chain[j] || !is_movable(&joint.joint_type) {
            continue;
        }
        // Follow the mimic chain (bounded: a cycle is an error).
        let mut pos = None;
        let mut scale = 1.0;
        let mut shift = 0.0;
        let mut cur = j;
        let mut leader_name = None;
        for _ in 0..=robot.joints.len() {
            if let Some(&p) = configured.get(&cur) {
                pos = Some(p);
                break;
            }
            let Some(m) = &robot.joints[cur].mimic else {
                pos = Some(0.0);
                break;
            };
            let &lead = joint_index.get(m.joint.as_str()).ok_or_else(|| ModelError::Mimic {
                joint: robot.joints[cur].name.clone(),
                reason: format!("it mimics '{}', which is not a joint of the URDF", m.joint),
            })?;
            if on_chain[lead] {
                return Err(ModelError::Mimic {
                    joint: robot.joints[cur].name.clone(),
                    reason: format!(
                        "it is off the chain but mimics '{}', an actuated joint on the chain: it cannot be locked",
                        m.joint
                    ),
                });
            }
            if !is_movable(&robot.joints[lead].joint_type) {
                return Err(ModelError::Mimic {
                    joint: robot.joints[cur].name.clone(),
                    reason: format!("it mimics '{}', a {} joint", m.joint, type_name(&robot.joints[lead].joint_type)),
                });
            }
            let (k, o) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
            // x_cur = k·x_lead + o, accumulated as x_j = scale·x_cur + shift.
            shift += scale * o;
            scale *= k;
            leader_name.get_or_insert_with(|| m.joint.clone());
            cur = lead;
        }
        let Some(p) = pos else {
            return Err(ModelError::Mimic { joint: joint.name.clone(), reason: "its mimic relations form a cycle".into() });
        };
        let x = scale * p + shift;
        if !x.is_finite() {
            return Err(ModelError::Mimic { joint: joint.name.clone(), reason: format!("its locked position {x} is not finite") });
        }
        out.insert(j, (x, if configured.contains_key(&j) { None } else { leader_name }));
    }
    Ok(out)
}

pub(crate) fn build(robot: &Robot, opts: &ModelOptions) -> Result<Model, ModelError> {
    let tool_frame = opts.tool_frame.as_str();
    let link_index: HashMap<&str, usize> =
        robot.links.iter().enumerate().map(|(i, l)| (l.name.as_str(), i)).collect();
    if link_index.len() != robot.links.len() {
        return Err(ModelError::Parse("duplicate link names".into()));
    }
    if robot.links.is_empty() {
        return Err(ModelError::Parse("the robot has no links".into()));
    }
    let joint_index: HashMap<&str, usize> =
        robot.joints.iter().enumerate().map(|(i, j)| (j.name.as_str(), i)).collect();
    if joint_index.len() != robot.joints.len() {
        return Err(ModelError::Parse("duplicate joint names".into()));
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
                return Err(ModelError::UnsupportedJoint { joint: joint.name.clone(), kind: type_name(other) })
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
    let tool_link = *link_index.get(tool_frame).ok_or_else(|| ModelError::UnknownToolLink(tool_frame.to_string()))?;

    // The chain: joints on the path tool link → root.
    let mut on_chain = vec![false; robot.joints.len()];
    let mut l = tool_link;
    let mut steps = 0usize;
    while let Some(j) = parent_joint[l] {
        on_chain[j] = true;
        l = link_index[robot.joints[j].parent.link.as_str()];
        steps += 1;
        if steps > robot.joints.len() {
            return Err(ModelError::NotSerialChain("cycle in the kinematic tree".into()));
        }
    }
    if l != root {
        return Err(ModelError::NotSerialChain("cycle in the kinematic tree".into()));
    }
    let root_name = robot.links[root].name.as_str();
    for (j, joint) in robot.joints.iter().enumerate() {
        if on_chain[j] && is_movable(&joint.joint_type) {
            if let Some(m) = &joint.mimic {
                return Err(ModelError::Mimic {
                    joint: joint.name.clone(),
                    reason: format!(
                        "it mimics '{}' and is on the chain from '{root_name}' to the tool frame '{tool_frame}': \
                         coupled (mimic) joints on the chain are not supported; make it a separate joint or move the tool frame",
                        m.joint
                    ),
                });
            }
        }
    }
    let locks = lock_positions(robot, &on_chain, &joint_index, opts, root_name, tool_frame)?;

    let mut bodies: Vec<Body> = Vec::new();
    let mut joint_names = Vec::new();
    let mut limits = Vec::new();
    let mut dynamics = Vec::new();
    let mut locked = Vec::new();
    let mut frames: Vec<Option<LinkFrame>> = vec![None; robot.links.len()];
    frames[root] = Some(LinkFrame { body: 0, rot: Matrix3::identity(), trans: Vector3::zeros() });

    // Depth-first traversal (explicit stack, children in document order): the chain's
    // joints come root to tip, like Pinocchio's joint order.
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
        let mut rot = pf.rot * r_o;
        let mut trans = pf.trans + pf.rot * t_o;
        let child_inertia = link_inertia(&robot.links[c])?;
        let actuated = on_chain[j] && is_movable(&joint.joint_type);
        if !actuated {
            if is_movable(&joint.joint_type) {
                // Locked off-chain joint: rigid at its locked position.
                let axis = unit_axis(joint)?;
                let (x, mimic) = locks[&j].clone();
                match joint.joint_type {
                    JointType::Prismatic => trans += rot * axis * x,
                    _ => rot *= crate::algo::rodrigues(&axis, x),
                }
                locked.push(LockedJoint {
                    name: joint.name.clone(),
                    joint_type: type_name(&joint.joint_type),
                    position: x,
                    mimics: mimic,
                    parent_link: joint.parent.link.clone(),
                });
            }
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
        } else {
            if pf.body != bodies.len() {
                // Cannot happen for a path from the root (kept as an error, never a panic).
                return Err(ModelError::NotSerialChain(format!("joint '{}' is out of chain order", joint.name)));
            }
            let axis = unit_axis(joint)?;
            let kind = if joint.joint_type == JointType::Prismatic { JointKind::Prismatic } else { JointKind::Revolute };
            bodies.push(Body { rot, rot_is_identity: rot == Matrix3::identity(), trans, axis, kind, inertia: child_inertia });
            joint_names.push(joint.name.clone());
            let l = &joint.limit;
            limits.push(if joint.joint_type == JointType::Continuous {
                JointLimits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity: l.velocity, effort: l.effort }
            } else {
                JointLimits { lower: l.lower, upper: l.upper, velocity: l.velocity, effort: l.effort }
            });
            let dynj = joint
                .dynamics
                .as_ref()
                .map(|d| JointDynamics { damping: d.damping, friction: d.friction })
                .unwrap_or_default();
            if !(dynj.damping.is_finite() && dynj.damping >= 0.0 && dynj.friction.is_finite() && dynj.friction >= 0.0) {
                return Err(ModelError::InvalidValue(format!(
                    "<dynamics> of joint '{}': damping {} and friction {} must be finite and ≥ 0",
                    joint.name, dynj.damping, dynj.friction
                )));
            }
            dynamics.push(dynj);
            frames[c] = Some(LinkFrame { body: bodies.len(), rot: Matrix3::identity(), trans: Vector3::zeros() });
        }
        stack.extend(children[c].iter().rev().copied());
    }
    if frames.iter().any(|f| f.is_none()) {
        return Err(ModelError::NotSerialChain("some links are not connected to the root".into()));
    }
    let links: Vec<LinkFrame> = frames.into_iter().flatten().collect();
    Ok(Model {
        name: robot.name.clone(),
        bodies,
        joint_names,
        limits,
        dynamics,
        locked,
        root_link: root_name.to_string(),
        link_names: robot.links.iter().map(|l| l.name.clone()).collect(),
        tool_frame: tool_frame.to_string(),
        tool: links[tool_link].clone(),
        links,
        gravity: Vector3::new(0.0, 0.0, -9.81),
    })
}
