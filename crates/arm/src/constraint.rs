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
        let n = model.nv();
        if lower.len() != n || upper.len() != n {
            return Err(ConstraintError::BadWorkspace(format!(
                "bounds have {} and {} entries, the model has {n} joints",
                lower.len(),
                upper.len()
            )));
        }
        for k in 0..n {
            if !(lower[k].is_finite() && upper[k].is_finite() && lower[k] <= upper[k]) {
                return Err(ConstraintError::BadWorkspace(format!(
                    "joint '{}': [{}, {}] is not a finite interval",
                    model.joint_names()[k],
                    lower[k],
                    upper[k]
                )));
            }
        }
        let i2 = self.q2[0];
        let mut data = Data::new(model);
        let mut q = vec![0.0; n];
        let mut worst = (f64::INFINITY, q.clone());
        let mut seen_pos = false;
        let mut seen_neg = false;
        let mut sign_change_at: Option<Vec<f64>> = None;
        let mut eval = |q: &[f64], data: &mut Data| {
            crate::compute_tool_jacobian(model, data, q);
            let c = data.tool_jacobian.column(i2);
            let j2 = plane.normal.x * c[0] + plane.normal.y * c[1] + plane.normal.z * c[2];
            if j2.abs() < worst.0 || j2.is_nan() {
                worst = (if j2.is_nan() { 0.0 } else { j2.abs() }, q.to_vec());
            }
            if j2 > 0.0 {
                seen_pos = true;
            } else if j2 < 0.0 {
                seen_neg = true;
            }
            if seen_pos && seen_neg && sign_change_at.is_none() {
                sign_change_at = Some(q.to_vec());
            }
        };
        // Regular grid including every corner: k points per joint, k^n ≤ ~4096.
        let k = ((4096f64).powf(1.0 / n.max(1) as f64).floor() as usize).clamp(2, 9);
        let total = k.checked_pow(n as u32).unwrap_or(usize::MAX).min(1 << 20);
        for idx in 0..total {
            let mut r = idx;
            for j in 0..n {
                let t = (r % k) as f64 / (k - 1) as f64;
                r /= k;
                q[j] = lower[j] + t * (upper[j] - lower[j]);
            }
            eval(&q, &mut data);
        }
        // Deterministic pseudo-random samples (xorshift64*).
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..2048 {
            for j in 0..n {
                state ^= state >> 12;
                state ^= state << 25;
                state ^= state >> 27;
                let u = (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
                q[j] = lower[j] + u * (upper[j] - lower[j]);
            }
            eval(&q, &mut data);
        }
        if worst.0 < min_abs_j2 {
            return Err(ConstraintError::SingularPartition {
                joint: self.q2_name.clone(),
                abs_j2: worst.0,
                min_abs_j2,
                q: worst.1,
            });
        }
        if let Some(q) = sign_change_at {
            // J2 is continuous and the box connected: a sign change means a zero inside.
            return Err(ConstraintError::SingularPartition { joint: self.q2_name.clone(), abs_j2: 0.0, min_abs_j2, q });
        }
        Ok(())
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
    /// The matrix Cλ = M H' + C H (n×(n−m)), written only by [`compute_c_lambda`]
    /// (Cλ q1' = [`Reduced::c_lambda_qd1`] for v tangent to the plane).
    pub c_lambda: DMatrix<f64>,
    /// H' (n×(n−m)), written only by [`compute_c_lambda`].
    pub h_dot: DMatrix<f64>,
    /// q1' = v on the q1 rows (n−m).
    pub qd1: DVector<f64>,
    /// J2 = ∂Φ/∂q2 (m = 1).
    pub j2: f64,
    /// M⁻¹ Jᵀ (n).
    pub minv_jt: DVector<f64>,
    /// J M⁻¹ Jᵀ (m = 1).
    pub j_minv_jt: f64,
    pub(crate) m: usize,
    pub(crate) chol: DMatrix<f64>,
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
            qd1: DVector::zeros(k),
            c_lambda: DMatrix::zeros(n, k),
            h_dot: DMatrix::zeros(n, k),
            j2: 0.0,
            minv_jt: DVector::zeros(n),
            j_minv_jt: 0.0,
            m,
            chol: DMatrix::zeros(n, n),
            tmp_nk: DMatrix::zeros(n, k),
        }
    }
}

