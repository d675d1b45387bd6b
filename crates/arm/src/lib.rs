//! URDF arm model: forward kinematics, tool Jacobian and drift, RNEA, CRBA, gravity, and
//! (in [`constraint`], [`surface`]) the contact constraints — a plane, or up to two smooth
//! implicit surfaces — with the reduced quantities of the paper (Bartolini, Ferrara, Punta
//! 2000, §4; restated in `ALGORITHM.md` §3).
//!
//! Real descriptions load as they are ([`Model::from_urdf_file_with`]): the model is the
//! chain from the root link to the tool frame; joints off that chain (a gripper's fingers,
//! a camera mount) are locked at a configured position and their links' inertia is lumped
//! into the chain, as Pinocchio's `buildReducedModel` does.
//!
//! Dynamics convention (ALGORITHM.md §3, eq. 14):
//!
//! ```text
//! M(q) q'' + C(q, q') q' + g(q) = τ + Jᵀ(q) λ
//! ```
//!
//! so [`Data::bias`] is `C(q,q')q' + g(q)` and [`Data::gravity_torque`] is `g(q)` — the
//! torque that *holds* the arm against gravity (Pinocchio's `nle` and `g`). Gravity is a
//! model parameter ([`Model::gravity`], default `(0, 0, −9.81)` m/s² like Pinocchio).
//!
//! The model is immutable after [`Model::from_urdf_str`]; every evaluation writes into a
//! reusable [`Data`] workspace and allocates nothing.
//!
//! All spatial quantities are computed in the world frame (spatial vectors taken at the
//! world origin), which makes the composite-rigid-body sums of CRBA plain additions.
#![warn(missing_docs)]

use std::path::Path;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

pub mod constraint;
pub mod partition;
pub mod reduced;
pub mod surface;
mod linalg;
pub mod hold;
pub mod ik;
pub use hold::{hold_torque, HoldGains};
pub use constraint::{Constraint, ConstraintError, ConstraintTerms, Plane, PlaneTerms, MAX_CONSTRAINTS};
pub use partition::{Partition, PartitionChoice};
pub use reduced::{compute_c_lambda, compute_c_lambda_terms, compute_reduced, compute_reduced_terms, Reduced};
pub use surface::{Cylinder, GaussianBump, Height, HeightField, Quadric, Side, SineWave, SmoothSurface, Sphere, Surface, SurfacePoint};

/// Largest number of actuated joints of the fixed-capacity, allocation-free hot paths
/// (controller step, supervisor, messages): the one joint-count limit of the project.
pub const MAX_DOF: usize = 8;

/// URDF roll-pitch-yaw (rad) as a rotation matrix: `R = Rz(yaw) · Ry(pitch) · Rx(roll)`
/// (fixed-axis roll, then pitch, then yaw), the convention of URDF `<origin rpy>` and of
/// the F/T sensor mounting `tool_R_sensor`.
pub fn rpy_matrix(rpy: [f64; 3]) -> Matrix3<f64> {
    *nalgebra::Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).matrix()
}

/// Errors while building a [`Model`] from URDF.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The URDF file could not be read.
    #[error("cannot read URDF file {path}: {source}")]
    Io {
        /// Path as given.
        path: String,
        /// Underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The XML is not valid URDF.
    #[error("cannot parse URDF: {0}")]
    Parse(String),
    /// The tool frame names no link of the robot.
    #[error("unknown tool link '{0}'")]
    UnknownToolLink(String),
    /// The kinematic tree is not a serial chain (of its movable joints), or has no/many roots or a cycle.
    #[error("not a serial chain: {0}")]
    NotSerialChain(String),
    /// A joint type other than revolute, continuous, prismatic or fixed.
    #[error("joint '{joint}' has unsupported type {kind} (only revolute, continuous, prismatic and fixed are supported)")]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// URDF joint type.
        kind: String,
    },
    /// A joint axis of zero (or non-finite) length.
    #[error("joint '{0}' has a zero or non-finite axis")]
    BadAxis(String),
    /// A non-finite number, or a negative mass, in an origin or inertial element.
    #[error("invalid value in {0}")]
    InvalidValue(String),
    /// A configured locked position that cannot be applied.
    #[error("cannot lock joint '{joint}': {reason}")]
    BadLock {
        /// Joint name as configured.
        joint: String,
        /// Why.
        reason: String,
    },
    /// A mimic joint that cannot be honoured (on the chain, following a chain joint, a cycle).
    #[error("mimic joint '{joint}': {reason}")]
    Mimic {
        /// The mimic joint.
        joint: String,
        /// Why it is refused.
        reason: String,
    },
}

