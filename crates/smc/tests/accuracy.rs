//! Sampled-data accuracy (ALGORITHM.md §1, §5): after convergence, sup|z1| = O(T²) for
//! Algorithm 1 against sup|s| = O(T) for first-order sliding mode. Each law is run at T
//! and T/4 on the same plant and disturbance (plant integrated exactly with 10 substeps
//! per period, control held), and the ratio of the post-convergence sup is compared:
//! ≥ 8 expected for O(T²) (ideal 16), well under 8 for O(T) (ideal 4).
//! Also: super-twisting converges (and is O(T²) too), the observer runs on a coupled plant.

mod common;
use common::*;
use smc::gains::{
    check_algorithm1, check_observer, check_super_twisting, observer_p_dominant, Alg1Bounds,
    B11Bounds,
};
use smc::{
    FirstOrder, FirstOrderParams, LawConfig, MultiLaw, ObserverParams, Suboptimal,
    SuboptimalParams, SuperTwisting, SuperTwistingParams,
};

const NSUB: usize = 10;

fn h_of(k: usize) -> Smooth {
    let s = k as f64;
    Smooth { amp: [1.0, 0.5 + 0.1 * s], om: [3.0 + s, 7.0 + 2.0 * s], ph: [0.3 * s, 1.0 + s] }
}

/// Algorithm 1 on z1'' = h + d·w; returns sup|z1| over t ∈ [2, 6] s.
fn alg1_sup(t_s: f64, k: usize) -> f64 {
    let b = Alg1Bounds { h: 1.0, d1: 0.8, d2: 1.5 };
    let p = SuboptimalParams::new(6.0, 2.0, 0.5);
    assert!(check_algorithm1(&p, &b).certified());
    let mut alg = Suboptimal::new(p).unwrap();
    let mut plant = DoubleIntegrator { z1: 0.5, z2: -0.3, t: 0.0 };
    let hs = h_of(k);
    let n = (6.0 / t_s).round() as usize;
    let tr = plant.run(n, t_s, NSUB, |z| alg.step(z), |t, _, _, _| {
        (0.95 * hs.eval(t), 1.15 + 0.3 * (5.0 * t + k as f64).sin())
    });
    sup_after(&tr.samples, 2.0).0
}

/// A first-order law on s' = h + d·u; returns sup|s| over t ∈ [2, 6] s.
fn first_order_sup(t_s: f64, k: usize, phi: f64) -> f64 {
    let mut f = FirstOrder::new(FirstOrderParams { k: 3.0, phi }).unwrap();
    let hs = h_of(k);
    let n = (6.0 / t_s).round() as usize;
    let tr = run_first_order_plant(0.5, n, t_s, NSUB, |s| f.step(s), |t, _| {
        (0.95 * hs.eval(t), 1.15 + 0.3 * (5.0 * t + k as f64).sin())
    });
    tr.iter().filter(|x| x.0 >= 2.0).fold(0.0, |m, x| m.max(x.1.abs()))
}

/// Super-twisting on s' = h + d·u with |h'| ≤ C; returns sup|s| over t ∈ [2, 6] s.
fn super_twisting_sup(t_s: f64, k: usize) -> f64 {
    let p = SuperTwistingParams::new(6.0, 8.0);
    // h = 0.95·Smooth(0.1·t): |h'| ≤ 0.095·max ω ≤ 0.095·11; d ∈ [1, 1.3]
    let hs = h_of(k);
    let mut st = SuperTwisting::new(p).unwrap();
    let n = (6.0 / t_s).round() as usize;
    let tr = run_first_order_plant(0.5, n, t_s, NSUB, |s| st.step(s, t_s), |t, _| {
        (0.95 * (hs.eval(0.1 * t)), 1.15 + 0.15 * (0.5 * t + k as f64).sin())
    });
    tr.iter().filter(|x| x.0 >= 2.0).fold(0.0, |m, x| m.max(x.1.abs()))
}

fn worst<F: Fn(f64, usize) -> f64>(f: F, t_s: f64) -> f64 {
    (0..3).map(|k| f(t_s, k)).fold(0.0, f64::max)
}

