//! Proposition 1, eq. (10) (§3): one VM for every channel, 3g*1 > g*2; and the
//! per-channel certificate for per-component gains (coupling counted as disturbance).
use super::*;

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

pub(super) fn per_channel_into(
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
