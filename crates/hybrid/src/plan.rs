//! Reference generation: a setpoint becomes q1d(t), q1d'(t), λd(t).
//!
//! Planned once when the setpoint changes (IK, with the model, for targets given on the
//! plane); evaluated every step without any model (table lookup + Hermite interpolation),
//! so the uncertain-J step stays model-free also while tracking a circle or a polyline.
use arm::{ik, Data, Model, Plane, MAX_DOF};

use crate::setpoint::{circle_phase, hermite, quintic, Setpoint, Target, MAX_POLY};

/// Knots of the joint-space path table (total over all segments).
pub const MAX_KNOTS: usize = 1024;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// Quintic ramp q1_from → q1_to, then hold.
    Ramp,
    /// Lead-in ramp to the circle start, then the circle (periodic table, 1 segment).
    Circle { omega: f64, t1: f64, theta0: f64 },
    /// Lead-in ramp to vertex 0, then segment i rest-to-rest over [seg_t0[i], +seg_dur[i]].
    Polyline { segs: usize },
}

/// Reference values at one instant.
#[derive(Debug, Clone, Copy, Default)]
pub struct Reference {
    pub q1d: [f64; MAX_DOF],
    pub q1d_dot: [f64; MAX_DOF],
    pub lambda_d: f64,
}

/// The active plan. Preallocated table; `eval` allocates nothing.
#[derive(Debug, Clone)]
pub struct Plan {
    n1: usize,
    kind: Kind,
    t0: f64,
    ramp: f64,
    q1_from: [f64; MAX_DOF],
    q1_to: [f64; MAX_DOF],
    lam_from: f64,
    lam_to: f64,
    knots_per_seg: usize,
    seg_t0: [f64; MAX_POLY],
    seg_dur: [f64; MAX_POLY],
    tab_q: Vec<[f64; MAX_DOF]>,
    tab_dq: Vec<[f64; MAX_DOF]>,
}

/// Why a setpoint could not be planned.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("setpoint has non-finite or out-of-range values")]
    Invalid,
    #[error("this setpoint needs the arm model (IK) but the controller has none")]
    NeedsModel,
    #[error("inverse kinematics: {0}")]
    Ik(#[from] ik::IkError),
}

impl Plan {
    /// A hold plan at q1 with λd = 0 (the state right after a bumpless start).
    pub fn hold(n1: usize, q1: &[f64], t: f64) -> Plan {
        let mut a = [0.0; MAX_DOF];
        a[..n1].copy_from_slice(&q1[..n1]);
        Plan {
            n1,
            kind: Kind::Ramp,
            t0: t,
            ramp: 0.0,
            q1_from: a,
            q1_to: a,
            lam_from: 0.0,
            lam_to: 0.0,
            knots_per_seg: 0,
            seg_t0: [0.0; MAX_POLY],
            seg_dur: [0.0; MAX_POLY],
            tab_q: vec![[0.0; MAX_DOF]; MAX_KNOTS],
            tab_dq: vec![[0.0; MAX_DOF]; MAX_KNOTS],
        }
    }

    /// Reset to a hold at q1 with λd = `lambda` (the measured force at start, so that
    /// the force reference is bumpless too), keeping the preallocated table.
    pub fn reset_hold(&mut self, q1: &[f64], lambda: f64, t: f64) {
        self.kind = Kind::Ramp;
        self.t0 = t;
        self.ramp = 0.0;
        self.q1_from[..self.n1].copy_from_slice(&q1[..self.n1]);
        self.q1_to = self.q1_from;
        self.lam_from = lambda;
        self.lam_to = lambda;
    }

