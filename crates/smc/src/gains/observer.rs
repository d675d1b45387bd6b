//! The observer, eq. (11)–(12): Algorithm 1 on e with P + B11 and disturbance F̄ + Γ;
//! the paper's P rule (eq. 11) and the diagonal P that worked under sampling.
use super::*;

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
