//! Configuration-time checks of the sufficient gain conditions, with structured reports.
//!
//! * Algorithm 1, eq. (4) of the paper (§2): for `z1'' = h + d·w`, `|h| < H`,
//!   `0 < d1 < d < d2`:  α > 1,  3αd1 − d2 > 0 (the extracted text's "α ≠ d2/3d1", read
//!   as positivity),  WM > H/d1,  WM > 4H/(3αd1 − d2). → [`check_algorithm1`].
//! * Proposition 1, eq. (10) (§3): one VM for all channels,
//!   `g1i = B11ii − Σ_j≠i |B11ij|`, `g2i = B11ii + Σ_j≠i |B11ij|`, `F*M = max F*i`,
//!   `g*1 = min g1i`, `g*2 = max g2i`:  3g*1 > g*2,  VM ≥ max(F*M/g*1, 4F*M/(3g*1 − g*2)).
//!   → [`check_proposition1`].
//! * Per-component gains (WM_i, α_i, β_i), which the paper does not cover
//!   (ALGORITHM.md §5): channel i is certified by eq. (4) with the coupling through the
//!   other channels counted as disturbance, `H_i = F̄_i + Σ_j≠i |B11ij|·α_j·WM_j`,
//!   `d1_i = min B11ii`, `d2_i = max B11ii`. → [`check_per_channel`].
//! * The observer (eq. 11–12): the same with `B11 → P + B11` and `F̄ → F̄ + Γ` (the
//!   observer input w enters e'' as a disturbance). → [`check_observer`]; P helpers
//!   [`observer_p_paper`] (eq. 11's rule) and [`observer_p_dominant`] (the rule that worked
//!   under sampling, ALGORITHM.md §5).
//! * Baselines: first-order reaching condition K > H/d1, and Levant's super-twisting
//!   condition. → [`check_first_order`], [`check_super_twisting`].
//!
//! Every condition is reported with its value, the required value, the margin and whether
//! it holds; `Certificate` conditions decide [`GainReport::certified`], `Advisory` ones
//! (rules of thumb, the paper's P rule) are reported but do not.
//! Non-finite or inconsistent bounds never certify (every comparison with NaN fails).
//!
//! Beyond the paper (derived here, reported as notes): the worst-case contraction factor
//! of the extrema and a reaching-time bound ([`contraction_factor`], [`reaching_time_bound`]).
//! With phase-1 accelerations toward the origin in `[a1m, a1M] = [d1·WM − H, d2·WM + H]`
//! and phase-2 decelerations in `[a2m, a2M] = [α·d1·WM − H, α·d2·WM + H]`, the next
//! extremum is `z1M' = (β − r(1−β))·z1M` with `r ∈ [a1m/a2M, a1M/a2m]`; so
//! `q = max(|β − (1−β)·a1m/a2M|, |β − (1−β)·a1M/a2m|)`. For β = 1/2, `q < 1` is exactly
//! `WM·(3αd1 − d2) > 4H`, i.e. eq. (4); a larger β only relaxes it.

use crate::observer::ObserverParams;
use crate::suboptimal::SuboptimalParams;
use crate::{SmcError, SuperTwistingParams, MAX_CHANNELS};
use std::fmt;

/// Declared bounds of one Algorithm 1 channel (paper §2): `|h| < H`, `0 < d1 < d < d2`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Alg1Bounds {
    /// H: bound on the drift |h|.
    pub h: f64,
    /// d1: lower bound of the control gain d.
    pub d1: f64,
    /// d2: upper bound of the control gain d.
    pub d2: f64,
}

/// Whether a condition decides certification.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConditionKind {
    /// Part of the sufficient conditions: all must hold for [`GainReport::certified`].
    Certificate,
    /// A rule of thumb or a rule from the paper that is reported but not required.
    Advisory,
}

/// One checked inequality `value > required` (or `≥` when not strict).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Condition {
    /// The channel it concerns (`None` = global).
    pub channel: Option<usize>,
    /// Certificate or advisory.
    pub kind: ConditionKind,
    /// The inequality in words/symbols, e.g. `"WM > 4H/(3αd1 − d2)"`.
    pub text: &'static str,
    /// Where it comes from, e.g. `"eq. (4)"`.
    pub source: &'static str,
    /// Left-hand side (the gain or quantity being checked).
    pub value: f64,
    /// Right-hand side (the required value; +∞ when unattainable).
    pub required: f64,
    /// `>` (true) or `≥` (false).
    pub strict: bool,
    /// Whether it holds.
    pub holds: bool,
}

impl Condition {
    fn new(
        channel: Option<usize>,
        kind: ConditionKind,
        text: &'static str,
        source: &'static str,
        value: f64,
        required: f64,
        strict: bool,
    ) -> Self {
        let holds = if strict {
            value > required
        } else {
            value >= required
        };
        Condition {
            channel,
            kind,
            text,
            source,
            value,
            required,
            strict,
            holds,
        }
    }

    /// `value − required` (positive when it holds with room to spare).
    pub fn margin(&self) -> f64 {
        self.value - self.required
    }

    /// `(value − required)/|required|`, or `None` when required is 0 or not finite.
    pub fn relative_margin(&self) -> Option<f64> {
        if self.required.is_finite() && self.required != 0.0 {
            Some(self.margin() / self.required.abs())
        } else {
            None
        }
    }
}

/// The result of a gain check: each condition with its margin, plus notes.
#[derive(Debug, Clone, PartialEq)]
pub struct GainReport {
    /// What was checked.
    pub title: String,
    /// The conditions, in order.
    pub conditions: Vec<Condition>,
    /// Derived quantities and explanations (contraction factor, reaching time, …).
    pub notes: Vec<String>,
}