    /// Re-plan in place from the current reference `now` (at time t) to `sp`.
    /// `q_full` is the measured configuration (IK seed), `q1_idx`/`q2_idx` the partition.
    /// On error the plan is unchanged.
    #[allow(clippy::too_many_arguments)]
    pub fn replan(
        &mut self,
        sp: &Setpoint,
        t: f64,
        now: &Reference,
        q_full: &[f64],
        q1_idx: &[usize],
        model: Option<(&Model, &mut Data)>,
        plane: &Plane,
    ) -> Result<(), PlanError> {
        if !sp.is_valid() {
            return Err(PlanError::Invalid);
        }
        let n1 = self.n1;
        let n = q_full.len();
        let mut seed = [0.0; MAX_DOF];
        seed[..n].copy_from_slice(q_full);
        let pick = |q: &[f64; MAX_DOF]| {
            let mut a = [0.0; MAX_DOF];
            for (k, &j) in q1_idx.iter().enumerate() {
                a[k] = q[j];
            }
            a
        };
        let (kind, q1_to, knots) = match sp.target {
            Target::Joint { q1d } => (Kind::Ramp, q1d, 0),
            Target::Tool { x, y, pitch } => {
                let (m, d) = model.ok_or(PlanError::NeedsModel)?;
                let mut q = seed;
                ik::solve(m, d, plane, [x, y, pitch], &mut q[..n])?;
                (Kind::Ramp, pick(&q), 0)
            }
            Target::Circle { cx, cy, radius, period_s, start_angle, pitch } => {
                let (m, d) = model.ok_or(PlanError::NeedsModel)?;
                let k = MAX_KNOTS - 1;
                let mut q = seed;
                let mut first = [0.0; MAX_DOF];
                for i in 0..=k {
                    let th = start_angle + std::f64::consts::TAU * i as f64 / k as f64;
                    let (c, s) = (th.cos(), th.sin());
                    ik::solve(m, d, plane, [cx + radius * c, cy + radius * s, pitch], &mut q[..n])?;
                    if i == 0 {
                        first = q;
                    }
                    let mut dq = [0.0; MAX_DOF];
                    // d/dσ with σ = (θ − θ0)/2π ∈ [0, 1]
                    let w = std::f64::consts::TAU * radius;
                    if !ik::tangent(m, d, plane, &q[..n], [-w * s, w * c], &mut dq[..n]) {
                        return Err(PlanError::Ik(ik::IkError::NoConvergence(f64::NAN)));
                    }
                    self.tab_q[i] = pick(&q);
                    self.tab_dq[i] = pick(&dq);
                }
                let omega = std::f64::consts::TAU / period_s;
                (Kind::Circle { omega, t1: t + sp.ramp_time, theta0: 0.0 }, pick(&first), k)
            }
            Target::Polyline { points, len, speed, pitch } => {
                let (m, d) = model.ok_or(PlanError::NeedsModel)?;
                let segs = len.saturating_sub(1);
                let mut q = seed;
                ik::solve(m, d, plane, [points[0][0], points[0][1], pitch], &mut q[..n])?;
                let first = q;
                let kps = if segs > 0 { MAX_KNOTS / segs - 1 } else { 0 };
                let mut tcur = t + sp.ramp_time;
                for s in 0..segs {
                    let (a, b) = (points[s], points[s + 1]);
                    let dxy = [b[0] - a[0], b[1] - a[1]];
                    let l = (dxy[0] * dxy[0] + dxy[1] * dxy[1]).sqrt();
                    self.seg_t0[s] = tcur;
                    self.seg_dur[s] = l / speed;
                    tcur += self.seg_dur[s];
                    for j in 0..=kps {
                        let u = j as f64 / kps as f64;
                        ik::solve(m, d, plane, [a[0] + u * dxy[0], a[1] + u * dxy[1], pitch], &mut q[..n])?;
                        let mut dq = [0.0; MAX_DOF];
                        if !ik::tangent(m, d, plane, &q[..n], dxy, &mut dq[..n]) {
                            return Err(PlanError::Ik(ik::IkError::NoConvergence(f64::NAN)));
                        }
                        self.tab_q[s * (kps + 1) + j] = pick(&q);
                        self.tab_dq[s * (kps + 1) + j] = pick(&dq);
                    }
                }
                (Kind::Polyline { segs }, pick(&first), kps)
            }
        };
        self.kind = kind;
        self.t0 = t;
        self.ramp = sp.ramp_time;
        self.q1_from = now.q1d;
        self.q1_to = q1_to;
        self.lam_from = now.lambda_d;
        self.lam_to = sp.lambda_d;
        self.knots_per_seg = knots;
        let _ = n1;
        Ok(())
    }