#[test]
fn second_order_is_o_t2_first_order_is_o_t() {
    let t = 1e-3;
    let a1 = worst(alg1_sup, t);
    let a4 = worst(alg1_sup, t / 4.0);
    let f1 = worst(|t, k| first_order_sup(t, k, 0.0), t);
    let f4 = worst(|t, k| first_order_sup(t, k, 0.0), t / 4.0);
    println!("Algorithm 1: sup|z1| = {a1:.3e} at T, {a4:.3e} at T/4, ratio {:.1}", a1 / a4);
    println!("first order: sup|s|  = {f1:.3e} at T, {f4:.3e} at T/4, ratio {:.1}", f1 / f4);
    assert!(a1 / a4 >= 8.0, "Algorithm 1 ratio {} < 8", a1 / a4);
    assert!(f1 / f4 < 6.0 && f1 / f4 > 2.5, "first-order ratio {}", f1 / f4);
    // and in absolute terms the second-order floor is far below the first-order one
    assert!(a1 < 0.05 * f1, "{a1} vs {f1}");
}

#[test]
fn boundary_layer_trades_accuracy_for_smoothness() {
    // With φ much larger than the sign-law ripple, the boundary layer's residual is set
    // by φ·(H/K) and no longer shrinks with T: ratio ≈ 1.
    let b1 = worst(|t, k| first_order_sup(t, k, 0.05), 1e-3);
    let b4 = worst(|t, k| first_order_sup(t, k, 0.05), 2.5e-4);
    println!("boundary layer φ = 0.05: {b1:.3e} vs {b4:.3e}");
    assert!(b1 / b4 < 1.5 && b1 / b4 > 0.67);
    assert!(b1 <= 0.05, "stays inside its layer: {b1}");
}

#[test]
fn super_twisting_converges_and_is_o_t2() {
    // Levant's condition with C = |h'| bound: h = 0.95·Smooth(0.1 t) → |h'| ≤ 0.095·ω_max.
    let p = SuperTwistingParams::new(6.0, 8.0);
    let c = 0.095 * 11.0;
    assert!(check_super_twisting(&p, c, 1.0, 1.3).certified());
    let s1 = worst(super_twisting_sup, 1e-3);
    let s4 = worst(super_twisting_sup, 2.5e-4);
    println!("super-twisting: sup|s| = {s1:.3e} at T, {s4:.3e} at T/4, ratio {:.1}", s1 / s4);
    assert!(s1 < 1e-4, "not converged: {s1}");
    assert!(s1 / s4 >= 8.0, "ratio {}", s1 / s4);
}