impl GainReport {
    fn new(title: impl Into<String>) -> Self {
        GainReport {
            title: title.into(),
            conditions: Vec::new(),
            notes: Vec::new(),
        }
    }

    fn push(&mut self, c: Condition) {
        self.conditions.push(c);
    }

    /// True when there is at least one certificate condition and all of them hold: the
    /// gains are **certified** for the declared bounds. False: merely tuned.
    pub fn certified(&self) -> bool {
        let mut any = false;
        for c in &self.conditions {
            if c.kind == ConditionKind::Certificate {
                any = true;
                if !c.holds {
                    return false;
                }
            }
        }
        any
    }

    /// True when all certificate conditions of channel `i` and all global ones hold.
    pub fn channel_certified(&self, i: usize) -> bool {
        let mut any = false;
        for c in &self.conditions {
            if c.kind == ConditionKind::Certificate && (c.channel.is_none() || c.channel == Some(i))
            {
                any = true;
                if !c.holds {
                    return false;
                }
            }
        }
        any
    }

    /// Bit i set when [`channel_certified`](Self::channel_certified)`(i)`, for i < n ≤ 32.
    pub fn certified_mask(&self, n: usize) -> u32 {
        (0..n.min(32)).fold(0, |m, i| {
            if self.channel_certified(i) {
                m | (1 << i)
            } else {
                m
            }
        })
    }

    /// The certificate conditions that do not hold.
    pub fn violations(&self) -> impl Iterator<Item = &Condition> {
        self.conditions
            .iter()
            .filter(|c| c.kind == ConditionKind::Certificate && !c.holds)
    }

    /// Appends another report's conditions and notes (e.g. position and force loops).
    pub fn merge(&mut self, other: GainReport) {
        self.conditions.extend(other.conditions);
        self.notes.extend(other.notes);
    }
}

fn fmt_num(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "+inf" } else { "-inf" }.into()
    } else if x != 0.0 && (x.abs() >= 1e5 || x.abs() < 1e-3) {
        format!("{x:.4e}")
    } else {
        format!("{x:.4}")
    }
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let status = match (self.holds, self.kind) {
            (true, _) => "ok       ",
            (false, ConditionKind::Certificate) => "VIOLATED ",
            (false, ConditionKind::Advisory) => "advisory!",
        };
        let ch = match self.channel {
            Some(i) => format!("ch{i}"),
            None => "all".into(),
        };
        let rel = match self.relative_margin() {
            Some(r) => format!(", {:+.1}%", 100.0 * r),
            None => String::new(),
        };
        write!(
            f,
            "[{status}] {ch:<3} {:<10} {:<34} value {} {} required {} (margin {}{rel})",
            self.source,
            self.text,
            fmt_num(self.value),
            if self.strict { ">" } else { ">=" },
            fmt_num(self.required),
            fmt_num(self.margin()),
        )
    }
}

