//! Algorithm 1, eq. (4) of the paper (§2): α > 1, 3αd1 − d2 > 0, WM > H/d1,
//! WM > 4H/(3αd1 − d2); with the contraction factor of the extrema and a reaching-time
//! bound derived from the same accelerations.
use super::*;

pub(super) fn alg1_conditions(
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
