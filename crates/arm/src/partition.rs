//! The partition q = [q1; q2] of the paper (Bartolini, Ferrara, Punta 2000, §4, after eq. 14;
//! ALGORITHM.md §3): q2 holds m joints (m = number of constraints) with J2 = ∂Φ/∂q2 (m×m)
//! invertible over the workspace, q1 the other n − m joints in model order.
//!
//! [`Partition::check_workspace_for`] refuses, naming the joint(s), a q2 whose J2 gets
//! singular (σ_min(J2) below a threshold, or det J2 changing sign — then it is zero
//! somewhere in between) on a sampled workspace box; [`Partition::choose`] picks the q2 whose
//! worst σ_min(J2) over the same samples is largest (the best-conditioned choice). For
//! m = 1, σ_min(J2) = |J2|.
use crate::constraint::{Constraint, ConstraintError, ConstraintTerms, Plane, MAX_CONSTRAINTS};
use crate::linalg::{sigma_min_small, Small};
use crate::{Data, Model};

/// The partition q = [q1; q2]: q2 = m joints, q1 the rest in model order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Partition {
    pub(crate) q2: Vec<usize>,
    pub(crate) q1: Vec<usize>,
    pub(crate) q2_names: Vec<String>,
}

/// The result of [`Partition::choose`].
#[derive(Debug, Clone)]
pub struct PartitionChoice {
    /// The best-conditioned partition.
    pub partition: Partition,
    /// Its worst σ_min(J2) over the samples (|J2| for m = 1).
    pub worst_sigma: f64,
    /// Every candidate q2 (joint names) with its worst σ_min(J2) (0 if det J2 changed sign),
    /// best first.
    pub candidates: Vec<(Vec<String>, f64)>,
}

fn names(model: &Model, idx: &[usize]) -> Vec<String> {
    idx.iter().map(|&i| model.joint_names()[i].clone()).collect()
}

impl Partition {
    /// Partition with one joint, `q2_joint`, as the constrained coordinate (m = 1).
    pub fn new(model: &Model, q2_joint: &str) -> Result<Partition, ConstraintError> {
        Partition::with_joints(model, &[q2_joint])
    }

    /// Partition with the m joints `q2_joints` (1 ≤ m ≤ [`MAX_CONSTRAINTS`], distinct, m < n)
    /// as q2, in the order given (row s of J2 ↔ constraint s, column s ↔ `q2_joints[s]`).
    pub fn with_joints(model: &Model, q2_joints: &[&str]) -> Result<Partition, ConstraintError> {
        let n = model.nv();
        let m = q2_joints.len();
        if m == 0 || m > MAX_CONSTRAINTS {
            return Err(ConstraintError::BadPartition(format!("q2 needs 1 to {MAX_CONSTRAINTS} joints, got {m}")));
        }
        let mut q2 = Vec::with_capacity(m);
        for name in q2_joints {
            let i = model.joint_index(name).ok_or_else(|| ConstraintError::UnknownJoint(name.to_string()))?;
            if q2.contains(&i) {
                return Err(ConstraintError::BadPartition(format!("joint '{name}' is given twice for q2")));
            }
            q2.push(i);
        }
        if n <= m {
            return Err(ConstraintError::BadPartition(format!("{m} constraint(s) need more than {m} joints, the model has {n}")));
        }
        Ok(Partition::from_indices(model, q2))
    }

    fn from_indices(model: &Model, q2: Vec<usize>) -> Partition {
        let q1 = (0..model.nv()).filter(|j| !q2.contains(j)).collect();
        Partition { q2_names: names(model, &q2), q2, q1 }
    }

    /// Model indices of the independent coordinates q1 (n − m).
    pub fn q1(&self) -> &[usize] {
        &self.q1
    }

    /// Model indices of the constrained coordinates q2 (m).
    pub fn q2(&self) -> &[usize] {
        &self.q2
    }

    /// Number of constrained coordinates m.
    pub fn m(&self) -> usize {
        self.q2.len()
    }

    /// Name of the (first) q2 joint.
    pub fn q2_joint(&self) -> &str {
        &self.q2_names[0]
    }