/// Reduced quantities (ALGORITHM.md §3, eq. 15–16) from `data` after
/// [`crate::compute_all_terms`] at (q, v) and `plane_terms` from [`Plane::terms`] on that data.
///
/// `v` must be the velocity given to `compute_all_terms`; q1' = v on the q1 rows. The
/// velocity terms are evaluated at that `v`: `C(q,v)v = bias − g` and
/// `H'q1' = [0; −J2⁻¹ J'(q,v)v]` (from d/dt(J q') = 0 on the manifold), so Cλ q1' is exact
/// when J v = 0 (v tangent to the plane), as it is along a constrained motion.
///
/// M⁻¹Jᵀ is obtained by an in-place Cholesky factorisation of M (scratch in `out`).
/// Allocation-free and never panics: mismatched sizes (or m ≠ 1) give NaN outputs, a
/// singular J2 gives non-finite H, and a non-positive-definite M gives NaN in Z.
pub fn compute_reduced(
    model: &Model,
    data: &Data,
    plane_terms: &PlaneTerms,
    partition: &Partition,
    v: &[f64],
    out: &mut Reduced,
) {
    let n = model.nv();
    let k = n.saturating_sub(1);
    if out.m != 1
        || out.h.nrows() != n
        || data.mass_matrix.nrows() != n
        || plane_terms.jacobian.len() != n
        || partition.q1.len() != k
        || v.len() != n
    {
        poison(out);
        return;
    }
    let i2 = partition.q2[0];
    let jac = &plane_terms.jacobian;
    let j2 = jac[i2];
    out.j2 = j2;
    // H = [I; −J2⁻¹ J1] (rows in model order), q1' = v on the q1 rows.
    out.h.fill(0.0);
    for (c, &i1) in partition.q1.iter().enumerate() {
        out.h[(i1, c)] = 1.0;
        out.h[(i2, c)] = -jac[i1] / j2;
        out.qd1[c] = v[i1];
    }
    // H⁺ = H (HᵀH)⁻¹ with HᵀH = I + u uᵀ (u = the q2 row of H): Sherman–Morrison,
    // (HᵀH)⁻¹ = I − u uᵀ / (1 + uᵀu).
    let mut uu = 0.0;
    for c in 0..k {
        uu += out.h[(i2, c)] * out.h[(i2, c)];
    }
    let s = 1.0 / (1.0 + uu);
    for r in 0..n {
        // (H u)_r
        let mut hu = 0.0;
        for c in 0..k {
            hu += out.h[(r, c)] * out.h[(i2, c)];
        }
        for c in 0..k {
            out.h_pinv[(r, c)] = out.h[(r, c)] - hu * out.h[(i2, c)] * s;
        }
    }
    // M H (n×k), M* = Hᵀ M H.
    let m = &data.mass_matrix;
    for c in 0..k {
        for r in 0..n {
            let mut acc = 0.0;
            for t in 0..n {
                acc += m[(r, t)] * out.h[(t, c)];
            }
            out.tmp_nk[(r, c)] = acc;
        }
    }
    for a in 0..k {
        for b in 0..k {
            let mut acc = 0.0;
            for t in 0..n {
                acc += out.h[(t, a)] * out.tmp_nk[(t, b)];
            }
            out.m_star[(a, b)] = acc;
        }
    }
    // M⁻¹ Jᵀ by Cholesky (in the scratch), J M⁻¹ Jᵀ, Z = (J M⁻¹ Jᵀ)⁻¹ (M⁻¹ Jᵀ)ᵀ.
    out.chol.copy_from(m);
    let pd = cholesky_in_place(&mut out.chol);
    for r in 0..n {
        out.minv_jt[r] = jac[r];
    }
    if pd {
        cholesky_solve(&out.chol, &mut out.minv_jt);
    } else {
        out.minv_jt.fill(f64::NAN);
    }
    out.j_minv_jt = jac.dot(&out.minv_jt);
    for r in 0..n {
        out.z[(0, r)] = out.minv_jt[r] / out.j_minv_jt;
    }
    // H' q1' = [0; −J2⁻¹ J'(q,q')q'] (from d/dt (J q') = 0 on the manifold), then
    // Cλ q1' = M H' q1' + C(q,q') q' with C q' = bias − g.
    out.hdot_qd1.fill(0.0);
    let hd2 = -plane_terms.drift / j2;
    out.hdot_qd1[i2] = hd2;
    for r in 0..n {
        out.c_lambda_qd1[r] = m[(r, i2)] * hd2 + data.bias[r] - data.gravity_torque[r];
    }
    // C* q1' = Hᵀ Cλ q1', g* = Hᵀ g.
    for c in 0..k {
        let mut cs = 0.0;
        let mut gs = 0.0;
        for t in 0..n {
            cs += out.h[(t, c)] * out.c_lambda_qd1[t];
            gs += out.h[(t, c)] * data.gravity_torque[t];
        }
        out.c_star_qd1[c] = cs;
        out.g_star[c] = gs;
    }
}