impl fmt::Display for GainReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let nv = self.violations().count();
        let nc = self
            .conditions
            .iter()
            .filter(|c| c.kind == ConditionKind::Certificate)
            .count();
        if self.certified() {
            writeln!(
                f,
                "{}: CERTIFIED (all {nc} sufficient conditions hold for the declared bounds)",
                self.title
            )?;
        } else {
            writeln!(
                f,
                "{}: NOT CERTIFIED ({nv} of {nc} sufficient conditions violated; the gains are merely tuned)",
                self.title
            )?;
        }
        for c in &self.conditions {
            writeln!(f, "  {c}")?;
        }
        for n in &self.notes {
            writeln!(f, "  note: {n}")?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// Algorithm 1, eq. (4)

fn alg1_conditions(
    r: &mut GainReport,
    ch: Option<usize>,
    p: &SuboptimalParams,
    b: &Alg1Bounds,
    source: &'static str,
) {
    use ConditionKind::*;
    r.push(Condition::new(ch, Certificate, "H >= 0 (declared bound)", "bounds", b.h, 0.0, false));
    r.push(Condition::new(ch, Certificate, "d1 > 0 (declared bound)", "bounds", b.d1, 0.0, true));
    r.push(Condition::new(ch, Certificate, "d2 >= d1 (declared bounds)", "bounds", b.d2, b.d1, false));
    r.push(Condition::new(ch, Certificate, "α > 1", source, p.alpha, 1.0, true));
    let den = 3.0 * p.alpha * b.d1 - b.d2;
    r.push(Condition::new(ch, Certificate, "3α·d1 − d2 > 0", source, den, 0.0, true));
    r.push(Condition::new(ch, Certificate, "WM > H/d1", source, p.wm, b.h / b.d1, true));
    let req = if den > 0.0 { 4.0 * b.h / den } else { f64::INFINITY };
    r.push(Condition::new(ch, Certificate, "WM > 4H/(3α·d1 − d2)", source, p.wm, req, true));
    r.push(Condition::new(
        ch,
        Certificate,
        "β in [1/2, 1)  (β ≥ 1/2 ⇒ eq.4 suffices)",
        "§2 Fig.2(c)",
        p.beta,
        0.5,
        false,
    ));
    let prefix = match ch {
        Some(i) => format!("ch{i}: "),
        None => String::new(),
    };
    match contraction_factor(p, b) {
        Some(q) => r.notes.push(format!(
            "{prefix}worst-case contraction of the extrema |z1M(i+1)|/|z1M(i)| <= q = {} (β = {}; derived in this crate, continuous time)",
            fmt_num(q),
            fmt_num(p.beta)
        )),
        None => r.notes.push(format!(
            "{prefix}no contraction guarantee: worst-case q >= 1 or bounds invalid"
        )),
    }
}

/// Checks eq. (4) of the paper for one channel of Algorithm 1 with declared bounds.
pub fn check_algorithm1(params: &SuboptimalParams, bounds: &Alg1Bounds) -> GainReport {
    let mut r = GainReport::new("Algorithm 1 gain conditions, eq. (4)");
    alg1_conditions(&mut r, None, params, bounds, "eq. (4)");
    r
}

/// Checks eq. (4) per channel (each channel with its own gains and bounds).
pub fn check_algorithm1_channels(
    params: &[SuboptimalParams],
    bounds: &[Alg1Bounds],
) -> Result<GainReport, SmcError> {
    if params.len() != bounds.len() {
        return Err(SmcError::LengthMismatch {
            what: "bounds",
            got: bounds.len(),
            expected: params.len(),
        });
    }
    let mut r = GainReport::new(format!(
        "Algorithm 1 gain conditions, eq. (4), {} channels",
        params.len()
    ));
    for (i, (p, b)) in params.iter().zip(bounds).enumerate() {
        alg1_conditions(&mut r, Some(i), p, b, "eq. (4)");
    }
    Ok(r)
}

/// Worst-case contraction factor q of successive extrema for Algorithm 1 under the bounds
/// (continuous time; see the module docs). `None` if the bounds are invalid or q ≥ 1.
pub fn contraction_factor(p: &SuboptimalParams, b: &Alg1Bounds) -> Option<f64> {
    let a = accel_bounds(p, b)?;
    let beta = p.beta;
    let r_min = a.a1m / a.a2_max;
    let r_max = a.a1_max / a.a2m;
    let q = (beta - (1.0 - beta) * r_min)
        .abs()
        .max((beta - (1.0 - beta) * r_max).abs());
    if q.is_finite() && q < 1.0 {
        Some(q)
    } else {
        None
    }
}

struct Accel {
    a1m: f64,
    a1_max: f64,
    a2m: f64,
    a2_max: f64,
}

fn accel_bounds(p: &SuboptimalParams, b: &Alg1Bounds) -> Option<Accel> {
    if !(b.h >= 0.0 && b.d1 > 0.0 && b.d2 >= b.d1 && p.wm > 0.0 && p.alpha >= 1.0) {
        return None;
    }
    if !(b.h.is_finite() && b.d2.is_finite() && p.wm.is_finite() && p.alpha.is_finite()) {
        return None;
    }
    let a = Accel {
        a1m: b.d1 * p.wm - b.h,
        a1_max: b.d2 * p.wm + b.h,
        a2m: p.alpha * b.d1 * p.wm - b.h,
        a2_max: p.alpha * b.d2 * p.wm + b.h,
    };
    if a.a1m > 0.0 && a.a2m > 0.0 {
        Some(a)
    } else {
        None
    }
}

/// Upper bound of the time from a singular point of value `z1m` (z2 = 0 there) to the
/// origin, in continuous time: each cycle from an extremum `z` lasts at most
/// `K·sqrt|z|`, `K = sqrt(2(1−β))·(1/sqrt(a1m) + sqrt(a1M)/a2m)`, and the extrema contract
/// by q, so the total is at most `K·sqrt|z1m| / (1 − sqrt q)`. `None` without contraction.
pub fn reaching_time_from_extremum(p: &SuboptimalParams, b: &Alg1Bounds, z1m: f64) -> Option<f64> {
    let a = accel_bounds(p, b)?;
    let q = contraction_factor(p, b)?;
    let k = (2.0 * (1.0 - p.beta)).sqrt() * (1.0 / a.a1m.sqrt() + a.a1_max.sqrt() / a.a2m);
    let t = k * z1m.abs().sqrt() / (1.0 - q.sqrt());
    t.is_finite().then_some(t)
}

/// Upper bound (continuous time) of the reaching time from an arbitrary initial state
/// `(z1(0), z2(0))` under Algorithm 1 with `z1M = z1(0)` at t = 0: a bound on the time to
/// the first singular point and on its value, plus [`reaching_time_from_extremum`].
/// Returns `(t_first, |z1M1| bound, total bound)`.
pub fn reaching_time_bound(
    p: &SuboptimalParams,
    b: &Alg1Bounds,
    z1_0: f64,
    z2_0: f64,
) -> Option<(f64, f64, f64)> {
    let a = accel_bounds(p, b)?;
    if !(z1_0.is_finite() && z2_0.is_finite()) {
        return None;
    }
    let (t0, m1) = if z1_0 * z2_0 >= 0.0 || z1_0 == 0.0 {
        // moving away (or z1 = 0): the control decelerates at >= a1m (W >= WM) until z2 = 0
        (z2_0.abs() / a.a1m, z1_0.abs() + z2_0 * z2_0 / (2.0 * a.a1m))
    } else {
        // moving toward the origin: phase 1 down to β·z1(0), then deceleration >= a2m
        let d1 = (1.0 - p.beta) * z1_0.abs();
        let v2 = z2_0 * z2_0 + 2.0 * a.a1_max * d1;
        let t1 = (d1 / z2_0.abs()).min((2.0 * d1 / a.a1m).sqrt());
        let t2 = v2.sqrt() / a.a2m;
        let overshoot = v2 / (2.0 * a.a2m);
        let bz = p.beta * z1_0.abs();
        (t1 + t2, bz.max(overshoot - bz))
    };
    let rest = reaching_time_from_extremum(p, b, m1)?;
    let total = t0 + rest;
    total.is_finite().then_some((t0, m1, total))
}

// ---------------------------------------------------------------------------------------
// B11 bounds, Proposition 1, per-channel certificate, observer

/// Element-wise bounds of the (uncertain) matrix B11 of eq. (6), n ≤ [`MAX_CHANNELS`]:
/// `diag_min_i ≤ B11ii ≤ diag_max_i`, `|B11ij| ≤ off_abs_ij` (i ≠ j).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct B11Bounds {
    n: usize,
    diag_min: [f64; MAX_CHANNELS],
    diag_max: [f64; MAX_CHANNELS],
    off_abs: [[f64; MAX_CHANNELS]; MAX_CHANNELS],
}

