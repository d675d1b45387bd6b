//! Known-J decoupling (paper §4, eq. 16): τ = H⁺ τ1 + Jᵀ τ2 with the constraint row
//! J = nᵀ J_lin (m = 1), H = [I; −J1/J2] (q2 row), H⁺ = H (HᵀH)⁻¹.
//!
//! HᵀH = I + h hᵀ with h = −J1/J2, so by Sherman–Morrison (HᵀH)⁻¹ = I − h hᵀ/(1 + hᵀh):
//! column k of H⁺ has e_k − h h_k/(1 + hᵀh) on the q1 rows and h_k/(1 + hᵀh) on the q2 row.
//! The inverse map x = A⁻¹ τ = [Hᵀτ; J τ/(J Jᵀ)] uses Hᵀ H⁺ = I, Hᵀ Jᵀ = 0, J H⁺ = 0.
use arm::MAX_DOF;
use nalgebra::{DMatrix, Vector3};

/// A = [H⁺ | Jᵀ] at one configuration (columns; column k < n1 = H⁺ column, column n1 = Jᵀ).
#[derive(Debug, Clone)]
pub struct Decoupling {
    n: usize,
    n1: usize,
    q2: usize,
    q1_idx: [usize; MAX_DOF],
    pub(crate) a_cols: [[f64; MAX_DOF]; MAX_DOF],
    jrow: [f64; MAX_DOF],
}

impl Decoupling {
    /// For n joints with q2 at index `q2` and the q1 joints at `q1_idx` (n − 1 entries).
    pub fn new(n: usize, q2: usize, q1_idx: &[usize]) -> Decoupling {
        let mut idx = [0; MAX_DOF];
        idx[..q1_idx.len()].copy_from_slice(q1_idx);
        Decoupling { n, n1: n - 1, q2, q1_idx: idx, a_cols: [[0.0; MAX_DOF]; MAX_DOF], jrow: [0.0; MAX_DOF] }
    }

    /// A from the 6×n tool Jacobian (world axes) and the plane normal; returns J2.
    pub fn update(&mut self, tool_jacobian: &DMatrix<f64>, normal: &Vector3<f64>) -> f64 {
        let (n, n1, q2) = (self.n, self.n1, self.q2);
        for c in 0..n {
            let j = tool_jacobian;
            self.jrow[c] = normal.x * j[(0, c)] + normal.y * j[(1, c)] + normal.z * j[(2, c)];
        }
        let j2 = self.jrow[q2];
        let mut h = [0.0; MAX_DOF];
        let mut hh = 0.0;
        for k in 0..n1 {
            h[k] = -self.jrow[self.q1_idx[k]] / j2;
            hh += h[k] * h[k];
        }
        for k in 0..n1 {
            let col = &mut self.a_cols[k];
            for r in 0..n1 {
                let e = if r == k { 1.0 } else { 0.0 };
                col[self.q1_idx[r]] = e - h[r] * h[k] / (1.0 + hh);
            }
            col[q2] = h[k] / (1.0 + hh);
        }
        self.a_cols[n1][..n].copy_from_slice(&self.jrow[..n]);
        j2
    }

    /// τ = A x for x = [x1; x2].
    pub fn map(&self, x1: &[f64; MAX_DOF], x2: f64, tau: &mut [f64; MAX_DOF]) {
        for (r, t) in tau.iter_mut().enumerate().take(self.n) {
            let mut s = self.a_cols[self.n1][r] * x2;
            for k in 0..self.n1 {
                s += self.a_cols[k][r] * x1[k];
            }
            *t = s;
        }
    }

    /// x = A⁻¹ τ = [Hᵀτ; J τ/(J Jᵀ)].
    pub fn unmap(&self, tau: &[f64; MAX_DOF], x1: &mut [f64; MAX_DOF], x2: &mut f64) {
        let (n, n1, q2) = (self.n, self.n1, self.q2);
        let j2 = self.jrow[q2];
        for k in 0..n1 {
            let hk = -self.jrow[self.q1_idx[k]] / j2;
            x1[k] = tau[self.q1_idx[k]] + hk * tau[q2];
        }
        let jj: f64 = self.jrow[..n].iter().map(|x| x * x).sum();
        let jt: f64 = (0..n).map(|r| self.jrow[r] * tau[r]).sum();
        *x2 = jt / jj;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arm::{compute_all_terms, compute_reduced, Data, Model, Partition, Plane, PlaneTerms, Reduced};

    /// A = [H⁺ | Jᵀ] (eq. 16) against arm's reduced quantities (an independent
    /// implementation: Cholesky-based H, H⁺ from the partition), and A⁻¹ A = I.
    #[test]
    fn decoupling_matches_arm_reduced_quantities() {
        let m = Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf"), "tool0").unwrap();
        let plane = Plane::new(Vector3::z(), 0.05).unwrap();
        let q = [0.1, -0.525, 1.653, -0.128];
        let mut d = Data::new(&m);
        compute_all_terms(&m, &mut d, &q, &[0.0; 4]);
        let mut dec = Decoupling::new(4, 1, &[0, 2, 3]);
        let j2 = dec.update(&d.tool_jacobian, &plane.normal);
        let mut pt = PlaneTerms::new(&m);
        plane.terms(&d, &mut pt);
        let part = Partition::new(&m, "shoulder").unwrap();
        let mut red = Reduced::new(&m, 1);
        compute_reduced(&m, &d, &pt, &part, &[0.0; 4], &mut red);
        assert!((j2 - red.j2).abs() < 1e-12);
        for k in 0..3 {
            for r in 0..4 {
                assert!((dec.a_cols[k][r] - red.h_pinv[(r, k)]).abs() < 1e-12, "H+ [{r},{k}]");
            }
        }
        for r in 0..4 {
            assert!((dec.a_cols[3][r] - pt.jacobian[r]).abs() < 1e-12);
        }
        let x1 = [0.3, -1.2, 0.7, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut tau = [0.0; MAX_DOF];
        dec.map(&x1, 2.5, &mut tau);
        let (mut y1, mut y2) = ([0.0; MAX_DOF], 0.0);
        dec.unmap(&tau, &mut y1, &mut y2);
        for k in 0..3 {
            assert!((x1[k] - y1[k]).abs() < 1e-12);
        }
        assert!((y2 - 2.5).abs() < 1e-12);
    }
}