/// How to cut the model out of a URDF: the tool frame, and the positions at which joints
/// off the root-to-tool chain are locked.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModelOptions {
    /// The link whose origin is the tool point (any link, also one attached by fixed joints).
    pub tool_frame: String,
    /// Locked positions (rad or m) of movable joints off the chain, by joint name. Joints
    /// not listed are locked at 0, except mimic joints, which follow their locked leader
    /// (`multiplier · leader + offset`). A listed joint must exist, be movable, be off the
    /// chain and (unless continuous) lie within its URDF limits.
    pub locked: std::collections::BTreeMap<String, f64>,
}

impl ModelOptions {
    /// Options with this tool frame and every off-chain joint at its default lock.
    pub fn new(tool_frame: impl Into<String>) -> ModelOptions {
        ModelOptions { tool_frame: tool_frame.into(), locked: Default::default() }
    }

    /// Lock `joint` (off the chain) at `position`.
    pub fn lock(mut self, joint: impl Into<String>, position: f64) -> ModelOptions {
        self.locked.insert(joint.into(), position);
        self
    }
}

/// A movable URDF joint off the root-to-tool chain, made rigid at `position`.
#[derive(Debug, Clone, PartialEq)]
pub struct LockedJoint {
    /// Joint name.
    pub name: String,
    /// URDF type (revolute, continuous or prismatic).
    pub joint_type: String,
    /// Locked position (rad or m).
    pub position: f64,
    /// `Some(leader)` when the position was derived from a mimic relation (not configured).
    pub mimics: Option<String>,
    /// The link it hangs from.
    pub parent_link: String,
}

/// Limits of one actuated joint, as read from the URDF `<limit>` element.
///
/// Continuous joints have `lower = −∞`, `upper = +∞`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Velocity limit (rad/s or m/s).
    pub velocity: f64,
    /// Effort limit (N·m or N).
    pub effort: f64,
}

/// URDF `<dynamics>` of one actuated joint (0 when absent).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointDynamics {
    /// Viscous damping coefficient (N·m·s/rad or N·s/m).
    pub damping: f64,
    /// Coulomb friction (N·m or N).
    pub friction: f64,
}

/// Type of an actuated joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis (revolute and continuous).
    Revolute,
    /// Translation along the axis.
    Prismatic,
}

/// Rigid-body inertia in a body frame: mass, centre of mass, rotational inertia about the COM.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Inertia {
    pub(crate) mass: f64,
    pub(crate) com: Vector3<f64>,
    pub(crate) i_com: Matrix3<f64>,
}

impl Inertia {
    /// Sum of two rigid bodies expressed in the same frame (parallel-axis theorem).
    pub(crate) fn merged(&self, o: &Inertia) -> Inertia {
        let m = self.mass + o.mass;
        if m <= 0.0 {
            return Inertia { mass: 0.0, com: Vector3::zeros(), i_com: self.i_com + o.i_com };
        }
        let com = (self.com * self.mass + o.com * o.mass) / m;
        let shift = |d: Vector3<f64>| Matrix3::identity() * d.norm_squared() - d * d.transpose();
        let i_com = self.i_com + shift(self.com - com) * self.mass + o.i_com + shift(o.com - com) * o.mass;
        Inertia { mass: m, com, i_com }
    }
}

/// One moving body (the child link of an actuated joint, with all links fixed to it merged in).
#[derive(Debug, Clone)]
pub(crate) struct Body {
    /// Rotation parent-body frame → joint frame (before the joint motion).
    pub(crate) rot: Matrix3<f64>,
    /// `rot` is exactly the identity (skip the product in FK).
    pub(crate) rot_is_identity: bool,
    /// Joint-frame origin in the parent body frame.
    pub(crate) trans: Vector3<f64>,
    /// Unit joint axis in the joint (= body) frame.
    pub(crate) axis: Vector3<f64>,
    pub(crate) kind: JointKind,
    pub(crate) inertia: Inertia,
}

/// A link's attachment: the moving body it is rigidly fixed to (0 = the fixed base,
/// i = actuated joint i−1's child) and its pose in that body's frame.
#[derive(Debug, Clone)]
pub(crate) struct LinkFrame {
    pub(crate) body: usize,
    pub(crate) rot: Matrix3<f64>,
    pub(crate) trans: Vector3<f64>,
}