    /// Names of the q2 joints.
    pub fn q2_joints(&self) -> &[String] {
        &self.q2_names
    }

    /// Refuse (naming the joint) if |J2| = |∂Φ/∂q2| falls below `min_abs_j2`, or J2 changes
    /// sign, anywhere on the sampled workspace box (see [`Partition::check_workspace_for`]).
    pub fn check_workspace(
        &self,
        model: &Model,
        plane: &Plane,
        lower: &[f64],
        upper: &[f64],
        min_abs_j2: f64,
    ) -> Result<(), ConstraintError> {
        self.check_workspace_for(model, &Constraint::from(*plane), lower, upper, min_abs_j2)
    }

    /// Refuse (naming the joint(s)) if σ_min(J2) falls below `min_sigma`, or det J2 changes
    /// sign, anywhere on a sampled grid (corners included) plus pseudo-random samples of the
    /// workspace box `lower..upper` (joint space, model order). Allocates; call at start-up.
    pub fn check_workspace_for(
        &self,
        model: &Model,
        constraint: &Constraint,
        lower: &[f64],
        upper: &[f64],
        min_sigma: f64,
    ) -> Result<(), ConstraintError> {
        if constraint.m() != self.m() {
            return Err(ConstraintError::BadPartition(format!(
                "{} q2 joint(s) for {} constraint(s)",
                self.m(),
                constraint.m()
            )));
        }
        let mut worst = Worst::new();
        sample_workspace(model, constraint, lower, upper, |q, t| worst.add(j2_block(t, &self.q2), self.m(), q))?;
        let joint = self.q2_names.join(", ");
        if worst.sigma < min_sigma {
            return Err(ConstraintError::SingularPartition { joint, abs_j2: worst.sigma, min_abs_j2: min_sigma, q: worst.q });
        }
        if let Some(q) = worst.sign_change_at {
            // det J2 is continuous and the box connected: a sign change means a zero inside.
            return Err(ConstraintError::SingularPartition { joint, abs_j2: 0.0, min_abs_j2: min_sigma, q });
        }
        Ok(())
    }

    /// The best-conditioned q2 for `constraint` over the sampled workspace box (the samples of
    /// [`Partition::check_workspace_for`]): among all choices of m joints, the one whose
    /// smallest σ_min(J2) is largest, with det J2 of one sign. Refused if even the best stays
    /// below `min_sigma`. Allocates; call at start-up.
    pub fn choose(
        model: &Model,
        constraint: &Constraint,
        lower: &[f64],
        upper: &[f64],
        min_sigma: f64,
    ) -> Result<PartitionChoice, ConstraintError> {
        let m = constraint.m();
        let n = model.nv();
        if n <= m {
            return Err(ConstraintError::BadPartition(format!("{m} constraint(s) need more than {m} joints, the model has {n}")));
        }
        let cands = subsets(n, m);
        let mut worst: Vec<Worst> = cands.iter().map(|_| Worst::new()).collect();
        sample_workspace(model, constraint, lower, upper, |q, t| {
            for (c, w) in cands.iter().zip(worst.iter_mut()) {
                w.add(j2_block(t, c), m, q);
            }
        })?;
        let mut ranked: Vec<(usize, f64)> = worst
            .iter()
            .enumerate()
            .map(|(i, w)| (i, if w.sign_change_at.is_some() { 0.0 } else { w.sigma }))
            .collect();
        // Best first; ties keep the lower joint indices first (stable sort).
        ranked.sort_by(|a, b| b.1.total_cmp(&a.1));
        let (best, sigma) = ranked[0];
        let candidates = ranked.iter().map(|&(i, s)| (names(model, &cands[i]), s)).collect();
        // NaN never passes.
        if sigma.is_nan() || sigma < min_sigma {
            return Err(ConstraintError::NoPartition { best: names(model, &cands[best]).join(", "), abs_j2: sigma, min_abs_j2: min_sigma });
        }
        Ok(PartitionChoice { partition: Partition::from_indices(model, cands[best].clone()), worst_sigma: sigma, candidates })
    }