impl B11Bounds {
    fn empty(n: usize) -> Result<Self, SmcError> {
        if n == 0 || n > MAX_CHANNELS {
            return Err(SmcError::ChannelCount(n));
        }
        Ok(B11Bounds {
            n,
            diag_min: [f64::INFINITY; MAX_CHANNELS],
            diag_max: [f64::NEG_INFINITY; MAX_CHANNELS],
            off_abs: [[0.0; MAX_CHANNELS]; MAX_CHANNELS],
        })
    }

    /// A known matrix (row-major, n×n): the bounds are the matrix itself.
    pub fn from_matrix(n: usize, b: &[f64]) -> Result<Self, SmcError> {
        let mut s = Self::empty(n)?;
        s.include(b)?;
        Ok(s)
    }

    /// The envelope of a set of sampled matrices (row-major n×n each), e.g. B11 = M*⁻¹
    /// evaluated over a grid of the workspace. (Only as good as the sampling.)
    pub fn from_samples<'a>(
        n: usize,
        samples: impl IntoIterator<Item = &'a [f64]>,
    ) -> Result<Self, SmcError> {
        let mut s = Self::empty(n)?;
        let mut any = false;
        for b in samples {
            s.include(b)?;
            any = true;
        }
        if !any {
            return Err(SmcError::LengthMismatch {
                what: "samples",
                got: 0,
                expected: 1,
            });
        }
        Ok(s)
    }

    fn include(&mut self, b: &[f64]) -> Result<(), SmcError> {
        let n = self.n;
        if b.len() != n * n {
            return Err(SmcError::LengthMismatch {
                what: "B11 (row-major n×n)",
                got: b.len(),
                expected: n * n,
            });
        }
        for i in 0..n {
            for j in 0..n {
                let x = b[i * n + j];
                if !x.is_finite() {
                    return Err(SmcError::InvalidParameter {
                        name: "B11 entry",
                        value: x,
                        why: "must be finite",
                    });
                }
                if i == j {
                    self.diag_min[i] = self.diag_min[i].min(x);
                    self.diag_max[i] = self.diag_max[i].max(x);
                } else {
                    self.off_abs[i][j] = self.off_abs[i][j].max(x.abs());
                }
            }
        }
        Ok(())
    }

    /// Widens by a relative uncertainty `rel` ≥ 0: diagonal in
    /// `[min·(1−rel), max·(1+rel)]`, off-diagonal bounds ·(1+rel).
    pub fn with_relative_uncertainty(mut self, rel: f64) -> Self {
        let rel = if rel.is_finite() && rel > 0.0 { rel } else { 0.0 };
        for i in 0..self.n {
            self.diag_min[i] *= 1.0 - rel;
            self.diag_max[i] *= 1.0 + rel;
            for j in 0..self.n {
                self.off_abs[i][j] *= 1.0 + rel;
            }
        }
        self
    }

    /// `P + B11` with `P = diag(p)` (the matrix of the observer error, eq. 12).
    pub fn shifted(&self, p: &[f64]) -> Result<Self, SmcError> {
        if p.len() != self.n {
            return Err(SmcError::LengthMismatch {
                what: "p",
                got: p.len(),
                expected: self.n,
            });
        }
        let mut s = *self;
        for (i, pi) in p.iter().enumerate() {
            s.diag_min[i] += pi;
            s.diag_max[i] += pi;
        }
        Ok(s)
    }

    /// Dimension n.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Lower bound of B11ii.
    pub fn diag_min(&self, i: usize) -> f64 {
        self.diag_min.get(i).copied().unwrap_or(f64::NAN)
    }
    /// Upper bound of B11ii.
    pub fn diag_max(&self, i: usize) -> f64 {
        self.diag_max.get(i).copied().unwrap_or(f64::NAN)
    }
    /// Bound of |B11ij|, i ≠ j (0 on the diagonal).
    pub fn off_abs(&self, i: usize, j: usize) -> f64 {
        if i == j || i >= self.n || j >= self.n {
            0.0
        } else {
            self.off_abs[i][j]
        }
    }
    /// Σ_j≠i |B11ij| bound.
    pub fn off_row_sum(&self, i: usize) -> f64 {
        (0..self.n).map(|j| self.off_abs(i, j)).sum()
    }
    /// g1i = min B11ii − Σ_j≠i |B11ij| (Proposition 1).
    pub fn g1(&self, i: usize) -> f64 {
        self.diag_min(i) - self.off_row_sum(i)
    }
    /// g2i = max B11ii + Σ_j≠i |B11ij| (Proposition 1).
    pub fn g2(&self, i: usize) -> f64 {
        self.diag_max(i) + self.off_row_sum(i)
    }
}

fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), SmcError> {
    if got == expected {
        Ok(())
    } else {
        Err(SmcError::LengthMismatch { what, got, expected })
    }
}