/// Identifier of a link frame of the model (see [`Model::link_id`], [`link_pose`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct LinkId(pub(crate) usize);

/// Kinematic and inertial model of a serial arm (immutable after building).
///
/// Built from URDF: the actuated joints are the revolute, continuous and prismatic joints
/// on the path from the root link to the tool frame, with arbitrary origins (xyz + rpy) and
/// axes (normalised). Links attached by fixed joints, and links behind movable joints off
/// that path (locked, see [`ModelOptions`]), are merged into the moving body they hang from
/// (inertia and frames). The fixed base is the URDF root link; its inertia is irrelevant.
///
/// Joint types: revolute and prismatic as written; continuous = revolute without position
/// limits (one angle, not Pinocchio's (cos, sin)); `<dynamics>` damping and friction are
/// read per actuated joint ([`Model::joint_dynamics`], ≥ 0, used by the simulator as
/// viscous and Coulomb friction); mimic joints are honoured off the chain (locked with their
/// leader) and refused on it; floating, planar and spherical joints are refused, by name.
#[derive(Debug, Clone)]
pub struct Model {
    pub(crate) name: String,
    pub(crate) bodies: Vec<Body>,
    pub(crate) joint_names: Vec<String>,
    pub(crate) limits: Vec<JointLimits>,
    pub(crate) dynamics: Vec<JointDynamics>,
    pub(crate) locked: Vec<LockedJoint>,
    pub(crate) root_link: String,
    pub(crate) link_names: Vec<String>,
    pub(crate) links: Vec<LinkFrame>,
    pub(crate) tool_frame: String,
    pub(crate) tool: LinkFrame,
    pub(crate) gravity: Vector3<f64>,
}

impl Model {
    /// Build from URDF text. `tool_frame` names the link whose origin is the tool point
    /// (any link, also one attached by fixed joints); joints off the root-to-tool chain are
    /// locked at 0 (see [`Model::from_urdf_str_with`]).
    pub fn from_urdf_str(xml: &str, tool_frame: &str) -> Result<Model, ModelError> {
        Model::from_urdf_str_with(xml, &ModelOptions::new(tool_frame))
    }

    /// Build from URDF text with the tool frame and the locked positions of `opts`.
    ///
    /// The actuated joints are the movable joints on the path from the root link to the
    /// tool link. Every movable joint off that path is locked ([`ModelOptions::locked`]) and
    /// its child link, like any link attached by a fixed joint, is merged into the moving
    /// body it hangs from. Errors name the joint: floating, planar and spherical joints
    /// anywhere, a mimic joint on the chain, a lock that cannot be applied.
    pub fn from_urdf_str_with(xml: &str, opts: &ModelOptions) -> Result<Model, ModelError> {
        let robot = urdf_rs::read_from_string(xml).map_err(|e| ModelError::Parse(e.to_string()))?;
        build::build(&robot, opts)
    }

    /// Read and build from a URDF file (see [`Model::from_urdf_str`]).
    pub fn from_urdf_file(path: impl AsRef<Path>, tool_frame: &str) -> Result<Model, ModelError> {
        Model::from_urdf_file_with(path, &ModelOptions::new(tool_frame))
    }

    /// Read and build from a URDF file (see [`Model::from_urdf_str_with`]).
    pub fn from_urdf_file_with(path: impl AsRef<Path>, opts: &ModelOptions) -> Result<Model, ModelError> {
        let p = path.as_ref();
        let xml = std::fs::read_to_string(p).map_err(|source| ModelError::Io {
            path: p.display().to_string(),
            source,
        })?;
        Model::from_urdf_str_with(&xml, opts)
    }

    /// The movable joints off the root-to-tool chain, locked (URDF depth-first order).
    pub fn locked_joints(&self) -> &[LockedJoint] {
        &self.locked
    }

    /// Name of the URDF root link (the fixed base).
    pub fn root_link(&self) -> &str {
        &self.root_link
    }

    /// Robot name from the URDF.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of actuated (non-fixed) joints, n.
    pub fn nv(&self) -> usize {
        self.bodies.len()
    }

