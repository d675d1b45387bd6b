//! The reduced (constrained) dynamics of the paper (Bartolini, Ferrara, Punta 2000, §4,
//! eq. 14–16; restated in `ALGORITHM.md` §3), for m = 1 or 2 constraints.
//!
//! Sign convention: `M q'' + C q' + g = τ + Jᵀ λ` (eq. 14), Φ > 0 on the arm's side, λ > 0
//! pressing (see [`crate::constraint`]). Partition q = [q1; q2] ([`Partition`]): q2 = m
//! joints with J2 = ∂Φ/∂q2 (m×m) invertible, q1 the other n − m joints in model order.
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
// Index loops mirror the matrix formulas (rows/columns of q1, q2 and m ≤ 2 blocks).
#![allow(clippy::needless_range_loop)]
use nalgebra::{DMatrix, DVector, Vector3};

use crate::constraint::{ConstraintTerms, Plane, PlaneTerms, MAX_CONSTRAINTS};
use crate::linalg::{cholesky_in_place, cholesky_solve, inv_small, Small};
use crate::partition::Partition;
use crate::{Data, Model};

/// The reduced quantities of ALGORITHM.md §3 (eq. 15–16) at one state, plus scratch.
#[derive(Debug, Clone)]
pub struct Reduced {
    /// H, n×(n−m): rows of q1 = I, rows of q2 = −J2⁻¹ J1.
    pub h: DMatrix<f64>,
    /// H⁺ = H (HᵀH)⁻¹, n×(n−m) (eq. 16).
    pub h_pinv: DMatrix<f64>,
    /// Z = (J M⁻¹ Jᵀ)⁻¹ J M⁻¹, m×n; Z Jᵀ = I.
    pub z: DMatrix<f64>,
    /// M* = Hᵀ M H, (n−m)×(n−m).
    pub m_star: DMatrix<f64>,
    /// H' q1' (n): zero on q1 rows, −J2⁻¹ J'(q,q')q' on the q2 rows.
    pub hdot_qd1: DVector<f64>,
    /// Cλ q1' = M H' q1' + C(q,q') q' (n), with q' = the `v` given.
    pub c_lambda_qd1: DVector<f64>,
    /// C* q1' = Hᵀ Cλ q1' (n−m).
    pub c_star_qd1: DVector<f64>,
    /// g* = Hᵀ g (n−m).
    pub g_star: DVector<f64>,
    /// The matrix Cλ = M H' + C H (n×(n−m)), written only by [`compute_c_lambda`] /
    /// [`compute_c_lambda_terms`] (Cλ q1' = [`Reduced::c_lambda_qd1`] for v tangent).
    pub c_lambda: DMatrix<f64>,
    /// H' (n×(n−m)), written only by [`compute_c_lambda`] / [`compute_c_lambda_terms`].
    pub h_dot: DMatrix<f64>,
    /// q1' = v on the q1 rows (n−m).
    pub qd1: DVector<f64>,
    /// J2 = ∂Φ/∂q2 for m = 1; det J2 for m = 2.
    pub j2: f64,
    /// J2 (m×m): row r = constraint r, column s = joint `partition.q2()[s]`.
    pub j2_matrix: DMatrix<f64>,
    /// M⁻¹ Jᵀ (n) for m = 1 (for m = 2 the first constraint's column).
    pub minv_jt: DVector<f64>,
    /// M⁻¹ Jᵀ (n×m).
    pub minv_jt_matrix: DMatrix<f64>,
    /// J M⁻¹ Jᵀ for m = 1; its determinant for m = 2.
    pub j_minv_jt: f64,
    /// J M⁻¹ Jᵀ (m×m).
    pub j_minv_jt_matrix: DMatrix<f64>,
    pub(crate) m: usize,
    pub(crate) chol: DMatrix<f64>,
    pub(crate) tmp_nk: DMatrix<f64>,
    pub(crate) rhs: DVector<f64>,
    /// J'(q,q') (m×n), scratch of [`compute_c_lambda_terms`].
    pub(crate) j_dot: DMatrix<f64>,
}

