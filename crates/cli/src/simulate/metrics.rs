//! Summary metrics of a closed-loop run, computed from the per-period trace.
//!
//! All metrics use the simulator's true state (s1 from the true q, q'; the true normal
//! force λ), not the noisy measurements the controller saw.
use serde::Serialize;

/// One control period.
#[derive(Debug, Clone, Default)]
pub struct Row {
    pub t: f64,
    /// s1 from the true plant state.
    pub s1: Vec<f64>,
    /// s1 as the controller computed it (noisy measurement).
    pub s1_meas: Vec<f64>,
    pub lambda: f64,
    pub lambda_meas: f64,
    pub lambda_d: f64,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub q1d: Vec<f64>,
    pub tau: Vec<f64>,
    pub tau_dot: Vec<f64>,
    pub sliding: bool,
    pub residual: f64,
    pub tool: [f64; 3],
}

#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub controller: String,
    pub mode: String,
    pub period_s: f64,
    pub duration_s: f64,
    pub lambda_d_n: f64,
    pub plant_mass_scale: f64,
    pub seed: u64,
    /// Time after which max_i |s1_i| < 1e-2 until the end (null: never).
    pub s1_settle_time_s: Option<f64>,
    /// Time after which |λ − λd| < 0.05·λd until the end (null: never).
    pub force_settle_time_s: Option<f64>,
    /// Per component sup |s1_i| after s1_settle_time_s (null when not settled).
    pub s1_sup_after_settle: Option<Vec<f64>>,
    /// sup |λ − λd| after force_settle_time_s (N).
    pub force_error_sup_after_settle_n: Option<f64>,
    /// Time after which |λ − λd| ≤ 0.5 N until the end.
    pub force_settle_0_5n_time_s: Option<f64>,
    pub tau_max_abs: f64,
    /// max over joints and periods of |Δτ|/T (N·m/s).
    pub tau_rate_max_abs: f64,
    /// max over joints and periods of |Δτ| (N·m).
    pub tau_step_max_abs: f64,
    /// Σ_i Σ_k |Δτ_i| per second after both settle times (N·m/s).
    pub tau_total_variation_per_s: Option<f64>,
    /// Same, over the whole run.
    pub tau_total_variation_per_s_whole_run: f64,
    /// The force band used for `converged`: max(0.05·λd, 0.5 N).
    pub force_band_n: f64,
    /// Time after which |λ − λd| ≤ force_band_n until the end.
    pub force_band_settle_time_s: Option<f64>,
    pub first_contact_time_s: Option<f64>,
    pub lambda_min_after_contact_n: Option<f64>,
    pub lambda_max_n: f64,
    pub constraint_residual_max_m: f64,
    /// s1 settled and λ inside the force band, both for at least min(0.5 s, 25 % of the run)
    /// before the end, and every torque finite.
    pub converged: bool,
    pub controller_rejections: u64,
    /// Periods in which the safety supervisor was not `running` (contact lost, a
    /// fault, …): the law's torque was replaced by the supervisor's reaction.
    pub periods_not_running: u64,
    pub wall_time_s: f64,
}

use control::convergence::{self, settle_index as settle_time, S1_TOL};

pub struct RunInfo {
    pub controller: String,
    pub mode: String,
    pub period_s: f64,
    pub duration_s: f64,
    pub lambda_d_n: f64,
    pub plant_mass_scale: f64,
    pub seed: u64,
    pub contact_threshold_n: f64,
    pub rejections: u64,
    pub periods_not_running: u64,
    pub wall_time_s: f64,
}

