//! Contact constraints Φ(q) = 0 and their terms: the plane (m = 1, [`Plane`]) and the general
//! [`Constraint`] of one or two smooth surfaces ([`crate::Surface`]) at the tool point
//! (Bartolini, Ferrara, Punta 2000, §4, eq. 14; restated in `ALGORITHM.md` §3). The
//! partition q = [q1; q2] is in [`crate::partition`], the reduced quantities (eq. 15–16) in
//! [`crate::reduced`].
//!
//! Sign convention (ALGORITHM.md §3): `M q'' + C q' + g = τ + Jᵀ λ`, `Φ_i(q) = φ_i(p_tool(q))`
//! with φ_i > 0 on the arm's side (for the plane `Φ = n·p_tool − d`, unit normal `n` from the
//! surface toward the arm), so λ_i > 0 while the tool presses onto surface i. The contact
//! force on the tool is Σ λ_i ∇φ_i (newtons where |∇φ_i| = 1).
//!
//! m = 2 (a groove, an edge): the tool point on two surfaces at once; their gradients must
//! be independent at the contact (J of rank 2), which the partition check enforces.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::surface::{Surface, SurfacePoint};
use crate::{Data, Model};

/// Most surfaces a [`Constraint`] can hold (m ≤ 2: a surface, or a groove).
pub const MAX_CONSTRAINTS: usize = 2;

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
    /// A surface with invalid parameters, or an unparsable surface spec.
    #[error("bad surface {0}")]
    BadSurface(String),
    /// A constraint with no surface or more than [`MAX_CONSTRAINTS`].
    #[error("a constraint needs 1 to {max} surfaces, got {got}")]
    BadCount {
        /// Surfaces given.
        got: usize,
        /// [`MAX_CONSTRAINTS`].
        max: usize,
    },
    /// The q2 joint is not an actuated joint of the model.
    #[error("unknown joint '{0}' for the partition")]
    UnknownJoint(String),
    /// The q2 joints are not m distinct joints of an n-joint model with n > m.
    #[error("bad partition: {0}")]
    BadPartition(String),
    /// |J2| = |∂Φ/∂q2| gets near zero (or changes sign) inside the declared workspace
    /// (m = 2: the smallest singular value of J2, or the sign of det J2).
    #[error("joint '{joint}' cannot be the constrained coordinate q2: |J2| = {abs_j2:.3e} < {min_abs_j2:.3e} at q = {q:?}")]
    SingularPartition {
        /// The q2 joint(s), comma-separated.
        joint: String,
        /// The smallest |J2| (σ_min(J2) for m = 2) found (0 when a sign change was found).
        abs_j2: f64,
        /// The threshold.
        min_abs_j2: f64,
        /// Where.
        q: Vec<f64>,
    },
    /// No choice of q2 keeps J2 well-conditioned over the workspace.
    #[error("no choice of q2 keeps |J2| ≥ {min_abs_j2:.3e} over the workspace: the best, '{best}', reaches {abs_j2:.3e} (or det J2 changes sign); narrow the workspace or add joints")]
    NoPartition {
        /// The best candidate's joints, comma-separated.
        best: String,
        /// Its worst σ_min(J2).
        abs_j2: f64,
        /// The threshold.
        min_abs_j2: f64,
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
    ///
    /// Allocation-free. If `out` was sized for another model, the terms are NaN.
    pub fn terms(&self, data: &Data, out: &mut PlaneTerms) {
        let n = &self.normal;
        out.phi = n.dot(&data.tool_position) - self.offset;
        out.drift = n.x * data.tool_drift[0] + n.y * data.tool_drift[1] + n.z * data.tool_drift[2];
        if out.jacobian.len() != data.tool_jacobian.ncols() {
            out.jacobian.fill(f64::NAN);
            out.phi = f64::NAN;
            out.drift = f64::NAN;
            return;
        }
        for (j, col) in data.tool_jacobian.column_iter().enumerate() {
            out.jacobian[j] = n.x * col[0] + n.y * col[1] + n.z * col[2];
        }
    }
}


/// Φ(q) = [φ_1(p_tool(q)); …; φ_m(p_tool(q))] = 0: one surface (m = 1) or two at once
/// (m = 2, a groove), all on the model's tool point.
#[derive(Debug, Clone)]
pub struct Constraint {
    surfaces: Vec<Surface>,
}