    /// Actuated joint names in model order (root to tip).
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Model index of an actuated joint.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joint_names.iter().position(|n| n == name)
    }

    /// Limits per actuated joint, model order.
    pub fn joint_limits(&self) -> &[JointLimits] {
        &self.limits
    }

    /// URDF damping / friction per actuated joint, model order.
    pub fn joint_dynamics(&self) -> &[JointDynamics] {
        &self.dynamics
    }

    /// Kind (revolute / prismatic) of each actuated joint.
    pub fn joint_kind(&self, i: usize) -> Option<JointKind> {
        self.bodies.get(i).map(|b| b.kind)
    }

    /// Mass and centre of mass (in the body frame) of each moving body i = 1..n, in model
    /// order (fixed-joint children merged in). The body frame is the child frame of joint i−1.
    pub fn body_mass_properties(&self) -> Vec<(f64, Vector3<f64>)> {
        self.bodies.iter().map(|b| (b.inertia.mass, b.inertia.com)).collect()
    }

    /// Rotational inertia about the COM (body-frame axes) of each moving body, model order.
    pub fn body_rotational_inertias(&self) -> Vec<Matrix3<f64>> {
        self.bodies.iter().map(|b| b.inertia.i_com).collect()
    }

    /// Name of the tool link.
    pub fn tool_frame(&self) -> &str {
        &self.tool_frame
    }

    /// Id of a link frame (any URDF link), for [`link_pose`].
    pub fn link_id(&self, link: &str) -> Option<LinkId> {
        self.link_names.iter().position(|n| n == link).map(LinkId)
    }

    /// Gravity acceleration in world axes (default `(0, 0, −9.81)` m/s²).
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// The same model under another gravity vector.
    pub fn with_gravity(mut self, g: Vector3<f64>) -> Model {
        self.gravity = g;
        self
    }

    /// Plant uncertainty: every moving body's mass times `mass_scale` and its rotational
    /// inertia about its COM times `inertia_scale` (COM positions unchanged).
    pub fn with_mass_scale(&self, mass_scale: f64, inertia_scale: f64) -> Model {
        let mut m = self.clone();
        for b in &mut m.bodies {
            b.inertia.mass *= mass_scale;
            b.inertia.i_com *= inertia_scale;
        }
        m
    }

    /// A rigid payload fixed to the tool frame: `mass` (kg), its COM in tool-frame
    /// coordinates, its rotational inertia about its COM in tool-frame axes.
    pub fn with_tool_payload(
        &self,
        mass: f64,
        com_in_tool: Vector3<f64>,
        inertia_about_com: Matrix3<f64>,
    ) -> Model {
        let mut m = self.clone();
        let b = m.tool.body;
        if b == 0 {
            // Fixed to the base: no effect on the dynamics.
            return m;
        }
        let payload = Inertia {
            mass,
            com: m.tool.trans + m.tool.rot * com_in_tool,
            i_com: m.tool.rot * inertia_about_com * m.tool.rot.transpose(),
        };
        m.bodies[b - 1].inertia = m.bodies[b - 1].inertia.merged(&payload);
        m
    }
}

