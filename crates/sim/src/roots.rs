//! Locating an event inside a step: the zero of an event function by Illinois regula
//! falsi.

/// The time s ∈ (0, h] at which `g` crosses from ≥ 0 (before) to < 0 (after), given
/// g(0) = `g0` ≥ 0 and g(h) = `g1` < 0: Illinois regula falsi, at most 80 evaluations,
/// until |g| ≤ `tol` or the bracket collapses. Returns the earliest after-side point found
/// (an evaluation with g < 0 or |g| ≤ tol; `h` if none better). `g` may fail.
pub(crate) fn illinois<E>(h: f64, g0: f64, g1: f64, tol: f64, mut g: impl FnMut(f64) -> Result<f64, E>) -> Result<f64, E> {
    let (mut a, mut ga) = (0.0, g0);
    let (mut b, mut gb) = (h, g1);
    let mut best_s = h;
    let mut side = 0i32;
    for _ in 0..80 {
        if gb.abs() <= tol || (b - a) <= 1e-15 * h.max(1e-300) {
            break;
        }
        let mut s = if ga - gb != 0.0 { b - gb * (b - a) / (gb - ga) } else { 0.5 * (a + b) };
        if !(s > a && s < b) {
            s = 0.5 * (a + b);
        }
        let gs = g(s)?;
        if gs < 0.0 || gs.abs() <= tol {
            b = s;
            gb = gs;
            best_s = s;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
            if gs.abs() <= tol {
                break;
            }
        } else {
            a = s;
            ga = gs;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        }
    }
    Ok(best_s)
}

#[cfg(test)]
mod tests {
    #[test]
    fn finds_the_crossing_of_a_smooth_function() {
        // g(s) = cos(s) − 0.5 crosses at π/3
        let s = super::illinois::<()>(2.0, 0.5, (2.0f64).cos() - 0.5, 1e-12, |s| Ok(s.cos() - 0.5)).unwrap();
        assert!((s - std::f64::consts::FRAC_PI_3).abs() < 1e-9, "{s}");
    }
}