/// Proposition 1 as printed (eq. 10): one amplitude `vm` for every channel, α unused,
/// `f_star[i]` the bound F*i of the channel's disturbance (including B12·v2).
pub fn check_proposition1(vm: f64, f_star: &[f64], b11: &B11Bounds) -> Result<GainReport, SmcError> {
    use ConditionKind::*;
    let n = b11.n();
    check_len("f_star", f_star.len(), n)?;
    let mut r = GainReport::new(format!("Proposition 1 gain conditions, eq. (10), {n} channels"));
    for i in 0..n {
        r.push(Condition::new(
            Some(i),
            Certificate,
            "g1i = B11ii − Σ|B11ij| > 0 (dominance)",
            "Prop. 1",
            b11.g1(i),
            0.0,
            true,
        ));
    }
    let fm = f_star.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    let g1s = (0..n).map(|i| b11.g1(i)).fold(f64::INFINITY, f64::min);
    let g2s = (0..n).map(|i| b11.g2(i)).fold(f64::NEG_INFINITY, f64::max);
    let den = 3.0 * g1s - g2s;
    r.push(Condition::new(None, Certificate, "3g*1 − g*2 > 0", "eq. (10)", den, 0.0, true));
    let req1 = if g1s > 0.0 { fm / g1s } else { f64::INFINITY };
    r.push(Condition::new(None, Certificate, "VM >= F*M/g*1", "eq. (10)", vm, req1, false));
    let req2 = if den > 0.0 { 4.0 * fm / den } else { f64::INFINITY };
    r.push(Condition::new(None, Certificate, "VM >= 4F*M/(3g*1 − g*2)", "eq. (10)", vm, req2, false));
    r.notes.push(format!(
        "F*M = {}, g*1 = {}, g*2 = {}",
        fmt_num(fm),
        fmt_num(g1s),
        fmt_num(g2s)
    ));
    Ok(r)
}

fn per_channel_into(
    r: &mut GainReport,
    params: &[SuboptimalParams],
    f_bar: &[f64],
    b: &B11Bounds,
    source: &'static str,
) {
    let n = b.n();
    for i in 0..n {
        let coupling: f64 = (0..n)
            .filter(|&j| j != i)
            .map(|j| b.off_abs(i, j) * params[j].alpha * params[j].wm)
            .sum();
        let bounds = Alg1Bounds {
            h: f_bar[i] + coupling,
            d1: b.diag_min(i),
            d2: b.diag_max(i),
        };
        r.notes.push(format!(
            "ch{i}: H = F̄ + Σ|B11ij|·αj·WMj = {} + {} = {}, d1 = {}, d2 = {}",
            fmt_num(f_bar[i]),
            fmt_num(coupling),
            fmt_num(bounds.h),
            fmt_num(bounds.d1),
            fmt_num(bounds.d2)
        ));
        alg1_conditions(r, Some(i), &params[i], &bounds, source);
    }
}

/// Per-component gains on `x'' = F + B11·v1` (Proposition 1 generalised, ALGORITHM.md
/// §5): channel i is certified by eq. (4) with `H_i = F̄_i + Σ_j≠i |B11ij|·α_j·WM_j`,
/// `d1_i = min B11ii`, `d2_i = max B11ii`.
pub fn check_per_channel(
    params: &[SuboptimalParams],
    f_bar: &[f64],
    b11: &B11Bounds,
) -> Result<GainReport, SmcError> {
    let n = b11.n();
    check_len("params", params.len(), n)?;
    check_len("f_bar", f_bar.len(), n)?;
    let mut r = GainReport::new(format!(
        "Per-component Algorithm 1 gain conditions (eq. (4) per channel, coupling as disturbance), {n} channels"
    ));
    per_channel_into(&mut r, params, f_bar, b11, "eq.(4)/P1");
    Ok(r)
}

/// The observer (eq. 11–12): Algorithm 1 on e with matrix `P + B11` and disturbance
/// bound `F̄_i + Γ_i`; certified per channel as in [`check_per_channel`]. Also reports, as
/// advisory, the paper's P rule (eq. 11) and the dominance of `(P + B11)·diag(WM)`
/// (ALGORITHM.md §5).
pub fn check_observer(
    params: &[ObserverParams],
    f_bar: &[f64],
    b11: &B11Bounds,
) -> Result<GainReport, SmcError> {
    use ConditionKind::*;
    let n = b11.n();
    check_len("params", params.len(), n)?;
    check_len("f_bar", f_bar.len(), n)?;
    let mut p = [0.0; MAX_CHANNELS];
    let mut alg = [SuboptimalParams::new(1.0, 1.0, 0.5); MAX_CHANNELS];
    let mut fb = [0.0; MAX_CHANNELS];
    for i in 0..n {
        p[i] = params[i].p;
        alg[i] = params[i].alg;
        fb[i] = f_bar[i] + params[i].gamma;
    }
    let shifted = b11.shifted(&p[..n])?;
    let mut r = GainReport::new(format!(
        "Observer gain conditions (eq. (11)-(12): matrix P + B11, disturbance F̄ + Γ), {n} channels"
    ));
    per_channel_into(&mut r, &alg[..n], &fb[..n], &shifted, "eq.(12)+(4)");
    let p_paper = observer_p_paper(b11);
    for i in 0..n {
        r.push(Condition::new(
            Some(i),
            Advisory,
            "p_i >= max_k Σ|B11kj| (paper's P rule)",
            "eq. (11)",
            p[i],
            p_paper,
            false,
        ));
        let row: f64 = (0..n)
            .filter(|&j| j != i)
            .map(|j| b11.off_abs(i, j) * alg[j].wm)
            .sum();
        r.push(Condition::new(
            Some(i),
            Advisory,
            "(p_i + B11ii)·WM_i > Σ|B11ij|·WM_j",
            "ALG §5",
            (p[i] + b11.diag_min(i)) * alg[i].wm,
            row,
            true,
        ));
    }
    for i in 0..n {
        // eq. (13) once e slides: z'' = P(P+B11)⁻¹F + [I − P(P+B11)⁻¹]w; diagonal
        // approximation of the reaching condition of s_z: Γ·B11ii/(p+B11ii) > p·F̄/(p+B11ii)
        r.push(Condition::new(
            Some(i),
            Advisory,
            "Γ_i·min B11ii > p_i·F̄_i (eq.13, diag. approx.)",
            "eq. (13)",
            params[i].gamma * b11.diag_min(i),
            p[i] * f_bar[i],
            true,
        ));
    }
    r.notes.push(
        "under sampling the observer loop has a dead zone ≈ (Γ·T/2 + p·α·WM·T)/c_z (ALGORITHM.md §5): accuracy O(T)".into(),
    );
    Ok(r)
}

