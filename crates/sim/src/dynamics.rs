//! The right-hand side of the constrained equations of motion (paper eq. 14) in
//! index-1 form, on preallocated storage.
//!
//! ```text
//! M(q) q'' + C(q,q') q' + g(q) = τ + τ_f(q') + Jᵀ(q) λ,     Φ(q) = n·p_tool(q) − d
//! ```
//!
//! Sign conventions (`ALGORITHM.md` §3): the unit normal n points from the surface toward
//! the arm, J = ∂Φ/∂q = nᵀ J_lin, so Jᵀλ is the joint torque of the force λ·n acting on
//! the tool and λ > 0 while the tool presses onto the surface. `τ_f` is the plant's joint
//! friction (it opposes q').
//!
//! Rigid contact imposes the constraint at acceleration level with Baumgarte terms,
//! `Φ'' = J q'' + J' q' = −2αΦ' − β²Φ`, which gives the saddle-point system
//!
//! ```text
//! [ M  Jᵀ ] [ q'' ]   [ τ + τ_f − (C q' + g)   ]
//! [ J  0  ] [ −λ  ] = [ −J' q' − 2αΦ' − β²Φ    ]
//! ```
//!
//! For one constraint (m = 1) it is solved through the scalar Schur complement
//! `S = J M⁻¹ Jᵀ > 0`: with `a₀ = M⁻¹ (τ + τ_f − C q' − g)` (the unconstrained
//! acceleration), `λ = (r − J a₀) / S` and `q'' = a₀ + M⁻¹Jᵀ λ`, where
//! `r = −J'q' − 2αΦ' − β²Φ`. `M = L Lᵀ` is factored once per evaluation in place.

use arm::{Data, Model, Plane, PlaneTerms};

use crate::linalg::{cholesky_in_place, cholesky_solve, dot};
use crate::SimError;

/// Which right-hand side applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Rigid contact: Φ = 0 enforced (bilateral, or unilateral while in contact).
    Constrained,
    /// No contact force (unilateral in flight).
    Free,
    /// Penalty force from penetration.
    Compliant,
}

/// Model, workspace and the terms of the last evaluation.
pub struct Dynamics {
    pub model: Model,
    pub data: Data,
    pub plane: Plane,
    pub pt: PlaneTerms,
    pub n: usize,
    /// Cholesky factor of M (row-major, lower triangle).
    pub chol: Vec<f64>,
    /// 1 / L_ii.
    pub inv_diag: Vec<f64>,
    /// J (n).
    pub jrow: Vec<f64>,
    /// M⁻¹ Jᵀ (n).
    pub minv_jt: Vec<f64>,
    /// S = J M⁻¹ Jᵀ.
    pub s: f64,
    pub phi: f64,
    /// Φ' = J q'.
    pub phid: f64,
    /// J' q'.
    pub drift: f64,
    /// τ_f(q') of the last evaluation (n).
    pub fric: Vec<f64>,
    pub viscous: Vec<f64>,
    pub coulomb: Vec<f64>,
    pub coulomb_eps: f64,
    pub alpha: f64,
    pub beta: f64,
    pub stiffness: f64,
    pub damping: f64,
}

