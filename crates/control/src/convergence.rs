//! What "converged" means (the README's definition), one copy for every reporter:
//! `hybrid-smc simulate`'s summary and the demo's.
//!
//! A run converged when max_i |s1_i| < [`S1_TOL`] and |λ − λd| ≤ [`force_band`] (λd),
//! both held from some time to the end, for at least [`hold_window`] of the run. The band
//! is max(5 % · λd, 0.5 N): the sampled force ripple floor at T = 1 ms is ≈ ±0.4 N
//! independent of λd (ALGORITHM.md §5), so 5 % of a 5 N target is below what any
//! setting of K2 reaches.

/// Threshold of the s1 settling test (rad/s).
pub const S1_TOL: f64 = 1e-2;

/// The force band (N) around λd.
pub fn force_band(lambda_d: f64) -> f64 {
    (0.05 * lambda_d.abs()).max(0.5)
}

/// How long both must hold before the end of a run of `duration_s`: min(0.5 s, 25 %).
pub fn hold_window(duration_s: f64) -> f64 {
    (0.25 * duration_s).min(0.5)
}

/// The first index after which no sample is `bad` (0 if none is; None if the last is).
pub fn settle_index<T>(samples: &[T], bad: impl Fn(&T) -> bool) -> Option<usize> {
    match samples.iter().rposition(bad) {
        None if samples.is_empty() => None,
        None => Some(0),
        Some(i) if i + 1 < samples.len() => Some(i + 1),
        Some(_) => None,
    }
}

/// Settle time of `(t, error)` samples inside `tol` (|error| ≤ tol; NaN is outside).
pub fn settle_time(samples: &[(f64, f64)], tol: f64) -> Option<f64> {
    // NaN is outside the band
    settle_index(samples, |(_, e)| !matches!(e.abs().partial_cmp(&tol), Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal))).map(|i| samples[i].0)
}

/// Converged: settled from `t_settled` with at least the hold window left before `t_end`.
pub fn converged(t_settled: Option<f64>, t_end: f64, duration_s: f64) -> bool {
    matches!(t_settled, Some(t) if t_end - t >= hold_window(duration_s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settle_times_and_band() {
        let s = vec![(0.0, 5.0), (1.0, 0.5), (2.0, 2.0), (3.0, 0.1), (4.0, 0.2)];
        assert_eq!(settle_time(&s, 1.0), Some(3.0));
        assert_eq!(settle_time(&[(0.0, 5.0)], 1.0), None);
        assert_eq!(settle_time(&[(0.0, f64::NAN), (1.0, 0.0)], 1.0), Some(1.0));
        assert_eq!(settle_time(&[], 1.0), None);
        assert_eq!(force_band(5.0), 0.5);
        assert_eq!(force_band(20.0), 1.0);
        assert!(converged(Some(1.0), 3.0, 3.0));
        assert!(!converged(Some(2.8), 3.0, 3.0));
        assert!(!converged(None, 3.0, 3.0));
    }
}
