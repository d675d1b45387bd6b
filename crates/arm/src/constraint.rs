//! Plane contact constraint and the reduced (constrained) dynamics of the paper
//! (Bartolini, Ferrara, Punta 2000, §4, eq. 14–16; restated in `ALGORITHM.md` §3).
//!
//! Sign convention (ALGORITHM.md §3): `M q'' + C q' + g = τ + Jᵀ λ`, `Φ(q) = n·p_tool(q) − d`
//! with the unit normal `n` pointing from the surface toward the arm, so λ > 0 is the
//! normal force (N) while the tool presses onto the surface.
//!
//! Partition q = [q1; q2] (q2 = one joint for a plane, m = 1; q1 the other n−1 joints in
//! model order). With J2 = ∂Φ/∂q2 invertible:
//!
//! ```text
//! q' = H q1',  H = [I; −J2⁻¹ J1],  J H = 0
//! M* = Hᵀ M H,  Cλ = M H' + C H,  Z = (J M⁻¹ Jᵀ)⁻¹ J M⁻¹,  Z Jᵀ = I
//! M* q1'' + Hᵀ Cλ q1' + Hᵀ g = Hᵀ τ,   λ = Z (Cλ q1' + g − τ)       (eq. 15)
//! H⁺ = H (HᵀH)⁻¹                                                   (eq. 16)
//! ```
//!
//! "Rows of q1 / q2" below means rows indexed by [`Partition::q1`] / [`Partition::q2`]
//! (the matrices are stored in model joint order, not permuted).

use nalgebra::{DMatrix, DVector, Vector3};

use crate::{Data, Model};

/// Errors of the constraint layer.
#[derive(Debug, thiserror::Error)]
pub enum ConstraintError {
    /// The plane normal is zero, non-finite or not of unit length.
    #[error("plane normal must be a finite unit vector (|n| = {norm})")]
    BadNormal {
        /// Its length.
        norm: f64,
    },
    /// Non-finite plane offset.
    #[error("plane offset must be finite (d = {0})")]
    BadOffset(f64),
    /// The q2 joint is not an actuated joint of the model.
    #[error("unknown joint '{0}' for the partition")]
    UnknownJoint(String),
    /// |J2| = |∂Φ/∂q2| gets near zero (or changes sign) inside the declared workspace.
    #[error("joint '{joint}' cannot be the constrained coordinate q2: |J2| = {abs_j2:.3e} < {min_abs_j2:.3e} at q = {q:?}")]
    SingularPartition {
        /// The q2 joint.
        joint: String,
        /// The smallest |J2| found (0 when a sign change was found).
        abs_j2: f64,
        /// The threshold.
        min_abs_j2: f64,
        /// Where.
        q: Vec<f64>,
    },
    /// Workspace bounds of the wrong length, non-finite or lower > upper.
    #[error("bad workspace box: {0}")]
    BadWorkspace(String),
}

/// A plane Φ(q) = n·p_tool(q) − d = 0 with unit normal n pointing from the surface toward the arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Unit normal (world axes), from the surface toward the arm.
    pub normal: Vector3<f64>,
    /// Offset d (m): the plane is {p : n·p = d}.
    pub offset: f64,
}

/// Constraint terms at one state (m = 1).
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneTerms {
    /// Φ(q) = n·p_tool − d (m); > 0 above the surface.
    pub phi: f64,
    /// J = ∂Φ/∂q = nᵀ J_lin (n entries).
    pub jacobian: DVector<f64>,
    /// J'(q,q')q' = n · (J_lin' q') (m/s²).
    pub drift: f64,
}

impl PlaneTerms {
    /// Zeroed terms for `model`.
    pub fn new(model: &Model) -> PlaneTerms {
        PlaneTerms { phi: 0.0, jacobian: DVector::zeros(model.nv()), drift: 0.0 }
    }
}

impl Plane {
    /// A plane from a unit normal (|n| within 1e-6 of 1; renormalised) and offset.
    pub fn new(normal: Vector3<f64>, offset: f64) -> Result<Plane, ConstraintError> {
        let norm = normal.norm();
        if !norm.is_finite() || (norm - 1.0).abs() > 1e-6 {
            return Err(ConstraintError::BadNormal { norm });
        }
        if !offset.is_finite() {
            return Err(ConstraintError::BadOffset(offset));
        }
        Ok(Plane { normal: normal / norm, offset })
    }

    /// Φ, J and J'q' from `data` after [`crate::compute_all_terms`] (tool pose, Jacobian, drift).
    pub fn terms(&self, data: &Data, out: &mut PlaneTerms) {
        let _ = (data, out);
        unimplemented!()
    }
}

/// The partition q = [q1; q2] (ALGORITHM.md §3): q2 is one joint (m = 1), q1 the rest in model order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Partition {
    pub(crate) q2: [usize; 1],
    pub(crate) q1: Vec<usize>,
    pub(crate) q2_name: String,
}