    /// Hermite lookup on segment `seg` at local σ ∈ [0, 1]: writes q and dq/dσ.
    fn lookup(&self, seg: usize, sigma: f64, q: &mut [f64; MAX_DOF], dq: &mut [f64; MAX_DOF]) {
        let k = self.knots_per_seg.max(1);
        let x = sigma.clamp(0.0, 1.0) * k as f64;
        let i = (x.floor() as usize).min(k - 1);
        let w = x - i as f64;
        let h = 1.0 / k as f64;
        let base = seg * (k + 1);
        let (a, b) = (&self.tab_q[base + i], &self.tab_q[base + i + 1]);
        let (da, db) = (&self.tab_dq[base + i], &self.tab_dq[base + i + 1]);
        for c in 0..self.n1 {
            let (p, dp) = hermite(w, a[c], h * da[c], b[c], h * db[c]);
            q[c] = p;
            dq[c] = dp / h;
        }
    }

    /// q1d(t), q1d'(t), λd(t). Allocation-free, model-free.
    pub fn eval(&self, t: f64, out: &mut Reference) {
        let (s, ds, _) = quintic(t, self.t0, self.ramp);
        let (ls, _, _) = (s, ds, 0.0);
        out.lambda_d = self.lam_from + (self.lam_to - self.lam_from) * ls;
        let lead_in = |out: &mut Reference| {
            for c in 0..self.n1 {
                let d = self.q1_to[c] - self.q1_from[c];
                out.q1d[c] = self.q1_from[c] + d * s;
                out.q1d_dot[c] = d * ds;
            }
        };
        match self.kind {
            Kind::Ramp => lead_in(out),
            Kind::Circle { omega, t1, theta0 } => {
                if t < t1 {
                    lead_in(out);
                } else {
                    let (th, thd) = circle_phase(t - t1, omega, self.ramp);
                    let sigma = ((th + theta0) / std::f64::consts::TAU).rem_euclid(1.0);
                    let mut q = [0.0; MAX_DOF];
                    let mut dq = [0.0; MAX_DOF];
                    self.lookup(0, sigma, &mut q, &mut dq);
                    let sd = thd / std::f64::consts::TAU;
                    for c in 0..self.n1 {
                        out.q1d[c] = q[c];
                        out.q1d_dot[c] = dq[c] * sd;
                    }
                }
            }
            Kind::Polyline { segs } => {
                let t_path = if segs > 0 { self.seg_t0[0] } else { f64::INFINITY };
                if t < t_path || segs == 0 {
                    lead_in(out);
                    return;
                }
                let mut seg = segs - 1;
                for i in 0..segs {
                    if t < self.seg_t0[i] + self.seg_dur[i] {
                        seg = i;
                        break;
                    }
                }
                let (u, du, _) = quintic(t, self.seg_t0[seg], self.seg_dur[seg]);
                let mut q = [0.0; MAX_DOF];
                let mut dq = [0.0; MAX_DOF];
                self.lookup(seg, u, &mut q, &mut dq);
                for c in 0..self.n1 {
                    out.q1d[c] = q[c];
                    out.q1d_dot[c] = dq[c] * du;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_ramp_reference_and_derivative() {
        let mut p = Plan::hold(3, &[0.1, 0.2, 0.3], 0.0);
        let mut now = Reference::default();
        p.eval(0.0, &mut now);
        assert_eq!(&now.q1d[..3], &[0.1, 0.2, 0.3]);
        let plane = Plane { normal: nalgebra::Vector3::z(), offset: 0.0 };
        let sp = Setpoint::joint(10.0, &[0.5, -0.2, 0.3], 1.0);
        p.replan(&sp, 0.0, &now, &[0.0; 4], &[0, 2, 3], None, &plane).unwrap();
        let mut r = Reference::default();
        p.eval(0.5, &mut r);
        assert!((r.q1d[0] - 0.3).abs() < 1e-12 && (r.lambda_d - 5.0).abs() < 1e-12);
        // derivative vs finite difference
        let mut a = Reference::default();
        let mut b = Reference::default();
        p.eval(0.3 - 1e-6, &mut a);
        p.eval(0.3 + 1e-6, &mut b);
        p.eval(0.3, &mut r);
        for c in 0..3 {
            let fd = (b.q1d[c] - a.q1d[c]) / 2e-6;
            assert!((fd - r.q1d_dot[c]).abs() < 1e-6);
        }
        p.eval(2.0, &mut r);
        assert_eq!(&r.q1d[..3], &[0.5, -0.2, 0.3]);
        assert_eq!(r.lambda_d, 10.0);
        // a tool target without a model is refused and leaves the plan unchanged
        let sp2 = Setpoint { lambda_d: 5.0, target: Target::Tool { x: 0.5, y: 0.0, pitch: 0.5 }, ramp_time: 0.1 };
        assert_eq!(p.replan(&sp2, 1.0, &r, &[0.0; 4], &[0, 2, 3], None, &plane), Err(PlanError::NeedsModel));
        p.eval(2.0, &mut r);
        assert_eq!(r.lambda_d, 10.0);
    }
}

#[cfg(test)]
mod path_tests {
    use super::*;
    use arm::forward_kinematics;

    /// Circle and polyline references: q1d' equals the time derivative of q1d (finite
    /// differences), and the tool, with q2 from the constraint, follows the path.
    #[test]
    fn circle_and_polyline_references_are_consistent() {
        let m = Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf"), "tool0").unwrap();
        let mut d = Data::new(&m);
        let plane = Plane::new(nalgebra::Vector3::z(), 0.05).unwrap();
        let q0 = [0.0, -0.525, 1.653, -0.128];
        let q1_idx = [0usize, 2, 3];
        let circle = Setpoint {
            lambda_d: 10.0,
            target: Target::Circle { cx: 0.5, cy: 0.0, radius: 0.03, period_s: 2.0, start_angle: 0.0, pitch: 1.0 },
            ramp_time: 0.5,
        };
        let poly = Setpoint::polyline(10.0, &[[0.53, 0.0], [0.5, 0.05], [0.47, 0.0]], 0.05, 1.0, 0.5);
        for sp in [circle, poly] {
            let mut p = Plan::hold(3, &[q0[0], q0[2], q0[3]], 0.0);
            let mut now = Reference::default();
            p.eval(0.0, &mut now);
            p.replan(&sp, 0.0, &now, &q0, &q1_idx, Some((&m, &mut d)), &plane).unwrap();
            let (mut a, mut b, mut r) = (Reference::default(), Reference::default(), Reference::default());
            let h = 1e-6;
            let mut t = 0.013;
            while t < 4.0 {
                p.eval(t - h, &mut a);
                p.eval(t + h, &mut b);
                p.eval(t, &mut r);
                for c in 0..3 {
                    let fd = (b.q1d[c] - a.q1d[c]) / (2.0 * h);
                    assert!((fd - r.q1d_dot[c]).abs() < 1e-4 * (1.0 + fd.abs()), "t {t} c {c}: fd {fd} vs {}", r.q1d_dot[c]);
                }
                t += 0.0917;
            }
            // after the lead-in, the tool (q2 from the plane) is on the path
            p.eval(1.3, &mut r);
            let mut q = [r.q1d[0], q0[1], r.q1d[1], r.q1d[2]];
            for _ in 0..50 {
                arm::compute_tool_jacobian(&m, &mut d, &q);
                let phi = d.tool_position.z - 0.05;
                q[1] -= phi / d.tool_jacobian[(2, 1)];
            }
            forward_kinematics(&m, &mut d, &q);
            let tp = d.tool_position;
            match sp.target {
                Target::Circle { cx, cy, radius, .. } => {
                    let rr = ((tp.x - cx).powi(2) + (tp.y - cy).powi(2)).sqrt();
                    assert!((rr - radius).abs() < 1e-6, "radius {rr}");
                }
                _ => {
                    // on one of the two segments
                    let on = |a: [f64; 2], b: [f64; 2]| {
                        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                        ((tp.x - a[0]) * dy - (tp.y - a[1]) * dx).abs() / (dx * dx + dy * dy).sqrt() < 1e-6
                    };
                    assert!(on([0.53, 0.0], [0.5, 0.05]) || on([0.5, 0.05], [0.47, 0.0]), "{tp:?}");
                }
            }
        }
    }
}
