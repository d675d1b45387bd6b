//! Kinematics and dynamics algorithms (world-frame spatial algebra, allocation-free).
//!
//! Spatial vectors are taken at the world origin O: a motion vector is (ω, v_O) with v_O the
//! velocity of the body point passing through O; a force vector is (moment about O, force).
//! The spatial inertia of a body with mass m, centre of mass c (world) and rotational inertia
//! I_c about c is kept as (m, h = m·c, I_O = I_c + m(|c|²·1 − c cᵀ)), so that
//! `I·(ω, v) = (I_O ω + h × v, m v − h × ω)` and composite inertias are plain sums.
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};

use crate::{Data, JointKind, LinkId, Model};

#[inline(always)]
pub(crate) fn rodrigues(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Matrix3::new(
        c + t * x * x,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        c + t * y * y,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        c + t * z * z,
    )
}

/// Inputs of the right size for this model and workspace? (Never panic on a mismatch:
/// the caller then fills the outputs with NaN.)
#[inline(always)]
fn sizes_ok(model: &Model, data: &Data, xs: &[&[f64]]) -> bool {
    let n = model.nv();
    data.nv == n && xs.iter().all(|x| x.len() == n)
}

fn poison(data: &mut Data) {
    data.mass_matrix.fill(f64::NAN);
    data.bias.fill(f64::NAN);
    data.gravity_torque.fill(f64::NAN);
    data.tau.fill(f64::NAN);
    data.tool_position.fill(f64::NAN);
    data.tool_rotation.fill(f64::NAN);
    data.tool_jacobian.fill(f64::NAN);
    data.tool_drift.fill(f64::NAN);
    data.tool_velocity.fill(f64::NAN);
}

/// Body poses, world joint axes and motion subspaces S_i.
#[inline(always)]
fn fk_bodies(model: &Model, data: &mut Data, q: &[f64]) {
    for (k, b) in model.bodies.iter().enumerate() {
        let i = k + 1;
        let rp = data.rot[k];
        let a = if b.rot_is_identity { rp } else { rp * b.rot };
        let mut p = data.pos[k] + rp * b.trans;
        let aw = a * b.axis;
        match b.kind {
            JointKind::Revolute => {
                data.rot[i] = a * rodrigues(&b.axis, q[k]);
                data.s_ang[i] = aw;
                data.s_lin[i] = p.cross(&aw);
            }
            JointKind::Prismatic => {
                data.rot[i] = a;
                p += aw * q[k];
                data.s_ang[i] = Vector3::zeros();
                data.s_lin[i] = aw;
            }
        }
        data.pos[i] = p;
        data.axis_w[i] = aw;
    }
}

#[inline(always)]
fn tool_pose(model: &Model, data: &mut Data) {
    let t = &model.tool;
    let r = data.rot[t.body];
    data.tool_position = data.pos[t.body] + r * t.trans;
    data.tool_rotation = r * t.rot;
}