fn poison(out: &mut Reduced) {
    out.h.fill(f64::NAN);
    out.h_pinv.fill(f64::NAN);
    out.z.fill(f64::NAN);
    out.m_star.fill(f64::NAN);
    out.hdot_qd1.fill(f64::NAN);
    out.c_lambda_qd1.fill(f64::NAN);
    out.c_star_qd1.fill(f64::NAN);
    out.g_star.fill(f64::NAN);
    out.qd1.fill(f64::NAN);
    out.minv_jt.fill(f64::NAN);
    out.j2 = f64::NAN;
    out.j_minv_jt = f64::NAN;
}

/// In-place Cholesky A = L Lᵀ (lower triangle holds L). False if A is not positive definite.
fn cholesky_in_place(a: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in (j + 1)..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    true
}

/// Solve L Lᵀ x = b in place (L from [`cholesky_in_place`]).
fn cholesky_solve(l: &DMatrix<f64>, b: &mut DVector<f64>) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

/// The matrix Cλ = M H' + C(q,q') H (ALGORITHM.md §3, eq. 15) into `out.c_lambda` (and H' into
/// `out.h_dot`), from `data` after [`crate::compute_all_terms`] **and**
/// [`crate::compute_coriolis_matrix`] at the same (q, v), and `out` after [`compute_reduced`].
/// C is the Christoffel-consistent Coriolis matrix; H' has the q2 row
/// `−d/dt(J2⁻¹J1) = −(J1' − J2⁻¹J1 J2')/J2`, with J' = nᵀ J_tool'(q,v). Allocation-free.
pub fn compute_c_lambda(data: &Data, plane: &Plane, partition: &Partition, out: &mut Reduced) {
    let n = out.h.nrows();
    let k = out.h.ncols();
    if data.coriolis.nrows() != n || partition.q1.len() != k || out.m != 1 {
        out.c_lambda.fill(f64::NAN);
        out.h_dot.fill(f64::NAN);
        return;
    }
    let i2 = partition.q2[0];
    let nrm = &plane.normal;
    let jd = |j: usize| {
        let c = data.tool_jacobian_dot.column(j);
        nrm.x * c[0] + nrm.y * c[1] + nrm.z * c[2]
    };
    let jd2 = jd(i2);
    out.h_dot.fill(0.0);
    for (c, &i1) in partition.q1.iter().enumerate() {
        out.h_dot[(i2, c)] = (-jd(i1) - out.h[(i2, c)] * jd2) / out.j2;
    }
    let m = &data.mass_matrix;
    for c in 0..k {
        for r in 0..n {
            let mut acc = m[(r, i2)] * out.h_dot[(i2, c)];
            for t in 0..n {
                acc += data.coriolis[(r, t)] * out.h[(t, c)];
            }
            out.c_lambda[(r, c)] = acc;
        }
    }
}