    /// The best-conditioned q2 at one state: the m joints maximising σ_min(J2) for the
    /// Jacobian in `terms`, with that value. Allocates.
    pub fn best_at(model: &Model, terms: &ConstraintTerms) -> Result<(Partition, f64), ConstraintError> {
        let (m, n) = (terms.m(), model.nv());
        if n <= m || terms.jacobian.ncols() != n {
            return Err(ConstraintError::BadPartition(format!("{m} constraint(s), {n} joints")));
        }
        let mut best = (Vec::new(), f64::NEG_INFINITY);
        for c in subsets(n, m) {
            let s = sigma_min_small(m, &j2_block(terms, &c));
            if s > best.1 {
                best = (c, s);
            }
        }
        Ok((Partition::from_indices(model, best.0), best.1))
    }
}

/// All increasing index sets of size m (m ≤ 2) out of n.
fn subsets(n: usize, m: usize) -> Vec<Vec<usize>> {
    if m == 1 {
        (0..n).map(|i| vec![i]).collect()
    } else {
        (0..n).flat_map(|i| ((i + 1)..n).map(move |j| vec![i, j])).collect()
    }
}

/// J2 = columns `q2` of J (m×m).
pub(crate) fn j2_block(t: &ConstraintTerms, q2: &[usize]) -> Small {
    let mut a = [[0.0; 2]; 2];
    for (r, row) in a.iter_mut().enumerate().take(t.m()) {
        for (s, &i) in q2.iter().enumerate() {
            row[s] = t.jacobian[(r, i)];
        }
    }
    a
}

/// Running minimum of σ_min(J2) and sign of det J2 over samples.
struct Worst {
    sigma: f64,
    q: Vec<f64>,
    seen_pos: bool,
    seen_neg: bool,
    sign_change_at: Option<Vec<f64>>,
}

impl Worst {
    fn new() -> Worst {
        Worst { sigma: f64::INFINITY, q: Vec::new(), seen_pos: false, seen_neg: false, sign_change_at: None }
    }

    fn add(&mut self, a: Small, m: usize, q: &[f64]) {
        let s = sigma_min_small(m, &a);
        let det = if m == 1 { a[0][0] } else { a[0][0] * a[1][1] - a[0][1] * a[1][0] };
        if s < self.sigma || s.is_nan() {
            self.sigma = if s.is_nan() { 0.0 } else { s };
            self.q = q.to_vec();
        }
        if det > 0.0 {
            self.seen_pos = true;
        } else if det < 0.0 {
            self.seen_neg = true;
        }
        if self.seen_pos && self.seen_neg && self.sign_change_at.is_none() {
            self.sign_change_at = Some(q.to_vec());
        }
    }
}

/// Evaluate J = ∂Φ/∂q on a regular grid of the box (k points per joint, k^n ≤ ~4096,
/// every corner included) and 2048 deterministic pseudo-random points (xorshift64*).
fn sample_workspace(
    model: &Model,
    constraint: &Constraint,
    lower: &[f64],
    upper: &[f64],
    mut f: impl FnMut(&[f64], &ConstraintTerms),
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
    let mut data = Data::new(model);
    let mut terms = ConstraintTerms::new(model, constraint);
    let mut q = vec![0.0; n];
    let mut eval = |q: &[f64], data: &mut Data, terms: &mut ConstraintTerms| {
        crate::compute_tool_jacobian(model, data, q);
        constraint.terms(data, terms);
        f(q, terms);
    };
    let k = ((4096f64).powf(1.0 / n.max(1) as f64).floor() as usize).clamp(2, 9);
    let total = k.checked_pow(n as u32).unwrap_or(usize::MAX).min(1 << 20);
    for idx in 0..total {
        let mut r = idx;
        for j in 0..n {
            let t = (r % k) as f64 / (k - 1) as f64;
            r /= k;
            q[j] = lower[j] + t * (upper[j] - lower[j]);
        }
        eval(&q, &mut data, &mut terms);
    }
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    for _ in 0..2048 {
        for j in 0..n {
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            let u = (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
            q[j] = lower[j] + u * (upper[j] - lower[j]);
        }
        eval(&q, &mut data, &mut terms);
    }
    Ok(())
}