#[inline(always)]
fn tool_jac(model: &Model, data: &mut Data) {
    let p = data.tool_position;
    let nb = model.tool.body;
    let n = model.nv();
    for j in 0..n {
        let i = j + 1;
        let (w, l) = if i <= nb {
            (data.s_ang[i], data.s_lin[i] + data.s_ang[i].cross(&p))
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        let mut col = data.tool_jacobian.column_mut(j);
        col[0] = l.x;
        col[1] = l.y;
        col[2] = l.z;
        col[3] = w.x;
        col[4] = w.y;
        col[5] = w.z;
    }
}

/// World spatial inertia of each body (m, h, I_O).
#[inline(always)]
fn world_inertias(model: &Model, data: &mut Data) {
    for (k, b) in model.bodies.iter().enumerate() {
        let i = k + 1;
        let r = data.rot[i];
        let m = b.inertia.mass;
        let c = data.pos[i] + r * b.inertia.com;
        let ic = r * b.inertia.i_com * r.transpose();
        let cc = c.norm_squared();
        let mut io = ic - (c * c.transpose()) * m;
        io[(0, 0)] += m * cc;
        io[(1, 1)] += m * cc;
        io[(2, 2)] += m * cc;
        data.in_m[i] = m;
        data.in_h[i] = c * m;
        data.in_i[i] = io;
    }
}

/// Composite inertias Ic_i = Σ_{j ≥ i} I_j.
#[inline(always)]
fn composite(data: &mut Data, n: usize) {
    let mut m = 0.0;
    let mut h = Vector3::zeros();
    let mut io = Matrix3::zeros();
    for i in (1..=n).rev() {
        m += data.in_m[i];
        h += data.in_h[i];
        io += data.in_i[i];
        data.cc_m[i] = m;
        data.cc_h[i] = h;
        data.cc_i[i] = io;
    }
}

/// CRBA from composite inertias: M_ij = S_iᵀ Ic_j S_j for i ≤ j.
#[inline(always)]
fn mass_from_composite(data: &mut Data, n: usize) {
    for j in 1..=n {
        let (sw, sv) = (data.s_ang[j], data.s_lin[j]);
        let fa = data.cc_i[j] * sw + data.cc_h[j].cross(&sv);
        let fl = sv * data.cc_m[j] - data.cc_h[j].cross(&sw);
        for i in 1..=j {
            let mij = data.s_ang[i].dot(&fa) + data.s_lin[i].dot(&fl);
            data.mass_matrix[(i - 1, j - 1)] = mij;
            data.mass_matrix[(j - 1, i - 1)] = mij;
        }
    }
}

/// g(q) from composite inertias: g_i = S_iᵀ Ic_i (0, −g).
#[inline(always)]
fn gravity_from_composite(model: &Model, data: &mut Data, n: usize) {
    let ag = -model.gravity;
    for i in 1..=n {
        let fa = data.cc_h[i].cross(&ag);
        let fl = ag * data.cc_m[i];
        data.gravity_torque[i - 1] = data.s_ang[i].dot(&fa) + data.s_lin[i].dot(&fl);
    }
}

/// Forward pass of RNEA: velocities v_i and accelerations a_i (with `a0` the base
/// acceleration; `qdd = None` means q'' = 0), then body forces f_i = I_i a_i + v_i ×* I_i v_i.
#[inline(always)]
fn rnea_forward(model: &Model, data: &mut Data, v: &[f64], qdd: Option<&[f64]>, a0: Vector3<f64>) {
    let mut w = Vector3::zeros();
    let mut vo = Vector3::zeros();
    let mut aw = Vector3::zeros();
    let mut al = a0;
    for k in 0..model.nv() {
        let i = k + 1;
        let (sw, sv) = (data.s_ang[i], data.s_lin[i]);
        let qd = v[k];
        let (jw, jv) = (sw * qd, sv * qd);
        w += jw;
        vo += jv;
        // a_i = a_{i-1} + S q'' + v_i ×m (S q')
        aw += w.cross(&jw);
        al += w.cross(&jv) + vo.cross(&jw);
        if let Some(a) = qdd {
            aw += sw * a[k];
            al += sv * a[k];
        }
        data.v_ang[i] = w;
        data.v_lin[i] = vo;
        data.a_ang[i] = aw;
        data.a_lin[i] = al;
        // f = I a + v ×* (I v)
        let (m, h, io) = (data.in_m[i], data.in_h[i], data.in_i[i]);
        let ia_w = io * aw + h.cross(&al);
        let ia_l = al * m - h.cross(&aw);
        let iv_w = io * w + h.cross(&vo);
        let iv_l = vo * m - h.cross(&w);
        data.f_ang[i] = ia_w + w.cross(&iv_w) + vo.cross(&iv_l);
        data.f_lin[i] = ia_l + w.cross(&iv_l);
    }
}

/// Backward pass of RNEA: τ_i = S_iᵀ Σ_{j ≥ i} f_j, written into `out`.
#[inline(always)]
fn rnea_backward(data: &mut Data, n: usize, target: Target) {
    let Data { s_ang, s_lin, f_ang, f_lin, bias, tau, .. } = data;
    let out = match target {
        Target::Bias => bias,
        Target::Tau => tau,
    };
    let mut fa = Vector3::zeros();
    let mut fl = Vector3::zeros();
    for i in (1..=n).rev() {
        fa += f_ang[i];
        fl += f_lin[i];
        out[i - 1] = s_ang[i].dot(&fa) + s_lin[i].dot(&fl);
    }
}

#[derive(Clone, Copy)]
enum Target {
    Bias,
    Tau,
}

/// Tool velocity J q' from the forward pass.
#[inline(always)]
fn tool_velocity(model: &Model, data: &mut Data) {
    let b = model.tool.body;
    let (w, vo) = (data.v_ang[b], data.v_lin[b]);
    let vp = vo + w.cross(&data.tool_position);
    data.tool_velocity = Vector6::new(vp.x, vp.y, vp.z, w.x, w.y, w.z);
}

/// Tool drift J'q' from the velocity-product accelerations (gravity-free forward pass).
#[inline(always)]
fn tool_drift(model: &Model, data: &mut Data) {
    let b = model.tool.body;
    let p = data.tool_position;
    let (w, vo, aw, al) = (data.v_ang[b], data.v_lin[b], data.a_ang[b], data.a_lin[b]);
    let vp = vo + w.cross(&p);
    let ap = al + aw.cross(&p) + w.cross(&vp);
    data.tool_drift[0] = ap.x;
    data.tool_drift[1] = ap.y;
    data.tool_drift[2] = ap.z;
    data.tool_drift[3] = aw.x;
    data.tool_drift[4] = aw.y;
    data.tool_drift[5] = aw.z;
}

/// Forward kinematics: every body pose and the tool pose (`tool_position`, `tool_rotation`).
///
/// `q` must have length [`Model::nv`] (and `data` come from [`Data::new`] on this model);
/// otherwise the outputs are set to NaN (never panics).
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    if !sizes_ok(model, data, &[q]) {
        return poison(data);
    }
    fk_bodies(model, data, q);
    tool_pose(model, data);
}