impl Partition {
    /// Partition with `q2_joint` as the constrained coordinate.
    pub fn new(model: &Model, q2_joint: &str) -> Result<Partition, ConstraintError> {
        let i = model
            .joint_index(q2_joint)
            .ok_or_else(|| ConstraintError::UnknownJoint(q2_joint.to_string()))?;
        let q1 = (0..model.nv()).filter(|&j| j != i).collect();
        Ok(Partition { q2: [i], q1, q2_name: q2_joint.to_string() })
    }

    /// Model indices of the independent coordinates q1 (n − m).
    pub fn q1(&self) -> &[usize] {
        &self.q1
    }

    /// Model index of the constrained coordinate q2 (m = 1).
    pub fn q2(&self) -> &[usize] {
        &self.q2
    }

    /// Name of the q2 joint.
    pub fn q2_joint(&self) -> &str {
        &self.q2_name
    }

    /// Refuse (naming the joint) if |J2| = |∂Φ/∂q2| falls below `min_abs_j2`, or J2 changes
    /// sign, anywhere on a sampled grid (corners included) plus pseudo-random samples of the
    /// workspace box `lower..upper` (joint space, model order). Allocates; call at start-up.
    pub fn check_workspace(
        &self,
        model: &Model,
        plane: &Plane,
        lower: &[f64],
        upper: &[f64],
        min_abs_j2: f64,
    ) -> Result<(), ConstraintError> {
        let _ = (model, plane, lower, upper, min_abs_j2);
        unimplemented!()
    }
}

/// The reduced quantities of ALGORITHM.md §3 (eq. 15–16) at one state, plus scratch.
#[derive(Debug, Clone)]
pub struct Reduced {
    /// H, n×(n−m): rows of q1 = I, row of q2 = −J2⁻¹ J1.
    pub h: DMatrix<f64>,
    /// H⁺ = H (HᵀH)⁻¹, n×(n−m) (eq. 16).
    pub h_pinv: DMatrix<f64>,
    /// Z = (J M⁻¹ Jᵀ)⁻¹ J M⁻¹, m×n; Z Jᵀ = I.
    pub z: DMatrix<f64>,
    /// M* = Hᵀ M H, (n−m)×(n−m).
    pub m_star: DMatrix<f64>,
    /// H' q1' (n): zero on q1 rows, −J2⁻¹ J'(q,q')q' on the q2 row.
    pub hdot_qd1: DVector<f64>,
    /// Cλ q1' = M H' q1' + C(q,q') q' (n), with q' = the `v` given.
    pub c_lambda_qd1: DVector<f64>,
    /// C* q1' = Hᵀ Cλ q1' (n−m).
    pub c_star_qd1: DVector<f64>,
    /// g* = Hᵀ g (n−m).
    pub g_star: DVector<f64>,
    /// J2 = ∂Φ/∂q2 (m = 1).
    pub j2: f64,
    /// M⁻¹ Jᵀ (n).
    pub minv_jt: DVector<f64>,
    /// J M⁻¹ Jᵀ (m = 1).
    pub j_minv_jt: f64,
    pub(crate) m: usize,
    pub(crate) chol: DMatrix<f64>,
    pub(crate) tmp_n: DVector<f64>,
    pub(crate) tmp_nk: DMatrix<f64>,
}

impl Reduced {
    /// Workspace for `model` with m constraints (only m = 1 — a plane — is implemented).
    pub fn new(model: &Model, m: usize) -> Reduced {
        let n = model.nv();
        let k = n.saturating_sub(m);
        Reduced {
            h: DMatrix::zeros(n, k),
            h_pinv: DMatrix::zeros(n, k),
            z: DMatrix::zeros(m, n),
            m_star: DMatrix::zeros(k, k),
            hdot_qd1: DVector::zeros(n),
            c_lambda_qd1: DVector::zeros(n),
            c_star_qd1: DVector::zeros(k),
            g_star: DVector::zeros(k),
            j2: 0.0,
            minv_jt: DVector::zeros(n),
            j_minv_jt: 0.0,
            m,
            chol: DMatrix::zeros(n, n),
            tmp_n: DVector::zeros(n),
            tmp_nk: DMatrix::zeros(n, k),
        }
    }
}

/// Reduced quantities (ALGORITHM.md §3, eq. 15–16) from `data` after
/// [`crate::compute_all_terms`] at (q, v) and `plane_terms` from [`Plane::terms`].
/// Allocation-free.
pub fn compute_reduced(
    model: &Model,
    data: &Data,
    plane_terms: &PlaneTerms,
    partition: &Partition,
    v: &[f64],
    out: &mut Reduced,
) {
    let _ = (model, data, plane_terms, partition, v, out);
    unimplemented!()
}