impl Reduced {
    /// Workspace for `model` with m constraints (1 ≤ m ≤ [`MAX_CONSTRAINTS`]; another m
    /// gives NaN outputs from every compute function). Allocates; do it once.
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
            j2_matrix: DMatrix::zeros(m, m),
            minv_jt: DVector::zeros(n),
            minv_jt_matrix: DMatrix::zeros(n, m),
            j_minv_jt: 0.0,
            j_minv_jt_matrix: DMatrix::zeros(m, m),
            m,
            chol: DMatrix::zeros(n, n),
            tmp_nk: DMatrix::zeros(n, k),
            rhs: DVector::zeros(n),
            j_dot: DMatrix::zeros(m, n),
        }
    }

    /// Number of constraints m of this workspace.
    pub fn m(&self) -> usize {
        self.m
    }
}

/// Reduced quantities (eq. 15–16) for the plane (m = 1) from `data` after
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
    if out.m != 1 || plane_terms.jacobian.len() != model.nv() {
        return poison(out);
    }
    reduced_core(model, data, |_, j| plane_terms.jacobian[j], |_| plane_terms.drift, partition, v, out);
}

/// Reduced quantities (eq. 15–16) for a general [`crate::Constraint`] (m = 1 or 2) from
/// `data` after [`crate::compute_all_terms`] at (q, v) and `terms` from
/// [`crate::Constraint::terms`] on that data; as [`compute_reduced`] otherwise
/// (H'q1' = [0; −J2⁻¹ J'(q,v)v] on the q2 rows). Allocation-free, never panics.
pub fn compute_reduced_terms(
    model: &Model,
    data: &Data,
    terms: &ConstraintTerms,
    partition: &Partition,
    v: &[f64],
    out: &mut Reduced,
) {
    if out.m != terms.m() || terms.jacobian.ncols() != model.nv() {
        return poison(out);
    }
    reduced_core(model, data, |r, j| terms.jacobian[(r, j)], |r| terms.drift[r], partition, v, out);
}

