//! Gravity-compensated joint position hold, the one primitive that both a drive (the
//! simulator node's command watchdog) and the controller's safety supervisor (its Hold
//! reaction) apply to a stopped arm:
//!
//! ```text
//! τ = g(q_hold) + Kp (q_hold − q) − Kd q'
//! ```
//!
//! g is the gravity torque of the given (nominal) model — the torque that holds the arm
//! still in the convention `M q'' + C q' + g = τ + Jᵀλ` (ALGORITHM.md §3, eq. 14) — and
//! Kp, Kd are diagonal. Without fresh joint data the PD terms would be a constant push
//! computed from an old sample, so [`hold_torque`] sends only g(q_hold) then.
//!
//! Derived gains ([`HoldGains::derive`]): per joint, with M_ii the diagonal of the mass
//! matrix at the middle of the joint ranges (0 for unlimited joints) and ω the
//! bandwidth, `Kp = min(ω²·M_ii, 2·effort)` and `Kd = 2·sqrt(Kp·M_ii)` (critical damping
//! of the decoupled joint). Keep ω·T ≪ 1 for the discrete damping (≤ 0.2/T).
use crate::{compute_gravity, crba, Data, Model, MAX_DOF};

/// Effort assumed for a joint whose URDF gives none (N·m or N).
pub const DEFAULT_EFFORT: f64 = 1000.0;

/// Diagonal hold gains per joint (first `n` entries used).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldGains {
    /// Joints.
    pub n: usize,
    /// Stiffness (N·m/rad or N/m).
    pub kp: [f64; MAX_DOF],
    /// Damping (N·m·s/rad or N·s/m).
    pub kd: [f64; MAX_DOF],
}

/// The URDF effort limit of joint `i`, or [`DEFAULT_EFFORT`] where absent or not positive.
pub fn effort_limit(model: &Model, i: usize) -> f64 {
    match model.joint_limits().get(i) {
        Some(l) if l.effort.is_finite() && l.effort > 0.0 => l.effort,
        _ => DEFAULT_EFFORT,
    }
}

impl HoldGains {
    /// Gains for `model` at bandwidth `omega` (rad/s); a non-empty `kp` / `kd` gives the
    /// value of each joint explicitly (then it must have one entry per joint; missing
    /// entries fall back to the derived value). Allocates (CRBA workspace): call once.
    pub fn derive(model: &Model, omega: f64, kp: &[f64], kd: &[f64]) -> HoldGains {
        let n = model.nv().min(MAX_DOF);
        let mut q_mid = vec![0.0; model.nv()];
        for (i, l) in model.joint_limits().iter().enumerate() {
            if l.lower.is_finite() && l.upper.is_finite() {
                q_mid[i] = 0.5 * (l.lower + l.upper);
            }
        }
        let mut scratch = Data::new(model);
        let mm = crba(model, &mut scratch, &q_mid);
        let mut g = HoldGains { n, kp: [0.0; MAX_DOF], kd: [0.0; MAX_DOF] };
        for i in 0..n {
            let mii = if i < mm.nrows() && mm[(i, i)].is_finite() && mm[(i, i)] > 0.0 { mm[(i, i)] } else { 1.0 };
            g.kp[i] = kp.get(i).copied().unwrap_or((omega * omega * mii).min(2.0 * effort_limit(model, i)));
            g.kd[i] = kd.get(i).copied().unwrap_or(2.0 * (g.kp[i] * mii).sqrt());
        }
        g
    }

    /// Kp of the n joints.
    pub fn kp(&self) -> &[f64] {
        &self.kp[..self.n]
    }
    /// Kd of the n joints.
    pub fn kd(&self) -> &[f64] {
        &self.kd[..self.n]
    }
}

/// τ = g(q_hold) + Kp (q_hold − q) − Kd q' into `out` (n entries), with g of `model` at
/// `q_hold`; only g(q_hold) when `feedback` is false (no fresh joint data). Overwrites
/// the body poses in `data`. Allocation-free; slices shorter than n give NaN-free zeros.
#[allow(clippy::too_many_arguments)]
pub fn hold_torque(model: &Model, data: &mut Data, gains: &HoldGains, q_hold: &[f64], q: &[f64], v: &[f64], feedback: bool, out: &mut [f64]) {
    let n = gains.n.min(out.len()).min(q_hold.len());
    if q_hold.len() != model.nv() {
        out.iter_mut().for_each(|x| *x = 0.0);
        return;
    }
    let g = compute_gravity(model, data, q_hold);
    let fb = feedback && q.len() >= n && v.len() >= n;
    for i in 0..n {
        let gi = g.get(i).copied().unwrap_or(0.0);
        out[i] = if fb { gi + gains.kp[i] * (q_hold[i] - q[i]) - gains.kd[i] * v[i] } else { gi };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> Model {
        Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf"), "tool0").unwrap()
    }

    /// The derived gains against the formula with an independent mass matrix (the
    /// composite-rigid-body result compared with RNEA columns, M e_i = rnea(q, 0, e_i) − g).
    #[test]
    fn derived_gains_follow_the_formula() {
        let m = model();
        let g = HoldGains::derive(&m, 30.0, &[], &[]);
        let mut d = Data::new(&m);
        let q_mid: Vec<f64> = m.joint_limits().iter().map(|l| if l.lower.is_finite() && l.upper.is_finite() { 0.5 * (l.lower + l.upper) } else { 0.0 }).collect();
        let grav: Vec<f64> = compute_gravity(&m, &mut d, &q_mid).iter().copied().collect();
        for i in 0..4 {
            let mut a = [0.0; 4];
            a[i] = 1.0;
            let mii = crate::rnea(&m, &mut d, &q_mid, &[0.0; 4], &a)[i] - grav[i];
            let kp = (900.0 * mii).min(2.0 * effort_limit(&m, i));
            assert!((g.kp[i] - kp).abs() < 1e-9 * kp.max(1.0), "kp[{i}] {} vs {kp}", g.kp[i]);
            assert!((g.kd[i] - 2.0 * (kp * mii).sqrt()).abs() < 1e-9, "kd[{i}]");
        }
        let over = HoldGains::derive(&m, 30.0, &[1.0, 2.0, 3.0, 4.0], &[0.5]);
        assert_eq!(over.kp(), &[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(over.kd[0], 0.5);
    }

    #[test]
    fn torque_is_gravity_plus_pd() {
        let m = model();
        let g = HoldGains::derive(&m, 30.0, &[], &[]);
        let mut d = Data::new(&m);
        let (qh, q, v) = ([0.1, -0.5, 1.6, -0.1], [0.12, -0.5, 1.58, -0.1], [0.0, 0.1, 0.0, -0.2]);
        let mut out = [0.0; 4];
        hold_torque(&m, &mut d, &g, &qh, &q, &v, true, &mut out);
        let grav: Vec<f64> = compute_gravity(&m, &mut Data::new(&m), &qh).iter().copied().collect();
        for i in 0..4 {
            let want = grav[i] + g.kp[i] * (qh[i] - q[i]) - g.kd[i] * v[i];
            assert!((out[i] - want).abs() < 1e-12);
        }
        hold_torque(&m, &mut d, &g, &qh, &q, &v, false, &mut out);
        for i in 0..4 {
            assert!((out[i] - grav[i]).abs() < 1e-12);
        }
    }
}