impl Constraint {
    /// A constraint of 1 ..= [`MAX_CONSTRAINTS`] surfaces.
    pub fn new(surfaces: Vec<Surface>) -> Result<Constraint, ConstraintError> {
        if surfaces.is_empty() || surfaces.len() > MAX_CONSTRAINTS {
            return Err(ConstraintError::BadCount { got: surfaces.len(), max: MAX_CONSTRAINTS });
        }
        Ok(Constraint { surfaces })
    }

    /// One surface (m = 1).
    pub fn single(surface: impl Into<Surface>) -> Constraint {
        Constraint { surfaces: vec![surface.into()] }
    }

    /// Two surfaces at once (m = 2): the tool runs along their intersection.
    pub fn groove(a: impl Into<Surface>, b: impl Into<Surface>) -> Constraint {
        Constraint { surfaces: vec![a.into(), b.into()] }
    }

    /// Parse `SPEC[;SPEC]` (see [`Surface::parse`]); two specs make a groove.
    pub fn parse(spec: &str) -> Result<Constraint, ConstraintError> {
        Constraint::new(spec.split(';').map(|s| Surface::parse(s.trim())).collect::<Result<_, _>>()?)
    }

    /// Number of scalar constraints m.
    pub fn m(&self) -> usize {
        self.surfaces.len()
    }

    /// The surfaces.
    pub fn surfaces(&self) -> &[Surface] {
        &self.surfaces
    }

    /// Φ, J (m×n), J'q' from `data` after [`crate::compute_all_terms`] (tool pose, Jacobian,
    /// drift, velocity), for surface i with φ_i, g_i = ∇φ_i, S_i = ∇²φ_i at p = p_tool:
    ///
    /// ```text
    /// Φ_i = φ_i(p),   J_i = g_iᵀ J_p,   J_i' q' = g_i · (J_p' q') + (J_p q')ᵀ S_i (J_p q')
    /// ```
    ///
    /// (J_p the 3×n linear tool Jacobian, J_p' q' the tool drift). Allocation-free; `out`
    /// sized for another model or m gives NaN.
    pub fn terms(&self, data: &Data, out: &mut ConstraintTerms) {
        let m = self.surfaces.len();
        let n = data.tool_jacobian.ncols();
        if out.m != m || out.jacobian.ncols() != n {
            out.phi.fill(f64::NAN);
            out.jacobian.fill(f64::NAN);
            out.drift.fill(f64::NAN);
            return;
        }
        let p = data.tool_position;
        let a = Vector3::new(data.tool_drift[0], data.tool_drift[1], data.tool_drift[2]);
        let pd = Vector3::new(data.tool_velocity[0], data.tool_velocity[1], data.tool_velocity[2]);
        for (i, s) in self.surfaces.iter().enumerate() {
            let SurfacePoint { phi, gradient: g, hessian: h } = s.eval(&p);
            out.phi[i] = phi;
            out.gradient[i] = g;
            out.hessian[i] = h;
            out.drift[i] = g.dot(&a) + pd.dot(&(h * pd));
            for (j, col) in data.tool_jacobian.column_iter().enumerate() {
                out.jacobian[(i, j)] = g.x * col[0] + g.y * col[1] + g.z * col[2];
            }
        }
    }
}

impl From<Plane> for Constraint {
    fn from(p: Plane) -> Constraint {
        Constraint::single(p)
    }
}

/// Constraint terms at one state (m = 1 or 2), from [`Constraint::terms`].
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintTerms {
    /// Φ_i (m); > 0 on the arm's side.
    pub phi: DVector<f64>,
    /// J = ∂Φ/∂q (m×n).
    pub jacobian: DMatrix<f64>,
    /// J'(q,q')q' (m).
    pub drift: DVector<f64>,
    /// ∇φ_i at the tool point (entries ≥ m unused).
    pub gradient: [Vector3<f64>; MAX_CONSTRAINTS],
    /// ∇²φ_i at the tool point (entries ≥ m unused).
    pub hessian: [Matrix3<f64>; MAX_CONSTRAINTS],
    pub(crate) m: usize,
}

impl ConstraintTerms {
    /// Zeroed terms for `model` and `constraint` (allocates; do it once).
    pub fn new(model: &Model, constraint: &Constraint) -> ConstraintTerms {
        let m = constraint.m();
        ConstraintTerms {
            phi: DVector::zeros(m),
            jacobian: DMatrix::zeros(m, model.nv()),
            drift: DVector::zeros(m),
            gradient: [Vector3::zeros(); MAX_CONSTRAINTS],
            hessian: [Matrix3::zeros(); MAX_CONSTRAINTS],
            m,
        }
    }

    /// Number of constraints m.
    pub fn m(&self) -> usize {
        self.m
    }
}
