//! The plant's potential energy, for the energy-balance tests and diagnostics.
use arm::{Data, Model};

/// Scratch of [`potential`] (the simulator's `energy` is `&self`: behind a `RefCell`).
pub(crate) struct EnergyWs {
    pub(crate) data: Data,
    pub(crate) qs: Vec<f64>,
}

/// `V(q) = ∫ g(s)ᵀ ds` along the straight joint-space segment from `q_ref` to `q` (g =
/// ∂V/∂q is the gravity torque of `model`), by composite 8-point Gauss–Legendre
/// quadrature (≈ 1e-14 relative; segments of at most 0.2 rad). `qs` is scratch of n
/// entries. Allocation-free, ~8–100 gravity evaluations.
pub(crate) fn potential(model: &Model, data: &mut Data, qs: &mut [f64], q_ref: &[f64], q: &[f64]) -> f64 {
    let n = q.len();
    let mut span: f64 = 0.0;
    for i in 0..n {
        span = span.max((q[i] - q_ref[i]).abs());
    }
    const XG: [f64; 4] = [0.183_434_642_495_649_8, 0.525_532_409_916_329, 0.796_666_477_413_626_7, 0.960_289_856_497_536_3];
    const WG: [f64; 4] = [0.362_683_783_378_362, 0.313_706_645_877_887_3, 0.222_381_034_453_374_5, 0.101_228_536_290_376_3];
    let segs = ((span / 0.2).ceil() as usize).clamp(1, 1000);
    let mut v_pot = 0.0;
    for k in 0..segs {
        let a = k as f64 / segs as f64;
        let b = (k + 1) as f64 / segs as f64;
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        for j in 0..4 {
            for sgn in [-1.0, 1.0] {
                let s = mid + sgn * half * XG[j];
                for i in 0..n {
                    qs[i] = q_ref[i] + s * (q[i] - q_ref[i]);
                }
                let g = arm::compute_gravity(model, data, qs);
                let mut gd = 0.0;
                for i in 0..n {
                    gd += g[i] * (q[i] - q_ref[i]);
                }
                v_pot += WG[j] * half * gd;
            }
        }
    }
    v_pot
}
