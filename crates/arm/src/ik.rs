//! Inverse kinematics for a tool target on the plane: the controller's setpoints on the
//! plane (only when a setpoint changes, never in the uncertain-J control step) and the
//! simulator's start pose. Self-contained: FK and the tool Jacobian of this crate only.
//!
//! Task (4 equations): tool point (x, y) in world axes, the plane Φ(q) = n·p − d = 0, and
//! the tool pitch ϑ = asin(−n·a), a = world_R_tool·e_x (the tool x axis; ϑ > 0 when it
//! points into the plane; for arm4 at q = 0, ϑ = 0 and a positive pitch joint increases ϑ).
//! d(n·a)/dt = n·(ω × a) = (a × n)·ω, so ∂ϑ/∂q = −(a × n)ᵀ J_ω / cos ϑ.
//! Gauss–Newton with the minimum-norm step dq = Jᵀ(J Jᵀ + μI)⁻¹(−r) (n ≥ 4), warm-started
//! from a nearby configuration so that the solution stays on the same branch.
use nalgebra::{Matrix4, Vector3, Vector4};

use crate::{compute_tool_jacobian, Data, Model, Plane, MAX_DOF};

/// IK failure.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum IkError {
    #[error("inverse kinematics needs n >= 4 joints (task: x, y, plane, pitch), model has {0}")]
    /// Joints of the model.
    TooFewJoints(usize),
    #[error("inverse kinematics did not converge (residual {0:.3e}); target unreachable?")]
    /// The last residual norm.
    NoConvergence(f64),
}

/// Task residual r(q) = [p_x − x, p_y − y, n·p − d, ϑ − ϑd] and its 4×n Jacobian
/// (columns beyond n unused).
pub fn task(model: &Model, data: &mut Data, plane: &Plane, q: &[f64], target: [f64; 3]) -> (Vector4<f64>, [[f64; MAX_DOF]; 4]) {
    compute_tool_jacobian(model, data, q);
    let p = data.tool_position;
    let a: Vector3<f64> = data.tool_rotation.column(0).into_owned();
    let nrm = plane.normal;
    let sin_p = (-nrm.dot(&a)).clamp(-1.0, 1.0);
    let pitch = sin_p.asin();
    let cos_p = pitch.cos().max(1e-9);
    let axn = a.cross(&nrm);
    let r = Vector4::new(p.x - target[0], p.y - target[1], nrm.dot(&p) - plane.offset, pitch - target[2]);
    let mut jac = [[0.0; MAX_DOF]; 4];
    let j = &data.tool_jacobian;
    for c in 0..q.len().min(MAX_DOF) {
        let jl = Vector3::new(j[(0, c)], j[(1, c)], j[(2, c)]);
        let jw = Vector3::new(j[(3, c)], j[(4, c)], j[(5, c)]);
        jac[0][c] = jl.x;
        jac[1][c] = jl.y;
        jac[2][c] = nrm.dot(&jl);
        jac[3][c] = -axn.dot(&jw) / cos_p;
    }
    (r, jac)
}

/// Minimum-norm solve dq = Jᵀ (J Jᵀ + μI)⁻¹ rhs.
fn min_norm_step(jac: &[[f64; MAX_DOF]; 4], n: usize, rhs: Vector4<f64>, mu: f64, dq: &mut [f64]) -> bool {
    let mut a = Matrix4::<f64>::zeros();
    for i in 0..4 {
        for k in 0..4 {
            let mut s = 0.0;
            for c in 0..n {
                s += jac[i][c] * jac[k][c];
            }
            a[(i, k)] = s + if i == k { mu } else { 0.0 };
        }
    }
    let Some(y) = a.lu().solve(&rhs) else { return false };
    for (c, d) in dq.iter_mut().enumerate().take(n) {
        *d = (0..4).map(|i| jac[i][c] * y[i]).sum();
    }
    true
}