/// Forward kinematics plus the 6×n tool Jacobian `tool_jacobian` (world axes; rows 0..3
/// linear velocity of the tool origin, rows 3..6 angular velocity). Allocation-free.
pub fn compute_tool_jacobian(model: &Model, data: &mut Data, q: &[f64]) {
    if !sizes_ok(model, data, &[q]) {
        return poison(data);
    }
    fk_bodies(model, data, q);
    tool_pose(model, data);
    tool_jac(model, data);
}

/// One full model evaluation at (q, q'): tool pose, `tool_jacobian`, `tool_drift`
/// (J'(q,q')q'), `mass_matrix` M(q) (CRBA), `bias` C(q,q')q' + g(q) (RNEA with q'' = 0) and
/// `gravity_torque` g(q), in the convention of ALGORITHM.md §3 eq. 14:
/// `M q'' + C q' + g = τ + Jᵀλ`. Also leaves `tau` untouched.
///
/// Allocation-free. Inputs of the wrong length give NaN outputs (never panics).
pub fn compute_all_terms(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    if !sizes_ok(model, data, &[q, v]) {
        return poison(data);
    }
    let n = model.nv();
    fk_bodies(model, data, q);
    tool_pose(model, data);
    tool_jac(model, data);
    world_inertias(model, data);
    composite(data, n);
    mass_from_composite(data, n);
    gravity_from_composite(model, data, n);
    // Velocity products without gravity: their accelerations give the drift, their forces C q'.
    rnea_forward(model, data, v, None, Vector3::zeros());
    tool_velocity(model, data);
    tool_drift(model, data);
    rnea_backward(data, n, Target::Bias);
    data.bias += &data.gravity_torque;
}