fn reduced_core(
    model: &Model,
    data: &Data,
    jac: impl Fn(usize, usize) -> f64,
    drift: impl Fn(usize) -> f64,
    partition: &Partition,
    v: &[f64],
    out: &mut Reduced,
) {
    let n = model.nv();
    let m = out.m;
    let k = n.saturating_sub(m);
    if !(1..=MAX_CONSTRAINTS).contains(&m)
        || partition.q2.len() != m
        || out.h.nrows() != n
        || data.mass_matrix.nrows() != n
        || partition.q1.len() != k
        || v.len() != n
    {
        return poison(out);
    }
    let q2 = &partition.q2;
    // J2 and its inverse (closed form, m ≤ 2).
    let mut j2: Small = [[0.0; 2]; 2];
    for (r, row) in j2.iter_mut().enumerate().take(m) {
        for (s, &i) in q2.iter().enumerate() {
            row[s] = jac(r, i);
            out.j2_matrix[(r, s)] = row[s];
        }
    }
    let (j2inv, det) = inv_small(m, &j2);
    out.j2 = det;
    // H = [I; −J2⁻¹ J1] (rows in model order), q1' = v on the q1 rows.
    out.h.fill(0.0);
    for (c, &i1) in partition.q1.iter().enumerate() {
        out.h[(i1, c)] = 1.0;
        for (s, &i2) in q2.iter().enumerate() {
            let mut u = 0.0;
            for (r, jr) in j2inv[s].iter().enumerate().take(m) {
                u -= jr * jac(r, i1);
            }
            out.h[(i2, c)] = u;
        }
        out.qd1[c] = v[i1];
    }
    // H⁺ = H (HᵀH)⁻¹ with HᵀH = I + UᵀU (U = the q2 rows of H, m×k), by Woodbury:
    // (I + UᵀU)⁻¹ = I − Uᵀ W U, W = (I_m + U Uᵀ)⁻¹; so H⁺ = H − (H Uᵀ) W U.
    let mut uut: Small = [[0.0; 2]; 2];
    for a in 0..m {
        for b in 0..m {
            let mut acc = if a == b { 1.0 } else { 0.0 };
            for c in 0..k {
                acc += out.h[(q2[a], c)] * out.h[(q2[b], c)];
            }
            uut[a][b] = acc;
        }
    }
    let (w, _) = inv_small(m, &uut);
    for r in 0..n {
        // (H Uᵀ W)_r (m entries)
        let mut hu = [0.0; 2];
        for (s, hus) in hu.iter_mut().enumerate().take(m) {
            for c in 0..k {
                *hus += out.h[(r, c)] * out.h[(q2[s], c)];
            }
        }
        let mut huw = [0.0; 2];
        for t in 0..m {
            for s in 0..m {
                huw[t] += hu[s] * w[s][t];
            }
        }
        for c in 0..k {
            let mut corr = 0.0;
            for t in 0..m {
                corr += huw[t] * out.h[(q2[t], c)];
            }
            out.h_pinv[(r, c)] = out.h[(r, c)] - corr;
        }
    }
    // M H (n×k), M* = Hᵀ M H.
    let mm = &data.mass_matrix;
    for c in 0..k {
        for r in 0..n {
            let mut acc = 0.0;
            for t in 0..n {
                acc += mm[(r, t)] * out.h[(t, c)];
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
    out.chol.copy_from(mm);
    let pd = cholesky_in_place(&mut out.chol);
    for r in 0..m {
        for i in 0..n {
            out.rhs[i] = jac(r, i);
        }
        if pd {
            cholesky_solve(&out.chol, &mut out.rhs);
        } else {
            out.rhs.fill(f64::NAN);
        }
        for i in 0..n {
            out.minv_jt_matrix[(i, r)] = out.rhs[i];
        }
    }
    let mut jmj: Small = [[0.0; 2]; 2];
    for a in 0..m {
        for b in 0..m {
            let mut acc = 0.0;
            for i in 0..n {
                acc += jac(a, i) * out.minv_jt_matrix[(i, b)];
            }
            jmj[a][b] = acc;
            out.j_minv_jt_matrix[(a, b)] = acc;
        }
    }
    let (jmj_inv, jmj_det) = inv_small(m, &jmj);
    out.j_minv_jt = jmj_det;
    for i in 0..n {
        out.minv_jt[i] = out.minv_jt_matrix[(i, 0)];
        for r in 0..m {
            let mut acc = 0.0;
            for t in 0..m {
                acc += jmj_inv[r][t] * out.minv_jt_matrix[(i, t)];
            }
            out.z[(r, i)] = acc;
        }
    }
    // H' q1' = [0; −J2⁻¹ J'(q,q')q'] (from d/dt (J q') = 0 on the manifold), then
    // Cλ q1' = M H' q1' + C(q,q') q' with C q' = bias − g.
    out.hdot_qd1.fill(0.0);
    let mut hd2 = [0.0; 2];
    for s in 0..m {
        for r in 0..m {
            hd2[s] -= j2inv[s][r] * drift(r);
        }
        out.hdot_qd1[q2[s]] = hd2[s];
    }
    for r in 0..n {
        let mut acc = data.bias[r] - data.gravity_torque[r];
        for s in 0..m {
            acc += mm[(r, q2[s])] * hd2[s];
        }
        out.c_lambda_qd1[r] = acc;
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
    out.minv_jt_matrix.fill(f64::NAN);
    out.j2_matrix.fill(f64::NAN);
    out.j_minv_jt_matrix.fill(f64::NAN);
    out.j2 = f64::NAN;
    out.j_minv_jt = f64::NAN;
}

/// The matrix Cλ = M H' + C(q,q') H (ALGORITHM.md §3, eq. 15) into `out.c_lambda` (and H' into
/// `out.h_dot`) for the plane, from `data` after [`crate::compute_all_terms`] **and**
/// [`crate::compute_coriolis_matrix`] at the same (q, v), and `out` after [`compute_reduced`].
/// C is the Christoffel-consistent Coriolis matrix; H' has the q2 rows
/// `−d/dt(J2⁻¹J1) = −J2⁻¹(J1' + J2' H_2)` (H_2 = the q2 rows of H), with J' = nᵀ J_p'(q,v).
/// Allocation-free.
pub fn compute_c_lambda(data: &Data, plane: &Plane, partition: &Partition, out: &mut Reduced) {
    if out.m != 1 {
        out.c_lambda.fill(f64::NAN);
        out.h_dot.fill(f64::NAN);
        return;
    }
    let nrm = plane.normal;
    c_lambda_core(
        data,
        |_, j| {
            let c = data.tool_jacobian_dot.column(j);
            nrm.x * c[0] + nrm.y * c[1] + nrm.z * c[2]
        },
        partition,
        out,
    );
}

/// Cλ = M H' + C H and H' (as [`compute_c_lambda`]) for a general constraint, from `terms`
/// of [`crate::Constraint::terms`] at that state. Row i of J' is
/// `∇φ_iᵀ J_p' + (J_p q')ᵀ ∇²φ_i J_p` (d/dt of ∇φ_iᵀ J_p). Allocation-free.
pub fn compute_c_lambda_terms(data: &Data, terms: &ConstraintTerms, partition: &Partition, out: &mut Reduced) {
    let m = terms.m();
    let n = data.tool_jacobian.ncols();
    if out.j_dot.nrows() != m || out.j_dot.ncols() != n {
        out.c_lambda.fill(f64::NAN);
        out.h_dot.fill(f64::NAN);
        return;
    }
    let pd = Vector3::new(data.tool_velocity[0], data.tool_velocity[1], data.tool_velocity[2]);
    for r in 0..m {
        let g = terms.gradient[r];
        let sp = terms.hessian[r] * pd;
        for j in 0..n {
            let jd = data.tool_jacobian_dot.column(j);
            let jp = data.tool_jacobian.column(j);
            out.j_dot[(r, j)] = g.x * jd[0] + g.y * jd[1] + g.z * jd[2] + sp.x * jp[0] + sp.y * jp[1] + sp.z * jp[2];
        }
    }
    let j_dot = std::mem::replace(&mut out.j_dot, DMatrix::zeros(0, 0));
    c_lambda_core(data, |r, j| j_dot[(r, j)], partition, out);
    out.j_dot = j_dot;
}

fn c_lambda_core(data: &Data, jd: impl Fn(usize, usize) -> f64, partition: &Partition, out: &mut Reduced) {
    let n = out.h.nrows();
    let k = out.h.ncols();
    let m = out.m;
    if data.coriolis.nrows() != n || partition.q1.len() != k || partition.q2.len() != m || !(1..=MAX_CONSTRAINTS).contains(&m) {
        out.c_lambda.fill(f64::NAN);
        out.h_dot.fill(f64::NAN);
        return;
    }
    let q2 = &partition.q2;
    let mut j2: Small = [[0.0; 2]; 2];
    for (r, row) in j2.iter_mut().enumerate().take(m) {
        for s in 0..m {
            row[s] = out.j2_matrix[(r, s)];
        }
    }
    let (j2inv, _) = inv_small(m, &j2);
    out.h_dot.fill(0.0);
    for (c, &i1) in partition.q1.iter().enumerate() {
        // T = J1' + J2' H_2 (column c), then H'_2 = −J2⁻¹ T.
        let mut t = [0.0; 2];
        for (r, tr) in t.iter_mut().enumerate().take(m) {
            *tr = jd(r, i1);
            for s in 0..m {
                *tr += jd(r, q2[s]) * out.h[(q2[s], c)];
            }
        }
        for s in 0..m {
            let mut acc = 0.0;
            for r in 0..m {
                acc -= j2inv[s][r] * t[r];
            }
            out.h_dot[(q2[s], c)] = acc;
        }
    }
    let mm = &data.mass_matrix;
    for c in 0..k {
        for r in 0..n {
            let mut acc = 0.0;
            for &i2 in q2.iter() {
                acc += mm[(r, i2)] * out.h_dot[(i2, c)];
            }
            for t in 0..n {
                acc += data.coriolis[(r, t)] * out.h[(t, c)];
            }
            out.c_lambda[(r, c)] = acc;
        }
    }
}