impl Dynamics {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: Model,
        plane: Plane,
        viscous: Vec<f64>,
        coulomb: Vec<f64>,
        coulomb_eps: f64,
        alpha: f64,
        beta: f64,
        stiffness: f64,
        damping: f64,
    ) -> Dynamics {
        let n = model.nv();
        let data = Data::new(&model);
        let pt = PlaneTerms::new(&model);
        Dynamics {
            model,
            data,
            plane,
            pt,
            n,
            chol: vec![0.0; n * n],
            inv_diag: vec![0.0; n],
            jrow: vec![0.0; n],
            minv_jt: vec![0.0; n],
            s: 0.0,
            phi: 0.0,
            phid: 0.0,
            drift: 0.0,
            fric: vec![0.0; n],
            viscous,
            coulomb,
            coulomb_eps,
            alpha,
            beta,
            stiffness,
            damping,
        }
    }

    /// Evaluate every state-dependent term at x = [q; q'] (torque-independent): M and its
    /// factor, bias C q' + g, J, J'q', Φ, Φ', M⁻¹Jᵀ, S, friction.
    pub fn eval(&mut self, x: &[f64]) -> Result<(), SimError> {
        let n = self.n;
        let (q, v) = x.split_at(n);
        if !x.iter().all(|z| z.is_finite()) {
            return Err(SimError::Numerical("state became non-finite"));
        }
        arm::compute_all_terms(&self.model, &mut self.data, q, v);
        self.plane.terms(&self.data, &mut self.pt);
        // M is symmetric: its column-major storage is also its row-major storage
        self.chol.copy_from_slice(self.data.mass_matrix.as_slice());
        if !cholesky_in_place(&mut self.chol, &mut self.inv_diag, n) {
            return Err(SimError::Numerical("mass matrix not positive definite"));
        }
        for i in 0..n {
            self.jrow[i] = self.pt.jacobian[i];
        }
        self.phi = self.pt.phi;
        self.drift = self.pt.drift;
        self.phid = dot(&self.jrow, v);
        self.minv_jt.copy_from_slice(&self.jrow);
        cholesky_solve(&self.chol, &self.inv_diag, n, &mut self.minv_jt);
        self.s = dot(&self.jrow, &self.minv_jt);
        for i in 0..n {
            let vi = v[i];
            let mut f = -self.viscous[i] * vi;
            if self.coulomb[i] != 0.0 {
                f -= self.coulomb[i] * (vi / self.coulomb_eps).tanh();
            }
            self.fric[i] = f;
        }
        if !(self.phi.is_finite() && self.drift.is_finite() && self.s.is_finite())
            || !self.data.bias.iter().all(|b| b.is_finite())
        {
            return Err(SimError::Numerical("model terms non-finite"));
        }
        Ok(())
    }

    /// Joint accelerations q'' into `acc` for torque `tau` in `mode`, from the terms of the
    /// last [`Dynamics::eval`]; returns λ (N; 0 in free flight).
    pub fn solve(&mut self, tau: &[f64], mode: Mode, acc: &mut [f64]) -> Result<f64, SimError> {
        let n = self.n;
        for i in 0..n {
            acc[i] = tau[i] + self.fric[i] - self.data.bias[i];
        }
        cholesky_solve(&self.chol, &self.inv_diag, n, &mut acc[..n]);
        let lambda = match mode {
            Mode::Free => 0.0,
            Mode::Compliant => {
                if self.phi < 0.0 {
                    (-self.stiffness * self.phi - self.damping * self.phid).max(0.0)
                } else {
                    0.0
                }
            }
            Mode::Constrained => {
                if !(self.s > 0.0) {
                    return Err(SimError::Numerical("constraint singular (J M⁻¹ Jᵀ = 0)"));
                }
                let r = -self.drift - 2.0 * self.alpha * self.phid - self.beta * self.beta * self.phi;
                (r - dot(&self.jrow, &acc[..n])) / self.s
            }
        };
        if lambda != 0.0 {
            for i in 0..n {
                acc[i] += self.minv_jt[i] * lambda;
            }
        }
        Ok(lambda)
    }

    /// x' = [q'; q''] at x (evaluates the terms, then solves).
    pub fn deriv(&mut self, x: &[f64], tau: &[f64], mode: Mode, dx: &mut [f64]) -> Result<f64, SimError> {
        self.eval(x)?;
        let n = self.n;
        dx[..n].copy_from_slice(&x[n..2 * n]);
        self.solve(tau, mode, &mut dx[n..2 * n])
    }

    /// Kinetic energy ½ q'ᵀ M q' from the last evaluation (`v` = its q').
    pub fn kinetic(&self, v: &[f64]) -> f64 {
        let n = self.n;
        let mut e = 0.0;
        for i in 0..n {
            for j in 0..n {
                e += v[i] * self.data.mass_matrix[(i, j)] * v[j];
            }
        }
        0.5 * e
    }
}