/// The paper's observer gain (eq. 11): `p = max_i Σ_j≠i |B11ij|` (P = p·I).
pub fn observer_p_paper(b11: &B11Bounds) -> f64 {
    (0..b11.n()).map(|i| b11.off_row_sum(i)).fold(0.0, f64::max)
}

/// The smallest diagonal P making `(P + B11)·diag(WM)` diagonally dominant by rows, with a
/// relative `margin` ≥ 0 (ALGORITHM.md §5, the rule that worked under sampling):
/// `p_i = max(0, (1 + margin)·Σ_j≠i |B11ij|·WM_j / WM_i − min B11ii)`.
pub fn observer_p_dominant(
    b11: &B11Bounds,
    wm: &[f64],
    margin: f64,
) -> Result<[f64; MAX_CHANNELS], SmcError> {
    let n = b11.n();
    check_len("wm", wm.len(), n)?;
    for &w in wm {
        crate::check_param("wm", w, w > 0.0, "must be finite and > 0")?;
    }
    crate::check_param("margin", margin, margin >= 0.0, "must be finite and >= 0")?;
    let mut p = [0.0; MAX_CHANNELS];
    for i in 0..n {
        let row: f64 = (0..n)
            .filter(|&j| j != i)
            .map(|j| b11.off_abs(i, j) * wm[j])
            .sum();
        p[i] = ((1.0 + margin) * row / wm[i] - b11.diag_min(i)).max(0.0);
    }
    Ok(p)
}

// ---------------------------------------------------------------------------------------
// Baselines

/// First-order reaching condition for `s' = h + d·u`, `|h| < H`, `d ≥ d1`: `K > H/d1`.
pub fn check_first_order(k: f64, bounds: &Alg1Bounds) -> GainReport {
    use ConditionKind::*;
    let mut r = GainReport::new("First-order sliding mode reaching condition");
    r.push(Condition::new(None, Certificate, "d1 > 0 (declared bound)", "bounds", bounds.d1, 0.0, true));
    r.push(Condition::new(None, Certificate, "K > H/d1", "η-reaching", k, bounds.h / bounds.d1, true));
    r
}