/// Recursive Newton–Euler inverse dynamics: τ = M(q) a + C(q,v) v + g(q) (eq. 14 with λ = 0),
/// written to `data.tau` (also updates the body poses). Allocation-free.
pub fn rnea<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], a: &[f64]) -> &'d DVector<f64> {
    if !sizes_ok(model, data, &[q, v, a]) {
        poison(data);
        return &data.tau;
    }
    fk_bodies(model, data, q);
    world_inertias(model, data);
    rnea_forward(model, data, v, Some(a), -model.gravity);
    rnea_backward(data, model.nv(), Target::Tau);
    &data.tau
}

/// Composite-rigid-body algorithm: the mass matrix M(q) into `data.mass_matrix` (both
/// triangles). Allocation-free.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    if !sizes_ok(model, data, &[q]) {
        poison(data);
        return &data.mass_matrix;
    }
    fk_bodies(model, data, q);
    world_inertias(model, data);
    composite(data, model.nv());
    mass_from_composite(data, model.nv());
    &data.mass_matrix
}

/// Bias C(q,v)v + g(q) into `data.bias` (RNEA with q'' = 0). Allocation-free.
pub fn nonlinear_effects<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> &'d DVector<f64> {
    if !sizes_ok(model, data, &[q, v]) {
        poison(data);
        return &data.bias;
    }
    fk_bodies(model, data, q);
    world_inertias(model, data);
    rnea_forward(model, data, v, None, -model.gravity);
    rnea_backward(data, model.nv(), Target::Bias);
    &data.bias
}

/// Gravity torque g(q) into `data.gravity_torque` (the torque holding the arm still).
/// Allocation-free.
pub fn compute_gravity<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DVector<f64> {
    if !sizes_ok(model, data, &[q]) {
        poison(data);
        return &data.gravity_torque;
    }
    fk_bodies(model, data, q);
    world_inertias(model, data);
    composite(data, model.nv());
    gravity_from_composite(model, data, model.nv());
    &data.gravity_torque
}