/// Solve the task for (x, y, pitch), starting from (and overwriting) `q`.
/// Allocation-free. Converges to |r| < 1e-11.
pub fn solve(model: &Model, data: &mut Data, plane: &Plane, target: [f64; 3], q: &mut [f64]) -> Result<(), IkError> {
    let n = q.len();
    if n < 4 || n > MAX_DOF {
        return Err(IkError::TooFewJoints(n));
    }
    let mut dq = [0.0; MAX_DOF];
    let mut last = f64::INFINITY;
    for _ in 0..100 {
        let (r, jac) = task(model, data, plane, q, target);
        let nr = r.norm();
        if !nr.is_finite() {
            return Err(IkError::NoConvergence(nr));
        }
        last = nr;
        if nr < 1e-11 {
            return Ok(());
        }
        if !min_norm_step(&jac, n, -r, 1e-10, &mut dq[..n]) {
            return Err(IkError::NoConvergence(nr));
        }
        // limit the step to 0.3 rad for robustness far from the solution
        let big = dq[..n].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let scale = if big > 0.3 { 0.3 / big } else { 1.0 };
        for (qi, d) in q.iter_mut().zip(&dq[..n]) {
            *qi += scale * d;
        }
    }
    Err(IkError::NoConvergence(last))
}

/// dq/ds for a tool-point velocity (dx/ds, dy/ds) at constant pitch on the plane
/// (minimum-norm solution of J_task dq = [dx, dy, 0, 0]).
pub fn tangent(model: &Model, data: &mut Data, plane: &Plane, q: &[f64], dxy: [f64; 2], dq: &mut [f64]) -> bool {
    let n = q.len();
    let (_, jac) = task(model, data, plane, q, [0.0; 3]);
    min_norm_step(&jac, n, Vector4::new(dxy[0], dxy[1], 0.0, 0.0), 0.0, &mut dq[..n])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forward_kinematics;

    fn model() -> Model {
        Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf"), "tool0").unwrap()
    }

    /// IK against forward kinematics (oracle: arm's FK, and the pitch recomputed from the
    /// tool rotation), and the tangent against finite differences of IK solutions.
    #[test]
    fn ik_solution_reproduces_the_target_and_tangent_matches_fd() {
        let m = model();
        let mut d = Data::new(&m);
        let plane = Plane::new(Vector3::z(), 0.05).unwrap();
        for (x, y, p) in [(0.55, 0.0, 1.0), (0.53, 0.03, 1.0), (0.45, -0.1, 0.8), (0.6, 0.15, 1.2)] {
            let mut q = [0.0, -0.5, 1.6, -0.1];
            solve(&m, &mut d, &plane, [x, y, p], &mut q).unwrap();
            forward_kinematics(&m, &mut d, &q);
            let t = d.tool_position;
            let a = d.tool_rotation.column(0).into_owned();
            assert!((t.x - x).abs() < 1e-10 && (t.y - y).abs() < 1e-10 && (t.z - 0.05).abs() < 1e-10);
            assert!(((-a.z).asin() - p).abs() < 1e-10);
            // tangent for a unit move along +y
            let mut dq = [0.0; 4];
            assert!(tangent(&m, &mut d, &plane, &q, [0.0, 1.0], &mut dq));
            let h = 1e-6;
            let (mut qa, mut qb) = (q, q);
            solve(&m, &mut d, &plane, [x, y - h, p], &mut qa).unwrap();
            solve(&m, &mut d, &plane, [x, y + h, p], &mut qb).unwrap();
            for i in 0..4 {
                let fd = (qb[i] - qa[i]) / (2.0 * h);
                assert!((fd - dq[i]).abs() < 1e-5 * (1.0 + fd.abs()), "joint {i}: fd {fd} vs {}", dq[i]);
            }
        }
        // unreachable target
        let mut q = [0.0, -0.5, 1.6, -0.1];
        assert!(solve(&m, &mut d, &plane, [2.0, 0.0, 1.0], &mut q).is_err());
    }
}