/// Levant's sufficient condition for super-twisting on `s' = φ + γ·u` with `|φ'| ≤ C`,
/// `Γm ≤ γ ≤ ΓM`: `k2 > C/Γm`, `k1² ≥ 4·C·ΓM·(k2 + C) / (Γm²·(Γm·k2 − C))`.
pub fn check_super_twisting(p: &SuperTwistingParams, c: f64, gm: f64, gmax: f64) -> GainReport {
    use ConditionKind::*;
    let mut r = GainReport::new("Super-twisting gain conditions (Levant)");
    r.push(Condition::new(None, Certificate, "Γm > 0 (declared bound)", "bounds", gm, 0.0, true));
    r.push(Condition::new(None, Certificate, "ΓM >= Γm (declared bounds)", "bounds", gmax, gm, false));
    r.push(Condition::new(None, Certificate, "C >= 0 (declared bound)", "bounds", c, 0.0, false));
    r.push(Condition::new(None, Certificate, "k2 > C/Γm", "Levant", p.k2, c / gm, true));
    let den = gm * gm * (gm * p.k2 - c);
    let req = if den > 0.0 {
        4.0 * c * gmax * (p.k2 + c) / den
    } else {
        f64::INFINITY
    };
    r.push(Condition::new(
        None,
        Certificate,
        "k1² >= 4CΓM(k2+C)/(Γm²(Γm k2 − C))",
        "Levant",
        p.k1 * p.k1,
        req,
        false,
    ));
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(wm: f64, alpha: f64) -> SuboptimalParams {
        SuboptimalParams::new(wm, alpha, 0.5)
    }

    fn cond<'a>(r: &'a GainReport, ch: Option<usize>, text: &str) -> &'a Condition {
        r.conditions
            .iter()
            .find(|c| c.channel == ch && c.text == text)
            .unwrap_or_else(|| panic!("no condition {text}"))
    }

    /// Hand-worked: H = 1, d1 = 0.5, d2 = 2, α = 2, WM = 5.
    /// 3αd1 − d2 = 3·2·0.5 − 2 = 1 > 0; H/d1 = 2; 4H/(3αd1 − d2) = 4/1 = 4; WM = 5 > 4:
    /// certified with margin 1 (25 %) on the binding condition.
    #[test]
    fn algorithm1_hand_case_certified() {
        let r = check_algorithm1(&p(5.0, 2.0), &Alg1Bounds { h: 1.0, d1: 0.5, d2: 2.0 });
        assert!(r.certified(), "{r}");
        let c = cond(&r, None, "3α·d1 − d2 > 0");
        assert!((c.value - 1.0).abs() < 1e-15);
        let c = cond(&r, None, "WM > H/d1");
        assert_eq!((c.value, c.required), (5.0, 2.0));
        let c = cond(&r, None, "WM > 4H/(3α·d1 − d2)");
        assert!((c.required - 4.0).abs() < 1e-12);
        assert!((c.margin() - 1.0).abs() < 1e-12);
        assert!((c.relative_margin().unwrap() - 0.25).abs() < 1e-12);
        // contraction by hand: a1m = 0.5·5 − 1 = 1.5, a1M = 2·5 + 1 = 11,
        // a2m = 2·0.5·5 − 1 = 4, a2M = 2·2·5 + 1 = 21;
        // q = max(|0.5 − 0.5·1.5/21|, |0.5 − 0.5·11/4|) = max(0.4643, 0.875) = 0.875
        let q = contraction_factor(&p(5.0, 2.0), &Alg1Bounds { h: 1.0, d1: 0.5, d2: 2.0 }).unwrap();
        assert!((q - 0.875).abs() < 1e-12, "q = {q}");
        let text = format!("{r}");
        assert!(text.contains("CERTIFIED"), "{text}");
        assert!(!text.contains("NOT CERTIFIED"));
    }

    /// Hand-worked: same bounds, WM = 3: 3 > H/d1 = 2 holds but 3 < 4 = 4H/(3αd1 − d2):
    /// violated by 1 (−25 %). And α = 1.2: 3·1.2·0.5 − 2 = −0.2 < 0 → unattainable.
    #[test]
    fn algorithm1_hand_case_violated() {
        let b = Alg1Bounds { h: 1.0, d1: 0.5, d2: 2.0 };
        let r = check_algorithm1(&p(3.0, 2.0), &b);
        assert!(!r.certified());
        let v: Vec<_> = r.violations().collect();
        assert_eq!(v.len(), 1);
        assert_eq!(v[0].text, "WM > 4H/(3α·d1 − d2)");
        assert!((v[0].margin() + 1.0).abs() < 1e-12);
        let text = format!("{r}");
        assert!(text.contains("NOT CERTIFIED (1 of"), "{text}");
        assert!(text.contains("VIOLATED"));
        assert!(contraction_factor(&p(3.0, 2.0), &b).is_none());

        let r = check_algorithm1(&p(100.0, 1.2), &b);
        assert!(!r.certified());
        let c = cond(&r, None, "3α·d1 − d2 > 0");
        assert!((c.value + 0.2).abs() < 1e-12 && !c.holds);
        assert!(cond(&r, None, "WM > 4H/(3α·d1 − d2)").required.is_infinite());
    }

    #[test]
    fn alpha_one_and_nan_bounds_never_certify() {
        // α = 1 violates α > 1 even with huge WM (d1 = d2 = 1 → 3·1 − 1 = 2 > 0)
        let r = check_algorithm1(&p(1e6, 1.0), &Alg1Bounds { h: 1.0, d1: 1.0, d2: 1.0 });
        assert_eq!(r.violations().count(), 1);
        let r = check_algorithm1(&p(5.0, 2.0), &Alg1Bounds { h: f64::NAN, d1: 0.5, d2: 2.0 });
        assert!(!r.certified());
        let r = check_algorithm1(&p(5.0, 2.0), &Alg1Bounds { h: 1.0, d1: 2.0, d2: 0.5 });
        assert!(!r.certified());
    }

    /// Hand-worked Proposition 1: B11 = [[4, 1], [−0.5, 3]], F* = [2, 1].
    /// g1 = [4 − 1, 3 − 0.5] = [3, 2.5], g2 = [5, 3.5]; g*1 = 2.5, g*2 = 5;
    /// 3g*1 − g*2 = 2.5; F*M = 2; F*M/g*1 = 0.8; 4F*M/(3g*1 − g*2) = 8/2.5 = 3.2.
    #[test]
    fn proposition1_hand_case() {
        let b = B11Bounds::from_matrix(2, &[4.0, 1.0, -0.5, 3.0]).unwrap();
        assert_eq!((b.g1(0), b.g1(1), b.g2(0), b.g2(1)), (3.0, 2.5, 5.0, 3.5));
        let r = check_proposition1(3.2, &[2.0, 1.0], &b).unwrap();
        assert!(r.certified(), "{r}"); // ≥ is non-strict in eq. (10)
        assert!((cond(&r, None, "VM >= 4F*M/(3g*1 − g*2)").required - 3.2).abs() < 1e-12);
        assert!((cond(&r, None, "VM >= F*M/g*1").required - 0.8).abs() < 1e-12);
        let r = check_proposition1(3.1, &[2.0, 1.0], &b).unwrap();
        assert!(!r.certified());
        // not dominant: [[1, 2], [2, 5]] → g1_0 = −1
        let b = B11Bounds::from_matrix(2, &[1.0, 2.0, 2.0, 5.0]).unwrap();
        let r = check_proposition1(100.0, &[1.0, 1.0], &b).unwrap();
        assert!(!r.certified());
        assert!(!cond(&r, Some(0), "g1i = B11ii − Σ|B11ij| > 0 (dominance)").holds);
    }

    /// Hand-worked per-channel: B11 = [[2, 0.5], [0.5, 1]], F̄ = [1, 1],
    /// gains ch0 (WM 4, α 2), ch1 (WM 10, α 2).
    /// ch0: H = 1 + 0.5·2·10 = 11, d1 = d2 = 2: 3αd1 − d2 = 10, 4H/10 = 4.4 > WM = 4 ✗.
    /// ch1: H = 1 + 0.5·2·4 = 5, d1 = d2 = 1: 3·2·1 − 1 = 5, 4·5/5 = 4, H/d1 = 5; WM = 10 ✓.
    #[test]
    fn per_channel_hand_case() {
        let b = B11Bounds::from_matrix(2, &[2.0, 0.5, 0.5, 1.0]).unwrap();
        let r = check_per_channel(&[p(4.0, 2.0), p(10.0, 2.0)], &[1.0, 1.0], &b).unwrap();
        assert!(!r.certified());
        assert!(!r.channel_certified(0));
        assert!(r.channel_certified(1));
        assert_eq!(r.certified_mask(2), 0b10);
        let c = cond(&r, Some(0), "WM > 4H/(3α·d1 − d2)");
        assert!((c.required - 4.4).abs() < 1e-12);
        let c = cond(&r, Some(1), "WM > H/d1");
        assert!((c.required - 5.0).abs() < 1e-12);
    }

    /// Observer hand case: B11 = [[1, 0.8], [0.8, 1]] (not dominant, g1 = 0.2 but coupled).
    /// Paper's rule: p ≥ 0.8. Dominant rule with WM = [1, 4], margin 0:
    /// p0 = 0.8·4/1 − 1 = 2.2, p1 = 0.8·1/4 − 1 < 0 → 0.
    #[test]
    fn observer_p_rules_hand_case() {
        let b = B11Bounds::from_matrix(2, &[1.0, 0.8, 0.8, 1.0]).unwrap();
        assert!((observer_p_paper(&b) - 0.8).abs() < 1e-15);
        let pd = observer_p_dominant(&b, &[1.0, 4.0], 0.0).unwrap();
        assert!((pd[0] - 2.2).abs() < 1e-12 && pd[1] == 0.0, "{pd:?}");
        let pd = observer_p_dominant(&b, &[1.0, 4.0], 0.5).unwrap();
        assert!((pd[0] - (1.5 * 3.2 - 1.0)).abs() < 1e-12);
        assert!(observer_p_dominant(&b, &[1.0], 0.0).is_err());
        assert!(observer_p_dominant(&b, &[1.0, 0.0], 0.0).is_err());
    }

    /// Observer check: P + B11 and F̄ + Γ. B11 = [[1, 0.8], [0.8, 1]], p = [3, 3],
    /// Γ = [1, 1], F̄ = [1, 1], WM = [20, 20], α = 2.
    /// ch0: d1 = d2 = 4, H = (1 + 1) + 0.8·2·20 = 34, 3αd1 − d2 = 20, 4H/20 = 6.8,
    /// H/d1 = 8.5; WM = 20 ✓.
    #[test]
    fn observer_check_hand_case() {
        let b = B11Bounds::from_matrix(2, &[1.0, 0.8, 0.8, 1.0]).unwrap();
        let op = ObserverParams {
            alg: p(20.0, 2.0),
            p: 3.0,
            gamma: 1.0,
            cz: 5.0,
        };
        let r = check_observer(&[op, op], &[1.0, 1.0], &b).unwrap();
        assert!(r.certified(), "{r}");
        let c = cond(&r, Some(0), "WM > H/d1");
        assert!((c.required - 8.5).abs() < 1e-12);
        let c = cond(&r, Some(0), "WM > 4H/(3α·d1 − d2)");
        assert!((c.required - 6.8).abs() < 1e-12);
        // without Γ in F̄ the required H/d1 would be 8.25: check Γ is included
        assert!(r.notes.iter().any(|n| n.contains("= 2.0000 + 32.0000")), "{:?}", r.notes);
    }

    #[test]
    fn relative_uncertainty_and_samples() {
        let b = B11Bounds::from_samples(2, [&[2.0, 0.1, 0.1, 1.0][..], &[3.0, -0.3, 0.2, 0.5][..]])
            .unwrap();
        assert_eq!((b.diag_min(0), b.diag_max(0), b.diag_min(1), b.diag_max(1)), (2.0, 3.0, 0.5, 1.0));
        assert_eq!((b.off_abs(0, 1), b.off_abs(1, 0)), (0.3, 0.2));
        let w = b.with_relative_uncertainty(0.1);
        assert!((w.diag_min(0) - 1.8).abs() < 1e-15 && (w.diag_max(0) - 3.3).abs() < 1e-15);
        assert!(B11Bounds::from_matrix(2, &[1.0; 3]).is_err());
        assert!(B11Bounds::from_matrix(9, &[1.0; 81]).is_err());
        assert!(B11Bounds::from_matrix(1, &[f64::NAN]).is_err());
    }

    /// Super-twisting hand case: C = 1, Γm = 1, ΓM = 2, k2 = 3:
    /// k1² ≥ 4·1·2·(3 + 1)/(1·(3 − 1)) = 16 → k1 ≥ 4.
    #[test]
    fn super_twisting_hand_case() {
        let ok = check_super_twisting(&SuperTwistingParams::new(4.0, 3.0), 1.0, 1.0, 2.0);
        assert!(ok.certified(), "{ok}");
        let bad = check_super_twisting(&SuperTwistingParams::new(3.9, 3.0), 1.0, 1.0, 2.0);
        assert!(!bad.certified());
        let bad = check_super_twisting(&SuperTwistingParams::new(100.0, 0.5), 1.0, 1.0, 2.0);
        assert!(!bad.certified());
        let fo = check_first_order(2.1, &Alg1Bounds { h: 1.0, d1: 0.5, d2: 1.0 });
        assert!(fo.certified());
        assert!(!check_first_order(1.9, &Alg1Bounds { h: 1.0, d1: 0.5, d2: 1.0 }).certified());
    }

    #[test]
    fn reaching_bound_hand_case() {
        // H = 0, d = 1, α = 2, β = 1/2, WM = 1: a1 = 1, a2 = 2; r = 1/2;
        // q = |0.5 − 0.5·0.5| = 0.25. K = sqrt(1)·(1 + 1/2) = 1.5.
        // From z1M = 1: T ≤ 1.5/(1 − 0.5) = 3.
        let b = Alg1Bounds { h: 0.0, d1: 1.0, d2: 1.0 };
        let pp = p(1.0, 2.0);
        assert!((contraction_factor(&pp, &b).unwrap() - 0.25).abs() < 1e-15);
        assert!((reaching_time_from_extremum(&pp, &b, 1.0).unwrap() - 3.0).abs() < 1e-12);
        let (t0, m1, _) = reaching_time_bound(&pp, &b, 1.0, 0.0).unwrap();
        // moving away branch with z2 = 0: t0 = 0, m1 = 1
        assert_eq!((t0, m1), (0.0, 1.0));
    }
}