#[inline(always)]
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Coriolis matrix C(q,v) (Christoffel-consistent: Ṁ − 2C skew-symmetric, C v = C(q,v)v of
/// [`compute_all_terms`]) into `data.coriolis`, and the tool Jacobian derivative J'(q,v) into
/// `data.tool_jacobian_dot`. Also recomputes body poses and velocities. Allocation-free.
///
/// World-frame form of Echeandía & Wensing (2021):
/// `C = Σ_k J_kᵀ (I_k J'_k + B_k J_k)`, `B_k = ½ (v_k×* I_k − I_k v_k× + (I_k v_k)×̄*)`, with
/// J_k the spatial Jacobian of body k (columns S_j, j ≤ k), J'_k its columns v_j × S_j, and
/// `(f×̄*) u = u ×* f`. For a serial chain, `C_ij = S_iᵀ (Ic_l S'_j + Bc_l S_j)`, l = max(i, j),
/// with composite sums Ic_l = Σ_{k≥l} I_k and Bc_l = Σ_{k≥l} B_k.
pub fn compute_coriolis_matrix(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    if !sizes_ok(model, data, &[q, v]) {
        data.coriolis.fill(f64::NAN);
        data.tool_jacobian_dot.fill(f64::NAN);
        return;
    }
    let n = model.nv();
    fk_bodies(model, data, q);
    tool_pose(model, data);
    tool_jac(model, data);
    world_inertias(model, data);
    composite(data, n);
    rnea_forward(model, data, v, None, Vector3::zeros());
    tool_velocity(model, data);
    // B_k as 6×6 (rows/cols: angular, linear) and its composite sums.
    let mut acc = nalgebra::Matrix6::zeros();
    for k in (1..=n).rev() {
        let (w, vo) = (data.v_ang[k], data.v_lin[k]);
        let (m, h, io) = (data.in_m[k], data.in_h[k], data.in_i[k]);
        let mut i6 = nalgebra::Matrix6::zeros();
        i6.fixed_view_mut::<3, 3>(0, 0).copy_from(&io);
        i6.fixed_view_mut::<3, 3>(0, 3).copy_from(&skew(&h));
        i6.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-skew(&h)));
        i6.fixed_view_mut::<3, 3>(3, 3).copy_from(&(Matrix3::identity() * m));
        let (sw, sv) = (skew(&w), skew(&vo));
        let mut xf = nalgebra::Matrix6::zeros(); // v ×*
        xf.fixed_view_mut::<3, 3>(0, 0).copy_from(&sw);
        xf.fixed_view_mut::<3, 3>(0, 3).copy_from(&sv);
        xf.fixed_view_mut::<3, 3>(3, 3).copy_from(&sw);
        let mut xm = nalgebra::Matrix6::zeros(); // v ×
        xm.fixed_view_mut::<3, 3>(0, 0).copy_from(&sw);
        xm.fixed_view_mut::<3, 3>(3, 0).copy_from(&sv);
        xm.fixed_view_mut::<3, 3>(3, 3).copy_from(&sw);
        let fa = io * w + h.cross(&vo);
        let fl = vo * m - h.cross(&w);
        let mut xbar = nalgebra::Matrix6::zeros(); // (I v) ×̄*
        xbar.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-skew(&fa)));
        xbar.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&fl)));
        xbar.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-skew(&fl)));
        acc += (xf * i6 - i6 * xm + xbar) * 0.5;
        data.cc_b[k] = acc;
    }
    for j in 1..=n {
        let (w, vo) = (data.v_ang[j], data.v_lin[j]);
        let (sw, sv) = (data.s_ang[j], data.s_lin[j]);
        // S'_j = v_j × S_j
        let dw = w.cross(&sw);
        let dv = w.cross(&sv) + vo.cross(&sw);
        let s6 = nalgebra::Vector6::new(sw.x, sw.y, sw.z, sv.x, sv.y, sv.z);
        for i in 1..=n {
            let l = i.max(j);
            let fa = data.cc_i[l] * dw + data.cc_h[l].cross(&dv);
            let fl = dv * data.cc_m[l] - data.cc_h[l].cross(&dw);
            let b = data.cc_b[l] * s6;
            let (si_w, si_v) = (data.s_ang[i], data.s_lin[i]);
            data.coriolis[(i - 1, j - 1)] = si_w.dot(&(fa + b.fixed_rows::<3>(0))) + si_v.dot(&(fl + b.fixed_rows::<3>(3)));
        }
    }
    // Tool J'(q,v): d/dt (s_lin + s_ang × p) = S'_lin + S'_ang × p + s_ang × ṗ.
    let p = data.tool_position;
    let nb = model.tool.body;
    let pdot = data.v_lin[nb] + data.v_ang[nb].cross(&p);
    for j in 0..n {
        let i = j + 1;
        let mut col = data.tool_jacobian_dot.column_mut(j);
        if i <= nb {
            let (w, vo) = (data.v_ang[i], data.v_lin[i]);
            let (sw, sv) = (data.s_ang[i], data.s_lin[i]);
            let dw = w.cross(&sw);
            let dv = w.cross(&sv) + vo.cross(&sw);
            let l = dv + dw.cross(&p) + sw.cross(&pdot);
            col[0] = l.x;
            col[1] = l.y;
            col[2] = l.z;
            col[3] = dw.x;
            col[4] = dw.y;
            col[5] = dw.z;
        } else {
            col.fill(0.0);
        }
    }
}

/// World pose (position, `world_R_link`) of any link, from the body poses of the last
/// kinematic evaluation on `data`.
pub fn link_pose(model: &Model, data: &Data, link: LinkId) -> (Vector3<f64>, Matrix3<f64>) {
    match model.links.get(link.0) {
        Some(f) if f.body < data.pos.len() => {
            let r = data.rot[f.body];
            (data.pos[f.body] + r * f.trans, r * f.rot)
        }
        _ => (Vector3::repeat(f64::NAN), Matrix3::repeat(f64::NAN)),
    }
}