/// Observer (eq. 11–13) on a coupled plant x'' = F + B11·v1 with B11 = [[1, 0.8],
/// [0.8, 1]] (positive definite, not diagonally dominant). P = 2 on both channels: the
/// per-channel certificate (coupling α·WM counted as disturbance) needs 1 + p > 0.8·α
/// plus room for F̄ + Γ; the §5 dominance rule alone would give p = 0.2 here.
/// And, for comparison, the direct per-component Algorithm 1 on the same plant.
#[test]
fn observer_and_direct_both_run_on_a_coupled_plant() {
    let b11 = [[1.0, 0.8], [0.8, 1.0]];
    let bb = B11Bounds::from_matrix(2, &[1.0, 0.8, 0.8, 1.0]).unwrap();
    let wm = [20.0, 20.0];
    let p_dom = observer_p_dominant(&bb, &wm, 0.5).unwrap();
    assert!((p_dom[0] - 0.2).abs() < 1e-12, "{p_dom:?}");
    let alg = SuboptimalParams::new(wm[0], 2.0, 0.5);
    let op = |_i: usize| ObserverParams { alg, p: 2.0, gamma: 10.0, cz: 5.0 };
    let rep = check_observer(&[op(0), op(1)], &[1.0, 1.0], &bb).unwrap();
    println!("{rep}");
    assert!(rep.certified());

    let mut sups = Vec::new();
    for law in ["observer", "direct"] {
        let mut ml = if law == "observer" {
            MultiLaw::new(&[LawConfig::Observer(op(0)), LawConfig::Observer(op(1))]).unwrap()
        } else {
            MultiLaw::second_order(&wm, &[2.0; 2], &[0.5; 2], &[0.0; 2]).unwrap()
        };
        let t_s = 1e-3;
        let dt = t_s / NSUB as f64;
        let (mut x, mut xd) = ([0.4, -0.3], [0.0, 0.2]);
        let mut v = [0.0; 2];
        let mut sup = [0.0_f64; 2];
        let mut t = 0.0;
        for _ in 0..(8.0 / t_s) as usize {
            let r = ml.step(&x, t_s, &mut v);
            assert!(r.ok());
            for _ in 0..NSUB {
                for i in 0..2 {
                    let f = 0.9 * (2.0 * t + i as f64).sin();
                    let a = f + b11[i][0] * v[0] + b11[i][1] * v[1];
                    x[i] += xd[i] * dt + 0.5 * a * dt * dt;
                    xd[i] += a * dt;
                }
                t += dt;
            }
            if t > 6.0 {
                for i in 0..2 {
                    sup[i] = sup[i].max(x[i].abs());
                }
            }
        }
        println!("{law}: sup|x| over [6, 8] s = {sup:?}");
        // ALGORITHM.md §5: the sampled observer loop has a dead zone
        // ≈ (Γ·T/2 + p·α·WM·T)/c_z = (0.005 + 0.08)/5 = 0.017: O(T), not O(T²)
        let dead_zone = (10.0 * t_s / 2.0 + 2.0 * 2.0 * 20.0 * t_s) / 5.0;
        let tol = if law == "observer" { dead_zone } else { 1e-3 };
        assert!(sup[0] < tol && sup[1] < tol, "{law} did not converge: {sup:?} (tol {tol})");
        sups.push(sup[0].max(sup[1]));
    }
    // direct Algorithm 1 is the more accurate of the two here (the §5 finding)
    assert!(sups[1] < sups[0], "{sups:?}");
}

/// Algorithm 1 with measurement noise |n| ≤ N: without a guard the noise fakes singular
/// points; with a guard above the noise's peak-to-peak (2N) far fewer are detected.
/// Measured trade-off (printed): the guard delays detection, so in the steady-state
/// zig-zag the residual is *larger* with the guard (N = 1e-4: ≈ 1.5e-3 vs ≈ 3.7e-4);
/// both stay within a noise-proportional neighbourhood.
/// Returns sup|z1| over [3, 6] s and the number of singular points detected.
fn noisy_run(noise: f64, guard: f64) -> (f64, u64) {
    let p = SuboptimalParams::new(6.0, 2.0, 0.5).with_guard(guard);
    let mut alg = Suboptimal::new(p).unwrap();
    let mut plant = DoubleIntegrator { z1: 0.5, z2: -0.3, t: 0.0 };
    let hs = h_of(1);
    let mut seed = 12345u64;
    let mut rnd = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let tr = plant.run(6000, 1e-3, NSUB, |z| alg.step(z + noise * rnd()), |t, _, _, _| {
        (0.95 * hs.eval(t), 1.15 + 0.3 * (5.0 * t).sin())
    });
    (sup_after(&tr.samples, 3.0).0, alg.extrema_count())
}

#[test]
fn noise_guard_on_algorithm1() {
    let clean = noisy_run(0.0, 0.0);
    for n in [1e-5, 1e-4] {
        let raw = noisy_run(n, 0.0);
        let guarded = noisy_run(n, 2.5 * n);
        println!("noise {n:e}: clean {clean:?}, no guard {raw:?}, guard 2.5·N {guarded:?}");
        // both converge to a noise-proportional neighbourhood
        assert!(raw.0 < clean.0 + 30.0 * n, "unguarded sup {}", raw.0);
        assert!(guarded.0 < clean.0 + 30.0 * n, "guarded sup {}", guarded.0);
        // the guard removes the noise-made singular points
        assert!(raw.1 > clean.1, "noise should add extrema: {} vs {}", raw.1, clean.1);
        assert!(2 * guarded.1 < raw.1, "guard: {} vs {}", guarded.1, raw.1);
    }
}