pub fn summarize(rows: &[Row], info: RunInfo) -> Summary {
    let lam_d = info.lambda_d_n;
    let s1_idx = settle_time(rows, |r| r.s1.iter().any(|x| !(x.abs() < S1_TOL)));
    let f_tol = 0.05 * lam_d;
    let f_idx = settle_time(rows, |r| !((r.lambda - lam_d).abs() < f_tol));
    let f05_idx = settle_time(rows, |r| !((r.lambda - lam_d).abs() <= 0.5));
    let t_of = |i: Option<usize>| i.map(|i| rows[i].t);
    let n1 = rows.first().map(|r| r.s1.len()).unwrap_or(0);
    let s1_sup = s1_idx.map(|i| {
        let mut sup = vec![0.0f64; n1];
        for r in &rows[i..] {
            for (s, x) in sup.iter_mut().zip(&r.s1) {
                *s = s.max(x.abs());
            }
        }
        sup
    });
    let f_sup = f_idx.map(|i| rows[i..].iter().map(|r| (r.lambda - lam_d).abs()).fold(0.0, f64::max));
    let mut tau_max = 0.0f64;
    let mut step_max = 0.0f64;
    for (k, r) in rows.iter().enumerate() {
        for (i, x) in r.tau.iter().enumerate() {
            tau_max = tau_max.max(x.abs());
            if k > 0 {
                step_max = step_max.max((x - rows[k - 1].tau[i]).abs());
            }
        }
    }
    let tv = |from: usize| -> Option<f64> {
        if from + 1 >= rows.len() {
            return None;
        }
        let mut s = 0.0;
        for k in from + 1..rows.len() {
            for (a, b) in rows[k].tau.iter().zip(&rows[k - 1].tau) {
                s += (a - b).abs();
            }
        }
        let dt = rows[rows.len() - 1].t - rows[from].t;
        if dt > 0.0 {
            Some(s / dt)
        } else {
            None
        }
    };
    // convergence uses the force band max(5 % of λd, 0.5 N): the force ripple floor at
    // T = 1 ms is ≈ ±0.4 N independent of λd (ALGORITHM.md §5), so 5 % of a 5 N target is
    // below what any setting of K2 reaches; the 5 % settle time is still reported.
    let band = convergence::force_band(lam_d);
    let band_idx = settle_time(rows, |r| !((r.lambda - lam_d).abs() <= band));
    let conv_from = match (s1_idx, band_idx) {
        (Some(a), Some(b)) => Some(a.max(b)),
        _ => None,
    };
    let settled_from = match (s1_idx, f_idx) {
        (Some(a), Some(b)) => Some(a.max(b)),
        _ => None,
    };
    let first_contact = rows.iter().position(|r| r.lambda > info.contact_threshold_n);
    let lam_min = first_contact.map(|i| rows[i..].iter().map(|r| r.lambda).fold(f64::INFINITY, f64::min));
    let lam_max = rows.iter().map(|r| r.lambda).fold(f64::NEG_INFINITY, f64::max);
    let res_max = rows.iter().map(|r| r.residual.abs()).fold(0.0, f64::max);
    let t_end = rows.last().map(|r| r.t).unwrap_or(0.0);
    let converged = convergence::converged(conv_from.map(|i| rows[i].t), t_end, info.duration_s) && rows.iter().all(|r| r.tau.iter().all(|x| x.is_finite()));
    Summary {
        controller: info.controller,
        mode: info.mode,
        period_s: info.period_s,
        duration_s: info.duration_s,
        lambda_d_n: lam_d,
        plant_mass_scale: info.plant_mass_scale,
        seed: info.seed,
        s1_settle_time_s: t_of(s1_idx),
        force_settle_time_s: t_of(f_idx),
        s1_sup_after_settle: s1_sup,
        force_error_sup_after_settle_n: f_sup,
        force_settle_0_5n_time_s: t_of(f05_idx),
        tau_max_abs: tau_max,
        tau_rate_max_abs: step_max / info.period_s,
        tau_step_max_abs: step_max,
        tau_total_variation_per_s: settled_from.and_then(tv),
        tau_total_variation_per_s_whole_run: tv(0).unwrap_or(0.0),
        force_band_n: band,
        force_band_settle_time_s: t_of(band_idx),
        first_contact_time_s: first_contact.map(|i| rows[i].t),
        lambda_min_after_contact_n: lam_min,
        lambda_max_n: lam_max,
        constraint_residual_max_m: res_max,
        converged,
        controller_rejections: info.rejections,
        periods_not_running: info.periods_not_running,
        wall_time_s: info.wall_time_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info() -> RunInfo {
        RunInfo {
            controller: "x".into(),
            mode: "m".into(),
            period_s: 0.1,
            duration_s: 10.0,
            lambda_d_n: 10.0,
            plant_mass_scale: 1.0,
            seed: 0,
            contact_threshold_n: 0.5,
            rejections: 0,
            periods_not_running: 0,
            wall_time_s: 0.0,
        }
    }

    #[test]
    fn settle_times_and_variation_on_a_hand_made_trace() {
        // s1 decays as 0.1·0.5^k (below 1e-2 from k = 4), λ rises 0,5,9,9.6,10,...
        let mut rows = Vec::new();
        for k in 0..101 {
            let t = k as f64 * 0.1;
            let lam = match k {
                0 => 0.0,
                1 => 5.0,
                2 => 9.0,
                3 => 9.6,
                _ => 10.0 + if k % 2 == 0 { 0.1 } else { -0.1 },
            };
            rows.push(Row {
                t,
                s1: vec![0.1 * 0.5f64.powi(k), 0.0],
                lambda: lam,
                tau: vec![if k % 2 == 0 { 1.0 } else { 0.0 }, 0.0],
                ..Default::default()
            });
        }
        let s = summarize(&rows, info());
        assert!((s.s1_settle_time_s.unwrap() - 0.4).abs() < 1e-12);
        assert!((s.force_settle_time_s.unwrap() - 0.3).abs() < 1e-12);
        assert!((s.force_error_sup_after_settle_n.unwrap() - 0.4).abs() < 1e-12);
        assert!((s.tau_step_max_abs - 1.0).abs() < 1e-12);
        assert!((s.tau_rate_max_abs - 10.0).abs() < 1e-12);
        // after k = 4: 96 unit steps over 9.6 s
        assert!((s.tau_total_variation_per_s.unwrap() - 10.0).abs() < 1e-9);
        assert!((s.first_contact_time_s.unwrap() - 0.1).abs() < 1e-12);
        assert!((s.lambda_min_after_contact_n.unwrap() - 5.0).abs() < 1e-12);
        assert!(s.converged);
        // a trace whose last sample violates never settles
        rows.last_mut().unwrap().s1[1] = 1.0;
        let s = summarize(&rows, info());
        assert!(s.s1_settle_time_s.is_none() && !s.converged);
    }
}