/// Reusable evaluation workspace for one [`Model`]; results are public fields.
///
/// Which fields are valid depends on the last call: see each function.
#[derive(Debug, Clone)]
pub struct Data {
    /// Joint-space mass matrix M(q), n×n (upper and lower triangles filled).
    pub mass_matrix: DMatrix<f64>,
    /// Bias C(q,q')q' + g(q), n (Pinocchio's `nle`).
    pub bias: DVector<f64>,
    /// Gravity torque g(q), n.
    pub gravity_torque: DVector<f64>,
    /// Output of [`rnea`]: τ = M q'' + C q' + g.
    pub tau: DVector<f64>,
    /// Tool-frame origin, world coordinates (m).
    pub tool_position: Vector3<f64>,
    /// Tool-frame orientation `world_R_tool`.
    pub tool_rotation: Matrix3<f64>,
    /// Tool Jacobian, 6×n: rows 0..3 = ∂p_tool/∂q (world axes), rows 3..6 = angular
    /// velocity Jacobian (world axes).
    pub tool_jacobian: DMatrix<f64>,
    /// J'(q,q')·q', same row layout as [`Data::tool_jacobian`]: the classical acceleration of
    /// the tool origin (rows 0..3) and the angular acceleration (rows 3..6) at q'' = 0.
    pub tool_drift: Vector6<f64>,
    /// Tool velocity J(q)q' (rows as [`Data::tool_jacobian`]: linear velocity of the tool
    /// origin, then angular velocity), written by [`compute_all_terms`] and
    /// [`compute_coriolis_matrix`].
    pub tool_velocity: Vector6<f64>,
    /// Christoffel-consistent Coriolis matrix C(q,q') (n×n, Ṁ − 2C skew-symmetric,
    /// C q' = bias − g), written only by [`compute_coriolis_matrix`].
    pub coriolis: DMatrix<f64>,
    /// J'(q,q') of the tool (6×n, rows as [`Data::tool_jacobian`]), written only by
    /// [`compute_coriolis_matrix`]; `tool_jacobian_dot · q' = tool_drift`.
    pub tool_jacobian_dot: DMatrix<f64>,
    // --- private scratch (one entry per moving body, index 0 = base) ---
    pub(crate) nv: usize,
    pub(crate) rot: Vec<Matrix3<f64>>,
    pub(crate) pos: Vec<Vector3<f64>>,
    /// World joint axis.
    pub(crate) axis_w: Vec<Vector3<f64>>,
    /// Motion subspace, spatial at world origin: angular, linear.
    pub(crate) s_ang: Vec<Vector3<f64>>,
    pub(crate) s_lin: Vec<Vector3<f64>>,
    /// Spatial velocity, angular / linear (at world origin).
    pub(crate) v_ang: Vec<Vector3<f64>>,
    pub(crate) v_lin: Vec<Vector3<f64>>,
    /// Spatial acceleration (angular, linear).
    pub(crate) a_ang: Vec<Vector3<f64>>,
    pub(crate) a_lin: Vec<Vector3<f64>>,
    /// Spatial force (moment about world origin, force).
    pub(crate) f_ang: Vec<Vector3<f64>>,
    pub(crate) f_lin: Vec<Vector3<f64>>,
    /// World spatial inertia: mass, first moment m·c, rotational inertia about world origin.
    pub(crate) in_m: Vec<f64>,
    pub(crate) in_h: Vec<Vector3<f64>>,
    pub(crate) in_i: Vec<Matrix3<f64>>,
    /// Composite inertia (same representation).
    pub(crate) cc_m: Vec<f64>,
    pub(crate) cc_h: Vec<Vector3<f64>>,
    pub(crate) cc_i: Vec<Matrix3<f64>>,
    /// Composite Coriolis operators Σ_{k ≥ i} B_k (6×6), for [`compute_coriolis_matrix`].
    pub(crate) cc_b: Vec<nalgebra::Matrix6<f64>>,
}

impl Data {
    /// Workspace sized for `model` (allocates; do it once).
    pub fn new(model: &Model) -> Data {
        let n = model.nv();
        let z3 = Vector3::zeros();
        let m3 = Matrix3::zeros();
        Data {
            mass_matrix: DMatrix::zeros(n, n),
            bias: DVector::zeros(n),
            gravity_torque: DVector::zeros(n),
            tau: DVector::zeros(n),
            tool_position: z3,
            tool_rotation: Matrix3::identity(),
            tool_jacobian: DMatrix::zeros(6, n),
            tool_drift: Vector6::zeros(),
            tool_velocity: Vector6::zeros(),
            nv: n,
            rot: vec![Matrix3::identity(); n + 1],
            pos: vec![z3; n + 1],
            axis_w: vec![z3; n + 1],
            s_ang: vec![z3; n + 1],
            s_lin: vec![z3; n + 1],
            v_ang: vec![z3; n + 1],
            v_lin: vec![z3; n + 1],
            a_ang: vec![z3; n + 1],
            a_lin: vec![z3; n + 1],
            f_ang: vec![z3; n + 1],
            f_lin: vec![z3; n + 1],
            in_m: vec![0.0; n + 1],
            in_h: vec![z3; n + 1],
            in_i: vec![m3; n + 1],
            cc_m: vec![0.0; n + 1],
            cc_h: vec![z3; n + 1],
            cc_i: vec![m3; n + 1],
            cc_b: vec![nalgebra::Matrix6::zeros(); n + 1],
            coriolis: DMatrix::zeros(n, n),
            tool_jacobian_dot: DMatrix::zeros(6, n),
        }
    }

    /// World pose (origin, `world_R_body`) of moving body `i` (0 = base, i = child of
    /// actuated joint i−1), valid after any kinematic evaluation.
    pub fn body_pose(&self, i: usize) -> Option<(Vector3<f64>, Matrix3<f64>)> {
        Some((*self.pos.get(i)?, *self.rot.get(i)?))
    }
}

mod build;
mod algo;
pub use algo::*;
